#pragma once
// Trains one task model from demonstrations (transport-free; graspctl train and the zoo
// builder call it). Steps, all seeded from TrainOptions::seed:
//   1. Standardizer on the features (non-histogram columns to unit variance, paper 002 §3.2).
//   2. Evaluation (paper 002 §3.2): LMNN k-NN vs Euclidean k-NN over `evaluation_splits`
//      random 70/30 splits with >= 25 % of each class per part (lowered to the minority
//      fraction when the data has fewer), accuracies, pooled confusion matrices, and the mean /
//      sd of each LMNN weight (Fig. 7).
//   3. Final model: LMNN diagonal on all standardized rows (002 §2.1), k-NN filter (k = 5),
//      KDE bandwidths over the positive demonstrations (Eq. 1; TrainOptions::kde.input_floor keeps
//      every kernel at least that many input units wide, kde_ranker.h). With TrainingSet::groups and
//      lmnn_cross_group (the default), LMNN here and in step 5 pairs rows of different groups
//      only (cross-group LMNN, models/metric/lmnn.h; our addition): on 21 held-out objects it
//      raised unshrunk LMNN 5-NN from 0.647 to 0.712 on handover, 0.871 to 0.897 on tool_use
//      (bench/README.md "Evaluation").
//   4. GP (when metrics and success labels are given, paper 003): Welch t-test per metric,
//      the `num_selected_metrics` smallest p-values (§V.C), PCA on the standardized selected
//      metrics keeping `num_components` (§II), GP classifier with ARD SE kernel, Laplace and
//      L-BFGS hyperparameters from several starts (§IV.B). Evaluated on `gp_evaluation_splits`
//      random 80/20 splits (§V.A) with the whole step-4 pipeline refitted on each training part:
//      AUC per split, ROC and confusion matrix (threshold P = 0.5) of the pooled test
//      predictions. The final GP uses all rows, or a seeded subset of `gp_max_points`.
//   5. Object-grouped model selection (our addition; runs before steps 2-4 use its choices, and
//      only when TrainingSet::groups is given — e.g. the object instance of each row). The
//      papers select on random row splits (002 §3.2, 003 §V.A), which put grasps of one object
//      on both sides; LMNN then learns weights that identify the training objects (on the zoo
//      data a histogram bin got weight 141 and held-out 5-NN fell below Euclidean). Here whole
//      groups are held out: GroupKFolds(groups, selection_folds, seed) (group_splits.h), per
//      fold the standardizer and LMNN are fitted on the training part only, then
//        a. LMNN shrinkage: for every lambda of lmnn_shrinkage_grid the diagonal
//           ShrinkTowardEuclidean(m, Z_train, lambda) (lmnn.h; lambda = 1 is Euclidean) labels
//           the held-out fold by k-NN; the lambda with the highest pooled out-of-fold accuracy
//           wins, ties to the smaller lambda (the LMNN side). The final diagonal is the
//           all-rows LMNN fit shrunk by that lambda (used by the k-NN filter and the KDE).
//        b. GP inputs: for every (t-test count, PCA components) of gp_variant_grid (003 §V.C,
//           §V.B) the step-4 pipeline is refitted per fold on the metric rows' groups
//           (metric_groups); the variant with the highest pooled out-of-fold AUC (Mann-Whitney,
//           003 §III.C) wins, ties to the earlier (smaller) grid entry. A variant whose fit
//           fails in a fold is out of the running.
//        c. Vote threshold of the filter (select_vote_threshold): with the chosen lambda's
//           fold fits (k-NN and a KDE over the fold's positives, Eq. 1), each held-out object
//           is answered as a request would be: its rows with >= t positive neighbours are
//           accepted and the one with the highest KDE log-likelihood is its top-1; the object
//           is satisfied when that row is task-compatible (no accepted row = not satisfied).
//           The majority t = k/2 + 1 (002's rule) stays unless a lower t satisfies strictly
//           more objects; among those the largest t wins. Why lower only: the majority vote
//           rejected every candidate of several held-out objects (empty answers), most on the
//           rare-positive tasks, where a 2-of-5 vote already keeps a true positive. A stricter
//           t is reported but not a candidate: on the zoo data the CV preferred 5 of 5 for
//           handover by 2 of 21 training objects, and on the held-out objects it emptied 5 more
//           of 42 answers (top-1 success 72.6 -> 64.3 %, bench/README "Evaluation").
//        d. Success ranker (fit_success_ranker, needs metric_groups): a ranking of one object's
//           grasps fitted on pairs of a held and a dropped grasp of the same object
//           (models/stats/pairwise_ranker.h), after the GP, on TrainingSet::ranker_* rows when
//           given (else the metric rows). Its folds: GroupKFolds over the ranker rows' groups
//           with 5b's seed (the same folds as 5b on the metric rows). With ranker_candidates,
//           the form and l2 with the highest pooled out-of-fold within-object AUC win. On 70
//           training objects x 64 grasps the CV chooses the quadratic form at l2 0.01, whose
//           within-object AUC on both held-out sets' labelled grasps is higher (0.826 / 0.823
//           against 0.794 / 0.804), but whose served answers are worse (top-1 satisfaction -3.0
//           and -3.8 pp): the shipped zoo does not use it (bench/README "The quadratic ranker on
//           70 objects, served"). Reported: the chosen one's AUC (grouped_cv_ranker_auc_within_object), next
//           to the chosen GP variant's (grouped_cv_gp_auc_within_object); the model keeps the
//           fit on all ranker rows.
//        e. Weight of the KDE rank in COMBINED_RANK (select_rank_kde_weight; needs 5c's votes,
//           the ranker, and TrainingSet::feature_metrics / feature_success, the quality metrics
//           and shake-test label of each feature row). On 5a's folds at the chosen lambda, a
//           ranker (5d's chosen form and l2) is fitted on the training part's feature rows (the metric rows of 5d may hold
//           the held-out objects), and each held-out object is answered as in 5c: its accepted
//           rows ordered by w * (KDE rank) + (1 - w) * (ranker rank), ties by KDE; the object
//           counts when that top-1 row is task-compatible and held. w = 0.5 (the plain Borda
//           count, which two held-out sets measured; bench/README "Ranking within the object")
//           stays unless the weight of rank_kde_weight_grid with the most objects (ties: nearest
//           0.5, then the larger, the KDE's task side) beats it in a one-sided sign test over the
//           objects where the two differ, p < rank_weight_max_p. Why per task: at 0.5 the
//           held-out satisfaction fell on cap and tool_use and rose elsewhere. Why the test: on
//           the zoo data handover's best weight, 0.25, won 15 of 21 training objects against
//           13 at 0.5 (2 wins, no loss: p 0.25), and on 42 held-out objects it cut handover's
//           top-1 satisfaction from 91.7 to 81.0 % (bench/README "A per-task weight").
//      A fold whose training part lacks a class is skipped (for every candidate alike). Without
//      groups: lambda = lmnn_shrinkage, the majority vote, and the GP uses
//      num_selected_metrics x num_components.
// Same data + options + seed -> same model (created_time aside; set it for byte-identical files).

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/eval/confusion_matrix.h"
#include "models/eval/knn_comparison.h"
#include "models/eval/roc.h"
#include "models/gp/gp_classifier.h"
#include "models/metric/kde_ranker.h"
#include "models/metric/lmnn.h"
#include "models/stats/pairwise_ranker.h"
#include "models/stats/welch_t_test.h"
#include "models/task/task_model.h"

namespace graspd::models {

/// Training data. Features and metrics may come from different rows (e.g. demonstrations
/// without a shake test); metrics empty = train no GP.
struct TrainingSet {
  Eigen::MatrixXd features;               ///< n x D raw feature rows
  Eigen::VectorXi task_labels;            ///< n, 1 = task-compatible demonstration, 0 = not
  std::vector<std::string> feature_names; ///< D (empty: "feature_<d>")
  std::vector<bool> histogram_mask;       ///< D or empty (no histogram columns)
  Eigen::MatrixXd metrics;                ///< g x M raw grasp-quality metric rows (may be empty)
  Eigen::VectorXi success_labels;         ///< g, 1 = held in the shake test, 0 = dropped
  std::vector<std::string> metric_names;  ///< M (empty: "metric_<j>")
  /// Optional group (object instance) of each feature row / metric row, for the grouped model
  /// selection of step 5; never a feature. Empty = no grouped selection.
  Eigen::VectorXi groups;                 ///< n or empty
  Eigen::VectorXi metric_groups;          ///< g or empty
  /// Optional quality metrics (columns = metric_names) and shake-test label of each *feature*
  /// row, for step 5e; n x M and n, or empty. (metrics / success_labels may be other rows.)
  Eigen::MatrixXd feature_metrics;
  Eigen::VectorXi feature_success;
  /// Optional rows of the within-object success ranker (step 5d) alone: quality metrics
  /// (columns = metric_names), shake-test label and group (object) of each; r x M, r and r, or
  /// all empty (= the metric rows and metric_groups). A ranker learns from pairs within one
  /// object, so it gains from more objects and grasps than the GP's rows hold (gp_max_points).
  Eigen::MatrixXd ranker_metrics;
  Eigen::VectorXi ranker_success;
  Eigen::VectorXi ranker_groups;
};

/// One GP input variant of the grouped selection (step 5b).
struct GpInputVariant {
  int num_selected_metrics = 3;  ///< t-test count (003 §V.C); clamped to M
  int num_components = 3;        ///< PCA components (003 §V.B); clamped to the metrics kept
};

struct TrainOptions {
  std::string task;                 ///< required, e.g. "pouring"
  std::string gripper;              ///< gripper spec name the data was recorded with
  std::uint64_t seed = 1;           ///< every random choice derives from it
  int k = 5;                        ///< k-NN filter and KDE neighbours (002 §3.2)
  LmnnOptions lmnn;                 ///< its seed is replaced by one derived from `seed`
  KdeOptions kde;                   ///< its k is replaced by `k`
  int evaluation_splits = 100;      ///< LMNN vs Euclidean random splits (0 = skip)
  double train_fraction = 0.7;
  double min_class_fraction = 0.25;
  int num_selected_metrics = 3;     ///< t-test selection (003 §V.C)
  int num_components = 3;           ///< PCA components kept (003 §V.B)
  GpClassifierOptions gp;           ///< its seed is replaced by one derived from `seed`
  /// Step 5 (grouped selection, only with TrainingSet::groups). Fixed shrinkage without groups.
  double lmnn_shrinkage = 0.0;
  std::vector<double> lmnn_shrinkage_grid = {0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0};  ///< ascending, in [0, 1]
  bool select_vote_threshold = true;  ///< step 5c; false (or no groups): the majority rule
  /// With TrainingSet::groups: LMNN (steps 3, 5) pairs rows of different groups only
  /// (cross-group LMNN, lmnn.h FitLmnnDiagonal). Step 2 (random row splits, 002 §3.2) keeps the
  /// paper's form. Without groups: no effect.
  bool lmnn_cross_group = true;
  /// Clamped to M. 14 = every metric the core computes (grasp::QualityMetricNames: Table 4.1's 12
  /// and the two pad-contact metrics): the t-test subsets of 3 and 6, then every metric with
  /// every component count from 3 to 14 (a coarser step of 3 skipped 10 and 11, which held-out
  /// objects favoured).
  std::vector<GpInputVariant> gp_variant_grid = {{3, 3},   {6, 3},   {6, 6},   {14, 3},  {14, 4},
                                                 {14, 5},  {14, 6},  {14, 7},  {14, 8},  {14, 9},
                                                 {14, 10}, {14, 11}, {14, 12}, {14, 13}, {14, 14}};
  int selection_folds = 5;          ///< grouped CV folds (<= number of groups)
  bool fit_success_ranker = true;   ///< step 5d (only with TrainingSet::metric_groups)
  PairwiseRankerOptions ranker;     ///< step 5d's ranker when ranker_candidates is empty
  /// Step 5d's candidates (e.g. RankerSelectionGrid()); empty = `ranker` as it is. Otherwise
  /// each is scored by its pooled out-of-fold within-object AUC on the grouped folds of the
  /// ranker rows, and the highest wins (ties: the earlier); `ranker` is then unused.
  std::vector<PairwiseRankerOptions> ranker_candidates;
  bool select_rank_kde_weight = true;  ///< step 5e; false (or no feature_metrics): 0.5
  std::vector<double> rank_kde_weight_grid = {0.0, 0.25, 0.5, 0.75, 1.0};  ///< ascending, in [0, 1]; holds 0.5
  double rank_weight_max_p = 0.05;  ///< step 5e: sign-test p below which the best weight replaces 0.5
  int gp_max_points = 1000;         ///< final GP training-set cap (0 = all rows)
  int gp_evaluation_splits = 5;     ///< random 80/20 splits for AUC / ROC (0 = skip)
  double gp_train_fraction = 0.8;
  Eigen::MatrixXd fpfh_codebook;    ///< words x 33 used to compute the features (stored only)
  std::string created_time;         ///< RFC 3339; empty = now (UTC)
  /// Optional progress: the current stage ("k-NN evaluation", "LMNN", "KDE", "GP evaluation",
  /// "GP") and the fraction of the whole training done, in [0, 1], non-decreasing, the last
  /// call exactly 1 (only when Train succeeds). Stages are weighted by rough cost (one LMNN or
  /// GP fit = 1 unit, times the fraction of rows it uses); within a stage the LMNN descent
  /// steps and GP starts move it. Called on the calling thread; does not affect the result.
  using ProgressCallback = std::function<void(const std::string& stage, double fraction)>;
  ProgressCallback progress;

  /// INVALID_ARGUMENT naming the offending field.
  absl::Status Validate() const;
};

struct TrainingReport {
  KnnComparison knn;                           ///< empty accuracies when evaluation_splits = 0
  Eigen::VectorXd feature_weights;             ///< final LMNN diagonal (per feature)
  LmnnResult lmnn;                             ///< final fit (loss history, iterations)
  bool has_gp = false;
  std::vector<WelchTTestResult> metric_tests;  ///< per metric, on all metric rows
  std::vector<int> selected_metrics;
  Eigen::VectorXd pca_explained_variance_ratio;
  std::vector<double> gp_auc;                  ///< per evaluation split
  double gp_auc_mean = 0.0, gp_auc_sd = 0.0;
  std::vector<RocPoint> gp_roc;                ///< pooled test predictions of all splits
  ConfusionMatrix gp_confusion;                ///< pooled, P >= 0.5 -> 1
  double gp_log_marginal = 0.0;                ///< final model's log q(y | X, theta)
  double seconds = 0.0;                        ///< wall time of Train
  // Step 5 (grouped selection); *_folds_used = 0 when it did not run.
  double lmnn_shrinkage = 0.0;                 ///< the lambda of the final diagonal
  std::vector<double> shrinkage_grid;          ///< candidates, ascending
  std::vector<double> shrinkage_cv_accuracy;   ///< pooled out-of-fold 5-NN accuracy per candidate
  int knn_selection_folds_used = 0;
  /// Step 5c, per vote threshold t = 1..k (entry t - 1), over the held-out objects at the chosen
  /// lambda: share whose best accepted row by KDE is task-compatible / that have an accepted row.
  std::vector<double> vote_threshold_cv_satisfied, vote_threshold_cv_answered;
  int knn_min_positive = 0;                    ///< chosen threshold; 0 = majority rule (5c off)
  std::vector<GpInputVariant> gp_variants;     ///< candidates (clamped to M)
  std::vector<double> gp_variant_cv_auc;       ///< pooled out-of-fold AUC per candidate (NaN: a fit failed)
  std::vector<double> gp_variant_cv_within_auc;  ///< the same predictions' within-object AUC (StratifiedMannWhitneyAuc)
  int gp_variant_chosen = -1;                  ///< index into gp_variants, -1 = none chosen
  int gp_selection_folds_used = 0;
  GpInputVariant gp_variant;                   ///< what the final GP uses
  // Step 5d.
  bool has_ranker = false;
  PairwiseRanker ranker;                       ///< the fit on all ranker rows (the metric rows by default)
  double ranker_cv_within_auc = std::numeric_limits<double>::quiet_NaN();  ///< the chosen one's, out-of-fold
  PairwiseRankerOptions ranker_options;        ///< what `ranker` was fitted with (the chosen candidate)
  std::vector<PairwiseRankerOptions> ranker_candidates;  ///< compared by 5d (empty: no selection)
  std::vector<double> ranker_candidate_cv_within_auc;   ///< per candidate (NaN: no fold fitted)
  int ranker_chosen = -1;                      ///< index into ranker_candidates, -1 = no selection
  long long ranker_rows = 0;                   ///< rows the ranker was fitted on
  // Step 5e, per weight of rank_kde_weight_grid (same index), over the held-out objects: the
  // share whose top-1 row is task-compatible and held / task-compatible / held.
  double rank_kde_weight = 0.5;                ///< chosen (0.5 when 5e did not run)
  std::vector<double> rank_weight_grid;        ///< candidates, ascending
  std::vector<double> rank_weight_cv_held_satisfied, rank_weight_cv_satisfied, rank_weight_cv_held;
  int rank_weight_objects = 0;                 ///< held-out objects 5e scored, empty answers too (0 = it did not run)
  double rank_weight_best = 0.5;               ///< the weight with the most objects (ties as the header says)
  int rank_weight_wins = 0, rank_weight_losses = 0;  ///< objects where the best is right / wrong and 0.5 not
  double rank_weight_sign_test_p = 1.0;        ///< one-sided sign test of the best against 0.5
  double rank_weight_max_p = 0.05;             ///< TrainOptions::rank_weight_max_p it was held to
};

struct TrainResult {
  TrainedTaskModel model;
  TrainingReport report;
};

/// @return INVALID_ARGUMENT for bad options, sizes that disagree, non-finite entries (naming row
///         and column), labels outside {0, 1}, or a label vector with one class only.
absl::StatusOr<TrainResult> Train(const TrainingSet& data, const TrainOptions& options);

/// Step 5d's selection grid: the linear and the quadratic form, each at l2 = 1e-3, 1e-2, 3e-2,
/// 0.1 (linear 1e-3 first: the form and penalty models had before the selection). The grid of
/// the offline prototype, bench/results/ranker-quadratic-prototype.
std::vector<PairwiseRankerOptions> RankerSelectionGrid();

/// Features only (no GP): the k-NN filter and KDE ranker.
absl::StatusOr<TrainResult> Train(const Eigen::MatrixXd& features, const Eigen::VectorXi& labels,
                                  const std::vector<std::string>& feature_names,
                                  const std::vector<bool>& histogram_mask, const TrainOptions& options);

/// "fnv1a64:<16 hex digits>" over the shapes and bytes of the training data (FNV-1a, 64 bit).
std::string TrainingDataHash(const TrainingSet& data);

}  // namespace graspd::models
