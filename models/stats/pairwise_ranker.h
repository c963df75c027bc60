#pragma once
// A linear ranking of grasps within one object, fitted on (held, dropped) pairs of the same
// object: the pairwise logistic (Bradley-Terry) model of RankNet / RankSVM with an L2 penalty.
// Our addition to paper 003: its GP (§IV.B) is fitted and selected on pooled labels, so it
// learns what tells objects apart (on 42 held-out objects its AUC was 0.895 pooled but 0.739
// within an object, bench/README "Ranking within the object"), while a request only ever
// compares grasps of one cloud.
//
//   z(x)   = (x - mean) / scale,  mean = column means of all rows, scale = pooled within-group
//            sd: sqrt(sum_g sum_{i in g} (x_i - mean_g)^2 / (n - G)) (1 where that is 0
//            to rounding)
//   r(x)   = w^T z(x)                                       (the ranking score, higher = better)
//   pairs  P = {(i, j): group(i) = group(j), y_i = 1, y_j = 0},   d_ij = z(x_i) - z(x_j)
//   loss   L(w) = (1 / |P|) sum_P log(1 + exp(-w^T d_ij)) + (l2 / 2) |w|^2
//   Newton: grad = -(1/|P|) sum_P sigma(-s) d + l2 w,  H = (1/|P|) sum_P sigma(s) sigma(-s) d d^T + l2 I,
//           s = w^T d; step -H^-1 grad with backtracking (halving) until L decreases.
// L is strictly convex (l2 > 0), so the minimizer is unique. Only differences within a group
// enter, so adding a constant to every row of one group changes neither w nor the order of that
// group's rows (mean and scale are unchanged or shift it by a constant, which no pair sees).
// Deterministic: no random choice.
//
// Quadratic form (RankerForm::kQuadratic; bench/README "Next: a quadratic within-object ranker"):
//   z_c(x) = clip(z(x), -clip, clip),   e(x) = [z_c, z_c^2 (per column), z_c,i z_c,j (i < j)]
//   r(x)   = w^T e(x)   with w fitted as the linear form on e: its own standardization (mean_e,
//            pooled within-group sd_e) is folded into w (w = w_e / sd_e); the constant
//            w_e^T (mean_e / sd_e) is dropped, so only differences of r mean anything.
// M metrics give M (M + 3) / 2 columns (14 -> 119). Clipping keeps one extreme metric from
// dominating the products.

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace graspd::models {

enum class RankerForm { kLinear = 0, kQuadratic = 1 };

/// "linear" / "quadratic".
const char* RankerFormName(RankerForm form);

struct PairwiseRankerOptions {
  RankerForm form = RankerForm::kLinear;
  double clip = 6.0;         ///< kQuadratic: |z| clipped to this (> 0)
  double l2 = 1e-3;          ///< > 0; in units of the mean pair loss
  int max_iterations = 100;  ///< Newton steps
  double gradient_tolerance = 1e-10;  ///< stop when |grad|_inf <= this
  /// Upper bound on |P| (the pair differences are held in memory: |P| x M doubles).
  long long max_pairs = 4'000'000;
};

struct PairwiseRanker {
  RankerForm form = RankerForm::kLinear;
  double clip = 0.0;                     ///< kQuadratic only
  Eigen::VectorXd mean, scale;           ///< M each: z(x)
  Eigen::VectorXd weights;               ///< M (linear, standardized units) or M (M + 3) / 2 (quadratic, on e)
  long long pairs = 0;                   ///< |P|
  int groups_used = 0;                   ///< groups with both labels
  int iterations = 0;                    ///< Newton steps taken
  double loss = 0.0;                     ///< L(w) at the end

  /// r(x) for every row of X (rows x M).
  Eigen::VectorXd Score(const Eigen::MatrixXd& X) const;
};

/// Columns of the quadratic expansion of M inputs: M (M + 3) / 2.
int QuadraticColumns(int M);
/// e = [Z, Z^2, Z_i Z_j for i < j in row-major order (0,1), (0,2), ..., (M-2, M-1)].
Eigen::MatrixXd ExpandQuadratic(const Eigen::MatrixXd& Z);

/// @param X      n x M raw rows (finite)
/// @param labels n, 1 = positive (held), 0 = negative
/// @param groups n, the group (object instance) of each row
/// @return INVALID_ARGUMENT for sizes that disagree, non-finite entries (naming row and column),
///         labels outside {0, 1}, l2 <= 0, clip <= 0 (quadratic), no group with both labels, or
///         more than max_pairs pairs.
absl::StatusOr<PairwiseRanker> FitPairwiseRanker(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels,
                                                 const Eigen::VectorXi& groups,
                                                 const PairwiseRankerOptions& options = {});

}  // namespace graspd::models
