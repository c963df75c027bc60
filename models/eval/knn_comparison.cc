#include "models/eval/knn_comparison.h"

#include "absl/strings/str_cat.h"
#include "models/eval/split_rows.h"
#include "models/metric/knn_classifier.h"
#include "models/metric/standardizer.h"

namespace graspd::models {

absl::StatusOr<KnnComparison> CompareLmnnWithEuclideanKnn(const Eigen::MatrixXd& X,
                                                          const Eigen::VectorXi& labels,
                                                          const KnnComparisonOptions& options) {
  if (labels.size() != X.rows()) {
    return absl::InvalidArgumentError(absl::StrCat("CompareLmnnWithEuclideanKnn: ", X.rows(), " rows, ",
                                                   labels.size(), " labels"));
  }
  absl::StatusOr<std::vector<TrainTestSplit>> splits = RepeatedRandomSplits(labels, options.splits);
  if (!splits.ok()) return splits.status();
  return CompareKnnOnSplits(X, labels, *splits, options.lmnn, options.k, options.histogram_mask);
}

absl::StatusOr<KnnComparison> CompareKnnOnSplits(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels,
                                                 const std::vector<TrainTestSplit>& splits,
                                                 const LmnnOptions& lmnn, int k,
                                                 const std::vector<bool>& histogram_mask, double shrinkage,
                                                 const Eigen::VectorXi& lmnn_groups) {
  if (!(shrinkage >= 0.0 && shrinkage <= 1.0)) {
    return absl::InvalidArgumentError(absl::StrCat("CompareKnnOnSplits: shrinkage = ", shrinkage, ", need [0, 1]"));
  }
  if (labels.size() != X.rows()) {
    return absl::InvalidArgumentError(
        absl::StrCat("CompareKnnOnSplits: ", X.rows(), " rows, ", labels.size(), " labels"));
  }
  if (lmnn_groups.size() != 0 && lmnn_groups.size() != X.rows()) {
    return absl::InvalidArgumentError(
        absl::StrCat("CompareKnnOnSplits: ", X.rows(), " rows, ", lmnn_groups.size(), " group ids"));
  }
  if (absl::Status s = ValidateSplits(splits, static_cast<int>(X.rows())); !s.ok()) return s;
  const int D = static_cast<int>(X.cols());
  KnnComparison out;
  Eigen::MatrixXd weights(D, static_cast<int>(splits.size()));
  std::vector<int> pooled_truth, pooled_lmnn, pooled_euclidean;
  for (std::size_t s = 0; s < splits.size(); ++s) {
    const TrainTestSplit& split = splits[s];
    const Eigen::MatrixXd Xtr_raw = SelectRows(X, split.train);
    const Eigen::VectorXi ytr = SelectEntries(labels, split.train);
    const Eigen::VectorXi yte = SelectEntries(labels, split.test);
    // Standardizer on the training part only (§3.2: non-histogram features to unit variance).
    absl::StatusOr<Standardizer> standardizer = Standardizer::Fit(Xtr_raw, histogram_mask);
    if (!standardizer.ok()) return standardizer.status();
    const Eigen::MatrixXd Xtr = standardizer->Transform(Xtr_raw);
    const Eigen::MatrixXd Xte = standardizer->Transform(SelectRows(X, split.test));
    LmnnOptions lmnn_options = lmnn;
    lmnn_options.seed = lmnn.seed + s;
    const Eigen::VectorXi gtr = lmnn_groups.size() != 0 ? SelectEntries(lmnn_groups, split.train) : Eigen::VectorXi();
    absl::StatusOr<LmnnResult> fit = FitLmnnDiagonal(Xtr, ytr, lmnn_options, gtr);
    if (!fit.ok()) return fit.status();
    weights.col(static_cast<int>(s)) = fit->diagonal;
    absl::StatusOr<KnnClassifier> learned = KnnClassifier::Create(Xtr, ytr, fit->diagonal, k);
    absl::StatusOr<KnnClassifier> euclid = KnnClassifier::Create(Xtr, ytr, Eigen::VectorXd::Ones(D), k);
    if (!learned.ok()) return learned.status();
    if (!euclid.ok()) return euclid.status();
    if (shrinkage > 0.0) {
      absl::StatusOr<KnnClassifier> shrunk =
          KnnClassifier::Create(Xtr, ytr, ShrinkTowardEuclidean(fit->diagonal, Xtr, shrinkage), k);
      if (!shrunk.ok()) return shrunk.status();
      const Eigen::VectorXi ps = shrunk->Predict(Xte).labels;
      out.shrunk_accuracy.push_back(static_cast<double>((ps.array() == yte.array()).count()) / yte.size());
    }
    const Eigen::VectorXi pl = learned->Predict(Xte).labels;
    const Eigen::VectorXi pe = euclid->Predict(Xte).labels;
    pooled_truth.insert(pooled_truth.end(), yte.data(), yte.data() + yte.size());
    pooled_lmnn.insert(pooled_lmnn.end(), pl.data(), pl.data() + pl.size());
    pooled_euclidean.insert(pooled_euclidean.end(), pe.data(), pe.data() + pe.size());
    out.lmnn_accuracy.push_back(static_cast<double>((pl.array() == yte.array()).count()) / yte.size());
    out.euclidean_accuracy.push_back(static_cast<double>((pe.array() == yte.array()).count()) / yte.size());
    if (shrinkage == 0.0) out.shrunk_accuracy.push_back(out.lmnn_accuracy.back());
  }
  out.shrinkage = shrinkage;
  const MeanSd shrunk_stats = MeanAndSd(out.shrunk_accuracy);
  out.shrunk_mean = shrunk_stats.mean;
  out.shrunk_sd = shrunk_stats.sd;
  const auto as_vector = [](const std::vector<int>& v) {
    return Eigen::Map<const Eigen::VectorXi>(v.data(), static_cast<Eigen::Index>(v.size())).eval();
  };
  absl::StatusOr<ConfusionMatrix> lmnn_cm = ComputeConfusionMatrix(as_vector(pooled_truth), as_vector(pooled_lmnn));
  absl::StatusOr<ConfusionMatrix> euclid_cm =
      ComputeConfusionMatrix(as_vector(pooled_truth), as_vector(pooled_euclidean));
  if (!lmnn_cm.ok()) return lmnn_cm.status();
  if (!euclid_cm.ok()) return euclid_cm.status();
  out.lmnn_confusion = *std::move(lmnn_cm);
  out.euclidean_confusion = *std::move(euclid_cm);
  const MeanSd lmnn_stats = MeanAndSd(out.lmnn_accuracy);
  const MeanSd euclid_stats = MeanAndSd(out.euclidean_accuracy);
  out.lmnn_mean = lmnn_stats.mean;
  out.lmnn_sd = lmnn_stats.sd;
  out.euclidean_mean = euclid_stats.mean;
  out.euclidean_sd = euclid_stats.sd;
  // Fig. 7: mean and sample sd of each feature's LMNN weight across splits.
  out.weight_mean = weights.rowwise().mean();
  const int S = static_cast<int>(weights.cols());
  out.weight_sd = S > 1 ? ((weights.colwise() - out.weight_mean).array().square().rowwise().sum() / (S - 1.0)).sqrt().matrix()
                        : Eigen::VectorXd::Zero(D).eval();
  return out;
}

}  // namespace graspd::models
