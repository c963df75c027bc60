#pragma once
// Large Margin Nearest Neighbour metric learning with a diagonal Mahalanobis matrix
// (paper 002 §2.1, Eq. 2-3; Weinberger & Saul, "Distance Metric Learning for Large Margin
// Nearest Neighbor Classification", JMLR 2009).
//
// Terms (rows of X are samples x_i with labels y_i):
//   M = diag(m), m >= 0                     the learned metric; D_M(a, b) = sum_d m_d (a_d - b_d)^2
//                                           (Eq. 2 with L = diag(sqrt(m)))
//   target neighbours N(i)                  the k same-class nearest neighbours of x_i in the
//                                           *Euclidean* input metric, fixed before learning
//   impostor l of (i, j in N(i))            a differently-labelled x_l inside the margin:
//                                           1 + D_M(i, j) - D_M(i, l) > 0
// Loss (Eq. 3 with the slack xi_ijl eliminated as a hinge):
//   E(m) = (1 - mu) sum_{i, j in N(i)} D_M(i, j)
//        +      mu  sum_{i, j in N(i), l: y_l != y_i} [1 + D_M(i, j) - D_M(i, l)]_+
// E is piecewise linear in m; its sub-gradient is
//   g = (1 - mu) sum_{ij} delta_ij + mu sum_{active ijl} (delta_ij - delta_il),
//   delta_ab = (x_a - x_b) .* (x_a - x_b).
// Optimisation: projected sub-gradient descent m <- max(0, m - eta g) (the projection onto
// the PSD cone of §2.1 reduces to clipping for a diagonal M; off-diagonals are held at zero,
// as the paper does "in the update step"), starting from m = 1 (Euclidean).
// Step adaptation (Weinberger & Saul's scheme): accept a step only if it lowers E, then
// eta *= step_increase; otherwise reject it and eta *= step_decrease.
// Descent coordinates: a sub-gradient step moves m_d by eta g_d, and g_d scales with the
// spread of column d (delta_d ~ var_d), so columns left unstandardized (histograms, var ~1e-4)
// hardly move from 1 within any step budget while standardized columns converge (the
// "weights stay at 1" of the shipped models). With unit_variance_descent the descent runs on
// x~_d = x_d / s_d (s_d = sd of column d; 1 for constant columns) from m~ = s^2 (the same
// Euclidean start) and returns m = m~ / s^2. E(m) is the same function (D_M = sum m_d delta_d
// = sum m~_d delta~_d); only the step geometry changes (a diagonal preconditioner 1 / s^4 on
// m), which makes the fit invariant to rescaling a column. Data already at unit variance gives
// the same iterates as the plain descent.
// Active set: candidate impostor pairs (i, l) — every pair that can violate the margin while
// m stays within a factor 2 of the metric m_ref at the last refresh — are recomputed over all
// pairs every `impostor_refresh_every` accepted steps and whenever a step leaves that band; in
// between only the stored pairs are evaluated (the "subsets of the constraints" of §2.1). The
// band makes every evaluated loss exact, so E decreases monotonically. Convergence: an accepted
// step lowers E by less than `tolerance` (relative), or no step can lower it.
// If more than `max_impostor_pairs` pairs are active, a seeded uniform subset is kept and
// its hinge terms are re-weighted by (active / kept), an unbiased estimate of the full push
// term (the only random choice; with fewer active pairs the fit is deterministic). A new subset
// is drawn at every refresh, and the current m is then re-evaluated under it, so a step is
// accepted only if it lowers the estimate of one subset.
// Cost per step: O((#target pairs + #active impostor pairs) D), or two n x n x D matrix
// products when more than n^2/8 pairs are active.

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace graspd::models {

struct LmnnOptions {
  int num_target_neighbours = 3;   ///< k of the target neighbourhoods
  double mu = 0.5;                 ///< weight of the push (hinge) term; pull gets 1 - mu
  int max_iterations = 1000;       ///< sub-gradient steps tried (accepted or rejected)
  int impostor_refresh_every = 10; ///< accepted steps between full active-set refreshes
  double initial_step = 0.05;      ///< first step moves the largest |g_d| by this * max(m)
  double step_increase = 1.05;
  double step_decrease = 0.5;
  double tolerance = 1e-7;         ///< relative loss decrease that counts as converged
  std::int64_t max_impostor_pairs = 400000;
  /// 1 = the paper (targets fixed in the Euclidean metric). > 1: multi-pass LMNN (Weinberger &
  /// Saul §6): each further pass re-chooses the target neighbours in the metric learned so far
  /// and restarts the descent from it.
  int passes = 1;
  /// Run the descent in unit-variance coordinates (see the file comment). false = plain
  /// sub-gradient steps on m (the behaviour before; low-variance columns barely move).
  bool unit_variance_descent = true;
  std::uint64_t seed = 1;
  /// Optional: called after every descent step with the fraction of the step budget
  /// (passes x max_iterations) tried so far, < 1, non-decreasing; then once with exactly 1
  /// when the fit returns (converged or not). Does not affect the result.
  std::function<void(double fraction)> progress;

  absl::Status Validate() const;
};

struct LmnnResult {
  Eigen::VectorXd diagonal;          ///< m: per-feature relevance (paper 002 Fig. 7)
  /// E(m) after each accepted step (each pass starts a new run). With a subsample (see
  /// max_impostor_pairs) each value is that step's estimate, which can rise at a redraw.
  std::vector<double> loss_history;
  int iterations = 0;                ///< steps tried (all passes)
  int refreshes = 0;                 ///< full active-set recomputations
  bool converged = false;
  bool subsampled = false;           ///< some refresh kept a subset of the candidate pairs (see max_impostor_pairs)
  std::int64_t active_triplets = 0;  ///< triplets with positive hinge at the returned m
};

/// Learns the diagonal metric on standardized features `X` (n x D) with integer class
/// labels (any values; two or more classes).
/// @param groups empty (the paper), or one id per row (e.g. the object instance): cross-group
///   LMNN (our addition, not in paper 002). Target neighbours j of i and impostors l of i are
///   then taken from other groups only (group_j != group_i, group_l != group_i); pairs within a
///   group contribute nothing to E. Why: a query comes from an object the model never saw, so
///   its k-NN neighbours all lie on other objects. Targets on the same object (the nearest
///   same-class rows are mostly other grasps of the same view) teach the metric to recognise the
///   object rather than the task; cross-group pairs train exactly the neighbourhoods a query
///   meets. A row with no same-class row in another group has no targets (as a class with one
///   member in the paper's form).
/// @return INVALID_ARGUMENT for bad options, sizes, non-finite X or fewer than two classes.
absl::StatusOr<LmnnResult> FitLmnnDiagonal(const Eigen::MatrixXd& X,
                                           const Eigen::VectorXi& labels,
                                           const LmnnOptions& options = {},
                                           const Eigen::VectorXi& groups = Eigen::VectorXi());

/// E(m) of the loss above, exact: every impostor pair (no subsample), target neighbours chosen
/// in the Euclidean metric as in the first pass of FitLmnnDiagonal (num_target_neighbours, mu
/// and groups as there). For checking a fit: with a subsample the fit's loss_history holds
/// estimates only. @return INVALID_ARGUMENT as FitLmnnDiagonal, or for m of the wrong size,
/// non-finite or negative.
absl::StatusOr<double> LmnnLoss(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels, const Eigen::VectorXd& m,
                                const LmnnOptions& options = {}, const Eigen::VectorXi& groups = Eigen::VectorXi());

/// Shrinkage of a learned diagonal toward the Euclidean metric (our addition, not in paper
/// 002: a regulariser against weights that fit the training objects only; the trainer picks
/// `lambda` by object-grouped cross-validation, models/task/trainer.h):
///   m_lambda = (1 - lambda) c m + lambda 1,   c = sum_d var_d / sum_d m_d var_d
/// with var_d the variance of column d of X (the rows m was learned on). c scales m so that the
/// mean squared distance between two rows, 2 sum_d w_d var_d, equals the Euclidean one; the
/// interpolation then runs between two metrics of the same spread. (Normalising by mean(m)
/// instead would let the unstandardized histogram columns, whose m_d are large only because
/// their variance is ~1e-4, set the scale.) lambda = 0 -> c m (the same k-NN as m: k-NN is
/// invariant to a global scale; m itself is returned), lambda = 1 -> all ones (Euclidean k-NN).
/// A degenerate m (sum_d m_d var_d = 0) gives all ones. @pre lambda in [0, 1], m.size() == X.cols().
Eigen::VectorXd ShrinkTowardEuclidean(const Eigen::VectorXd& m, const Eigen::MatrixXd& X, double lambda);

}  // namespace graspd::models
