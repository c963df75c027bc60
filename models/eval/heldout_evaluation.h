#pragma once
// Evaluation on objects held out by instance (issue 5, items 1 and 2): every split's test part
// holds whole object instances never seen in training (RepeatedGroupSplits). Transport-free.
//
// 1. CompareKnnHeldOut — LMNN k-NN vs Euclidean k-NN (paper 002 §3.2, Fig. 4; weights Fig. 7):
//    the per-split procedure of CompareKnnOnSplits (standardizer, LMNN and both k-NN classifiers
//    fitted on the training part only) on group splits.
// 2. EvaluateGpHeldOut — GP success classifier AUC with / without t-test metric selection and
//    for several numbers of PCA components (paper 003 §V.B Table 5.2, §V.C Fig. 5.4; Table 5.1's
//    "iterations" are the repeated splits, num_splits). Per split, on the training part only:
//      Z      = (metrics - mean_train) / sd_train              (Standardizer; no test leakage)
//      sel    = SelectSmallestP(WelchTTestPerColumn(Z_train), num_selected)   (§V.C) or all M
//      U      = PCA(Z_train[:, sel]) first num_components scores               (§II, §V.B)
//      GP     = GpClassifier::Fit(U_train, 2 s - 1)  on <= gp_max_points seeded training rows
//    then P(success) of the test rows, AUC = Mann–Whitney on them (003 §III.C).
//    Deviation from 003 §V.A: the paper fits PCA on the whole data before splitting; here PCA,
//    the t-test and the standardization see the training part only, and the splits hold out
//    objects instead of rows.
//    Within one split all variants share the standardization, the t-test and the GP subset, so
//    they differ only in the selection and the number of components.
// Seeds: split s fits LMNN with lmnn.seed + s and the GP with gp.seed + s; the GP subset is
// drawn from a stream derived from gp.seed and s. Same inputs + options -> identical numbers
// (fit_seconds aside).
// Cost (2-core machine, shared): k-NN ~1 s per split at 700 x 104 and ~4 s at 3000 x 104 (LMNN
// dominates); GP ~0.3-1 s per variant and split (1,000 GP points x 12 metrics ~1 s), so the
// default 15 variants x 10 splits take ~2 min.
// Class floors: a task with a rare class (e.g. 5 positives) needs splits.min_class_fraction
// lowered below its minority fraction — FeasibleClassFloor(labels) (group_splits.h); the GP needs
// both classes in every held-out part (INVALID_ARGUMENT otherwise).

#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/eval/confusion_matrix.h"
#include "models/eval/group_splits.h"
#include "models/eval/knn_comparison.h"
#include "models/eval/roc.h"
#include "models/gp/gp_classifier.h"
#include "models/metric/lmnn.h"

namespace graspd::models {

struct HeldOutKnnOptions {
  GroupSplitOptions splits;          ///< 100 splits, 70 % of the objects to training, >= 25 % per class (002 §3.2)
  LmnnOptions lmnn;                  ///< split s uses seed lmnn.seed + s
  int k = 5;                         ///< k-NN neighbours (002 §3.2)
  std::vector<bool> histogram_mask;  ///< empty = no histogram columns
  /// lambda of the shrunk-LMNN arm (KnnComparison::shrunk_*): e.g. the shipped model's
  /// lmnn_shrinkage, chosen by the trainer on its own (disjoint) objects.
  double lmnn_shrinkage = 0.0;
  /// LMNN on cross-object pairs only (lmnn.h; the groups are the object ids), as a model trained
  /// with TrainOptions::lmnn_cross_group. false = the paper's LMNN.
  bool lmnn_cross_group = false;
  int threads = 0;  ///< splits fitted at once (CompareKnnOnSplits), 0 = one per core
};

/// @param X raw feature rows (n x D), @param labels n task labels, @param groups n object ids.
/// @return INVALID_ARGUMENT for sizes that differ (naming them) or as RepeatedGroupSplits /
///         CompareKnnOnSplits.
absl::StatusOr<KnnComparison> CompareKnnHeldOut(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels,
                                                const Eigen::VectorXi& groups, const HeldOutKnnOptions& options);

/// One row of Table 5.2 / one bar of Fig. 5.4.
struct GpVariant {
  bool ttest_selection = true;  ///< false = all M metrics (num_selected is then set to M in results)
  int num_selected = 3;         ///< metrics kept by the t-test (003 §V.C: 3)
  int num_components = 3;       ///< PCA components fed to the GP, <= metrics used
};

struct GpVariantResult {
  GpVariant variant;
  std::vector<double> auc;  ///< per split
  double auc_mean = 0.0, auc_sd = 0.0;
  std::vector<RocPoint> roc;                     ///< pooled test predictions of all splits
  ConfusionMatrix confusion;                     ///< pooled, P(success) >= 0.5 -> 1
  double false_positive_rate = 0.0;              ///< of `confusion` (Table 5.2's FPR)
  double true_positive_rate = 0.0;               ///< of `confusion` (Table 5.2's TPR)
  std::vector<std::vector<int>> selected_per_split;  ///< metric columns, increasing p (t-test) or 0..M-1
  double fit_seconds = 0.0;  ///< wall time of this variant's PCA + GP fits and predictions (Table 5.2's Time)
};

/// GP splits: 10, 80 % of the objects to training (003 §V.A's ratio), >= 10 % of each class.
inline GroupSplitOptions DefaultGpSplitOptions() {
  GroupSplitOptions o;
  o.num_splits = 10;
  o.train_fraction = 0.8;
  o.min_class_fraction = 0.1;
  return o;
}

struct HeldOutGpOptions {
  GroupSplitOptions splits = DefaultGpSplitOptions();
  std::vector<GpVariant> variants;  ///< empty = DefaultGpVariants(M)
  GpClassifierOptions gp;           ///< split s uses seed gp.seed + s
  int gp_max_points = 1000;         ///< training rows per GP fit (seeded subset; 0 = all)

  absl::Status Validate() const;
};

/// t-test (3 metrics, or M if fewer) x PCA 1..3, then no selection (all M) x PCA 1..M.
std::vector<GpVariant> DefaultGpVariants(int num_metrics);

/// @param metrics raw grasp-quality metric rows (n x M), @param success n labels in {0, 1},
/// @param groups n object ids.
/// @return one result per variant, in order. INVALID_ARGUMENT for bad options, sizes that
///         differ, non-finite metrics, labels outside {0, 1}, a variant with num_selected
///         outside [1, M] or num_components outside [1, metrics used], or a split whose test
///         part has one class only (AUC undefined); INTERNAL if a GP's Laplace mode fails to
///         converge; other errors as returned by the fits.
absl::StatusOr<std::vector<GpVariantResult>> EvaluateGpHeldOut(const Eigen::MatrixXd& metrics,
                                                               const Eigen::VectorXi& success,
                                                               const Eigen::VectorXi& groups,
                                                               const HeldOutGpOptions& options);

}  // namespace graspd::models
