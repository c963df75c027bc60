#pragma once
// Everything a task model needs for prediction (DESIGN.md request path steps 6-8) plus the
// metadata that travels with it, as a plain transport-free value. server/task_model_file.h maps
// it 1:1 onto the protobuf message grasp.v1.TaskModel (proto/grasp/v1/task_model.proto).
//
// Terms (D features, S selected metrics, C PCA components, n demonstrations, g GP points):
//   features   x (D)  -> z = standardized x (Standardizer: (x - mean) / sd, histograms unchanged,
//                        paper 002 §3.2)
//   k-NN filter        k nearest demonstrations of z in D_M, M = diag(metric_diagonal)
//                      (002 §2.1 Eq. 2); vote = fraction of positive neighbours; accepted
//                      iff the majority is positive (002's rule), or, when
//                      knn_min_positive > 0, iff at least that many neighbours are
//   KDE rank           Eq. 1 over the kde_k nearest *positive* demonstrations, Sigma = diag(h^2)
//   metrics    q (12) -> q_sel = q[selected_metrics] (Welch t-test selection, 003 §V.C)
//                     -> u = PCA scores ((q_sel - pca_mean) / pca_scale) V (003 §II)
//   GP score           Laplace GP classifier on u (003 §IV.B) -> P(success), latent variance
//   success rank       r(q) = rank_weights . ((q - rank_mean) / rank_scale): a linear ranking
//                      of one object's grasps, fitted on its (held, dropped) pairs
//                      (models/stats/pairwise_ranker.h; our addition). Only differences
//                      between grasps of one cloud mean anything.
//   COMBINED_RANK      rank_kde_weight * (KDE rank) + (1 - rank_kde_weight) * (ranker rank)
//                      among the accepted grasps, lowest first (server/planner_calls.cc);
//                      the weight is chosen by object-grouped CV (trainer.h step 5e).
//
// Copyable value type. Validation lives in TaskPredictor::Create.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace graspd::models {

/// Version of the layout below; bumped on incompatible changes.
inline constexpr int kTaskModelFormatVersion = 1;

struct TrainedTaskModel {
  int format_version = kTaskModelFormatVersion;

  // ---- metadata ----
  std::string task;                          ///< e.g. "pouring"
  std::string gripper;                       ///< gripper spec name the data was recorded with
  std::string created_time;                  ///< RFC 3339 UTC
  std::string data_hash;                     ///< "fnv1a64:<16 hex>" of the training data
  std::map<std::string, std::string> training_options;
  std::map<std::string, double> training_metrics;
  std::vector<std::string> feature_names;    ///< D
  std::vector<std::string> metric_names;     ///< all metric columns the GP input is chosen from

  // ---- features: standardization, LMNN metric, demonstrations, KDE ----
  std::vector<bool> histogram_mask;          ///< D; true = not standardized
  Eigen::VectorXd feature_mean;              ///< D (0 for histogram columns)
  Eigen::VectorXd feature_sd;                ///< D (1 for histogram / constant columns)
  Eigen::VectorXd metric_diagonal;           ///< D, LMNN M = diag(m), m >= 0
  int knn_k = 5;
  /// Vote threshold of the filter: accept iff >= this many of the k neighbours are positive.
  /// 0 = the majority rule with KnnClassifier's tie rule (002; files written before the field).
  /// The trainer chooses it by object-grouped CV (trainer.h step 5c).
  int knn_min_positive = 0;
  Eigen::MatrixXd demonstrations;            ///< n x D, standardized
  Eigen::VectorXi demonstration_labels;      ///< n, 1 = task-compatible, 0 = not
  Eigen::VectorXd kde_bandwidths;            ///< D, embedded units (0 for inactive dimensions)
  int kde_k = 5;
  double kde_cv_factor = 1.0;                ///< informational
  Eigen::MatrixXd fpfh_codebook;             ///< words x 33 the features were computed with (0 x 33 = default)

  // ---- GP success classifier (absent when gp_inputs is empty) ----
  std::vector<int> selected_metrics;         ///< S indices into metric_names
  Eigen::VectorXd pca_mean, pca_scale;       ///< S
  Eigen::MatrixXd pca_components;            ///< S x C, orthonormal columns
  Eigen::VectorXd gp_length_scales;          ///< C
  double gp_signal_sd = 1.0;
  Eigen::MatrixXd gp_inputs;                 ///< g x C (PCA scores of the training rows)
  Eigen::VectorXd gp_labels;                 ///< g, {-1, +1}
  Eigen::VectorXd gp_grad_log_lik;           ///< g, grad log p(y | f-hat)
  Eigen::VectorXd gp_sqrt_w;                 ///< g, W^1/2 at f-hat
  Eigen::MatrixXd gp_cholesky;               ///< g x g lower factor of I + W^1/2 K W^1/2

  // ---- within-object success ranker (absent when rank_weights is empty; needs the GP's metrics) ----
  Eigen::VectorXd rank_mean, rank_scale;  ///< metric_names.size() each
  /// metric_names.size() (linear form), or QuadraticColumns(M) with rank_quadratic
  /// (models/stats/pairwise_ranker.h: the weights of e(clip(z)), z clipped to +-rank_clip).
  Eigen::VectorXd rank_weights;
  bool rank_quadratic = false;
  double rank_clip = 0.0;  ///< > 0 with rank_quadratic
  /// Weight of the KDE rank in the COMBINED_RANK order, in [0, 1]; 0.5 = the plain Borda count
  /// (also what a file without the field means).
  double rank_kde_weight = 0.5;

  bool has_gp() const { return gp_inputs.rows() > 0; }
  bool has_ranker() const { return rank_weights.size() > 0; }
};

}  // namespace graspd::models
