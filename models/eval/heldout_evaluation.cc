#include "models/eval/heldout_evaluation.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "models/eval/split_rows.h"
#include "models/metric/standardizer.h"
#include "models/stats/pca.h"
#include "models/stats/welch_t_test.h"

namespace graspd::models {
namespace {

// Seed of split s's GP training subset, derived from the GP seed (independent of the GP's own
// stream gp.seed + s).
std::uint64_t SubsetSeed(std::uint64_t gp_seed, std::size_t s) {
  return gp_seed ^ (0x9E3779B97F4A7C15ULL * (static_cast<std::uint64_t>(s) + 1));
}

// Rows 0..n-1, or a seeded subset of `max_points` of them (ascending) when n is larger.
std::vector<int> GpSubset(int n, int max_points, std::uint64_t seed) {
  std::vector<int> rows(static_cast<std::size_t>(n));
  std::iota(rows.begin(), rows.end(), 0);
  if (max_points <= 0 || n <= max_points) return rows;
  std::mt19937_64 rng(seed);
  std::shuffle(rows.begin(), rows.end(), rng);
  rows.resize(static_cast<std::size_t>(max_points));
  std::sort(rows.begin(), rows.end());
  return rows;
}

bool HasBothClasses(const Eigen::VectorXi& y) { return y.size() > 0 && y.minCoeff() == 0 && y.maxCoeff() == 1; }

absl::Status CheckInputs(const Eigen::MatrixXd& metrics, const Eigen::VectorXi& success,
                         const Eigen::VectorXi& groups) {
  if (success.size() != metrics.rows() || groups.size() != metrics.rows()) {
    return absl::InvalidArgumentError(absl::StrCat("EvaluateGpHeldOut: ", metrics.rows(), " metric rows, ",
                                                   success.size(), " success labels, ", groups.size(),
                                                   " group ids (need equal)"));
  }
  if (metrics.cols() < 1) return absl::InvalidArgumentError("EvaluateGpHeldOut: metrics have no columns");
  for (Eigen::Index i = 0; i < metrics.rows(); ++i) {
    if (success[i] != 0 && success[i] != 1) {
      return absl::InvalidArgumentError(
          absl::StrCat("EvaluateGpHeldOut: success label of row ", i, " is ", success[i], " (need 0 or 1)"));
    }
    for (Eigen::Index j = 0; j < metrics.cols(); ++j) {
      if (!std::isfinite(metrics(i, j))) {
        return absl::InvalidArgumentError(
            absl::StrCat("EvaluateGpHeldOut: metric (row ", i, ", column ", j, ") is ", metrics(i, j)));
      }
    }
  }
  if (!HasBothClasses(success)) {
    return absl::InvalidArgumentError(
        absl::StrCat("EvaluateGpHeldOut: all ", success.size(), " success labels are equal; need 0 and 1"));
  }
  return absl::OkStatus();
}

// Checks the variants against M and sets num_selected = M where there is no selection.
absl::StatusOr<std::vector<GpVariant>> ResolveVariants(const std::vector<GpVariant>& given, int M) {
  std::vector<GpVariant> variants = given.empty() ? DefaultGpVariants(M) : given;
  for (std::size_t v = 0; v < variants.size(); ++v) {
    GpVariant& var = variants[v];
    if (!var.ttest_selection) var.num_selected = M;
    if (var.num_selected < 1 || var.num_selected > M) {
      return absl::InvalidArgumentError(absl::StrCat("EvaluateGpHeldOut: variant ", v, " num_selected = ",
                                                     var.num_selected, ", need [1, ", M, "]"));
    }
    if (var.num_components < 1 || var.num_components > var.num_selected) {
      return absl::InvalidArgumentError(absl::StrCat("EvaluateGpHeldOut: variant ", v, " num_components = ",
                                                     var.num_components, ", need [1, ", var.num_selected, "]"));
    }
  }
  return variants;
}

// Pooled predictions of one variant over all splits.
struct Pooled {
  std::vector<double> scores;
  std::vector<int> truth;
};

absl::Status Summarize(const Pooled& pooled, GpVariantResult* result) {
  const MeanSd stats = MeanAndSd(result->auc);
  result->auc_mean = stats.mean;
  result->auc_sd = stats.sd;
  const Eigen::Map<const Eigen::VectorXd> scores(pooled.scores.data(), static_cast<Eigen::Index>(pooled.scores.size()));
  const Eigen::Map<const Eigen::VectorXi> truth(pooled.truth.data(), static_cast<Eigen::Index>(pooled.truth.size()));
  absl::StatusOr<std::vector<RocPoint>> roc = RocCurve(scores, truth);
  if (!roc.ok()) return roc.status();
  result->roc = *std::move(roc);
  // Operating point P(success) >= 0.5 (003 Table 5.2's FPR / TPR).
  const Eigen::VectorXi predicted = (scores.array() >= 0.5).cast<int>().matrix();
  absl::StatusOr<ConfusionMatrix> cm = ComputeConfusionMatrix(truth, predicted);
  if (!cm.ok()) return cm.status();
  result->confusion = *std::move(cm);
  const double tp = ((truth.array() == 1) && (predicted.array() == 1)).count();
  const double fp = ((truth.array() == 0) && (predicted.array() == 1)).count();
  const double positives = (truth.array() == 1).count();
  result->true_positive_rate = tp / positives;
  result->false_positive_rate = fp / (static_cast<double>(truth.size()) - positives);
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<KnnComparison> CompareKnnHeldOut(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels,
                                                const Eigen::VectorXi& groups, const HeldOutKnnOptions& options) {
  if (labels.size() != X.rows() || groups.size() != X.rows()) {
    return absl::InvalidArgumentError(absl::StrCat("CompareKnnHeldOut: ", X.rows(), " feature rows, ",
                                                   labels.size(), " labels, ", groups.size(),
                                                   " group ids (need equal)"));
  }
  if (options.k < 1) return absl::InvalidArgumentError(absl::StrCat("CompareKnnHeldOut: k = ", options.k, ", need >= 1"));
  absl::StatusOr<std::vector<TrainTestSplit>> splits = RepeatedGroupSplits(groups, labels, options.splits);
  if (!splits.ok()) return splits.status();
  // 002 §3.2 per split, on objects unseen in training.
  return CompareKnnOnSplits(X, labels, *splits, options.lmnn, options.k, options.histogram_mask, options.lmnn_shrinkage,
                            options.lmnn_cross_group ? groups : Eigen::VectorXi(), options.threads);
}

absl::Status HeldOutGpOptions::Validate() const {
  if (absl::Status s = splits.Validate(); !s.ok()) return s;
  if (gp_max_points < 0 || gp_max_points == 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("HeldOutGpOptions: gp_max_points = ", gp_max_points, ", need 0 (all) or >= 2"));
  }
  return gp.Validate();
}

std::vector<GpVariant> DefaultGpVariants(int num_metrics) {
  std::vector<GpVariant> out;
  const int selected = std::min(3, num_metrics);  // 003 §V.C: three metrics
  for (int c = 1; c <= selected; ++c) out.push_back({true, selected, c});
  for (int c = 1; c <= num_metrics; ++c) out.push_back({false, num_metrics, c});  // Table 5.2
  return out;
}

absl::StatusOr<std::vector<GpVariantResult>> EvaluateGpHeldOut(const Eigen::MatrixXd& metrics,
                                                               const Eigen::VectorXi& success,
                                                               const Eigen::VectorXi& groups,
                                                               const HeldOutGpOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (absl::Status s = CheckInputs(metrics, success, groups); !s.ok()) return s;
  const int M = static_cast<int>(metrics.cols());
  absl::StatusOr<std::vector<GpVariant>> variants = ResolveVariants(options.variants, M);
  if (!variants.ok()) return variants.status();
  absl::StatusOr<std::vector<TrainTestSplit>> splits = RepeatedGroupSplits(groups, success, options.splits);
  if (!splits.ok()) return splits.status();

  std::vector<GpVariantResult> results(variants->size());
  std::vector<Pooled> pooled(variants->size());
  for (std::size_t v = 0; v < variants->size(); ++v) results[v].variant = (*variants)[v];
  std::vector<int> all_metrics(static_cast<std::size_t>(M));
  std::iota(all_metrics.begin(), all_metrics.end(), 0);

  for (std::size_t s = 0; s < splits->size(); ++s) {
    const TrainTestSplit& split = (*splits)[s];
    const Eigen::VectorXi ytr = SelectEntries(success, split.train);
    const Eigen::VectorXi yte = SelectEntries(success, split.test);
    if (!HasBothClasses(yte) || !HasBothClasses(ytr)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "EvaluateGpHeldOut: split ", s, " has ", ytr.sum(), " of ", ytr.size(), " successes in training and ",
          yte.sum(), " of ", yte.size(), " in the held-out objects; both parts need both classes "
          "(raise splits.min_class_fraction or add objects with mixed outcomes)"));
    }
    // Standardize on the training part only (the test rows use the training mean / sd).
    const Eigen::MatrixXd Mtr = SelectRows(metrics, split.train);
    absl::StatusOr<Standardizer> standardizer = Standardizer::Fit(Mtr);
    if (!standardizer.ok()) return standardizer.status();
    const Eigen::MatrixXd Ztr = standardizer->Transform(Mtr);
    const Eigen::MatrixXd Zte = standardizer->Transform(SelectRows(metrics, split.test));
    // Welch t-test per metric on the training part only (003 §V.C).
    absl::StatusOr<std::vector<WelchTTestResult>> tests = WelchTTestPerColumn(Ztr, ytr);
    if (!tests.ok()) return tests.status();
    // The GP's training rows: all, or a seeded subset shared by the variants of this split.
    const std::vector<int> gp_rows =
        GpSubset(static_cast<int>(Ztr.rows()), options.gp_max_points, SubsetSeed(options.gp.seed, s));
    const Eigen::VectorXi ygp = SelectEntries(ytr, gp_rows);
    if (!HasBothClasses(ygp)) {
      return absl::InvalidArgumentError(absl::StrCat("EvaluateGpHeldOut: split ", s, ": the GP subset of ",
                                                     gp_rows.size(), " rows has one class only"));
    }
    // y = 2 s - 1 in {-1, +1}.
    const Eigen::VectorXd y_pm = (2 * ygp.array() - 1).cast<double>().matrix();
    GpClassifierOptions gp_options = options.gp;
    gp_options.seed = options.gp.seed + s;

    for (std::size_t v = 0; v < variants->size(); ++v) {
      const GpVariant& var = (*variants)[v];
      const absl::Time start = absl::Now();
      const std::vector<int> selected = var.ttest_selection ? SelectSmallestP(*tests, var.num_selected) : all_metrics;
      // PCA on the training part's selected (standardized) metrics (003 §II, §V.B).
      PcaOptions pca_options;
      pca_options.standardize = false;  // already standardized on the training part
      pca_options.num_components = var.num_components;
      const Eigen::MatrixXd Str = SelectColumns(Ztr, selected);
      absl::StatusOr<Pca> pca = Pca::Fit(Str, pca_options);
      if (!pca.ok()) return pca.status();
      const Eigen::MatrixXd Utr = pca->Transform(Str);
      const Eigen::MatrixXd Ute = pca->Transform(SelectColumns(Zte, selected));
      absl::StatusOr<GpClassifier> gp = GpClassifier::Fit(SelectRows(Utr, gp_rows), y_pm, gp_options);
      if (!gp.ok()) return gp.status();
      if (!gp->posterior().converged) {
        return absl::InternalError(absl::StrCat("EvaluateGpHeldOut: split ", s, " variant ", v,
                                                ": the GP's Laplace mode did not converge"));
      }
      const Eigen::VectorXd p = gp->Predict(Ute).probability;
      results[v].fit_seconds += absl::ToDoubleSeconds(absl::Now() - start);
      // AUC on the held-out objects' rows (003 §III.C).
      absl::StatusOr<double> auc = MannWhitneyAuc(p, yte);
      if (!auc.ok()) return auc.status();
      results[v].auc.push_back(*auc);
      results[v].selected_per_split.push_back(selected);
      pooled[v].scores.insert(pooled[v].scores.end(), p.data(), p.data() + p.size());
      pooled[v].truth.insert(pooled[v].truth.end(), yte.data(), yte.data() + yte.size());
    }
  }
  for (std::size_t v = 0; v < results.size(); ++v) {
    if (absl::Status st = Summarize(pooled[v], &results[v]); !st.ok()) return st;
  }
  return results;
}

}  // namespace graspd::models
