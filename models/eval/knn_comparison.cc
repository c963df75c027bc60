#include "models/eval/knn_comparison.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "models/metric/knn_classifier.h"
#include "models/metric/standardizer.h"

namespace graspd::models {
namespace {

Eigen::MatrixXd Rows(const Eigen::MatrixXd& X, const std::vector<int>& idx) {
  Eigen::MatrixXd out(static_cast<int>(idx.size()), X.cols());
  for (std::size_t i = 0; i < idx.size(); ++i) out.row(static_cast<int>(i)) = X.row(idx[i]);
  return out;
}

Eigen::VectorXi Entries(const Eigen::VectorXi& v, const std::vector<int>& idx) {
  Eigen::VectorXi out(static_cast<int>(idx.size()));
  for (std::size_t i = 0; i < idx.size(); ++i) out[static_cast<int>(i)] = v[idx[i]];
  return out;
}

void MeanSd(const std::vector<double>& v, double* mean, double* sd) {
  const double n = static_cast<double>(v.size());
  double s = 0.0;
  for (double x : v) s += x;
  *mean = s / n;
  double q = 0.0;
  for (double x : v) q += (x - *mean) * (x - *mean);
  *sd = v.size() > 1 ? std::sqrt(q / (n - 1.0)) : 0.0;
}

}  // namespace

absl::StatusOr<KnnComparison> CompareLmnnWithEuclideanKnn(const Eigen::MatrixXd& X,
                                                          const Eigen::VectorXi& labels,
                                                          const KnnComparisonOptions& options) {
  if (labels.size() != X.rows()) {
    return absl::InvalidArgumentError(absl::StrCat("CompareLmnnWithEuclideanKnn: ", X.rows(), " rows, ",
                                                   labels.size(), " labels"));
  }
  absl::StatusOr<std::vector<TrainTestSplit>> splits = RepeatedRandomSplits(labels, options.splits);
  if (!splits.ok()) return splits.status();
  const int D = static_cast<int>(X.cols());
  KnnComparison out;
  Eigen::MatrixXd weights(D, static_cast<int>(splits->size()));
  std::vector<int> pooled_truth, pooled_lmnn, pooled_euclidean;
  for (std::size_t s = 0; s < splits->size(); ++s) {
    const TrainTestSplit& split = (*splits)[s];
    const Eigen::MatrixXd Xtr_raw = Rows(X, split.train);
    const Eigen::VectorXi ytr = Entries(labels, split.train);
    const Eigen::VectorXi yte = Entries(labels, split.test);
    absl::StatusOr<Standardizer> standardizer = Standardizer::Fit(Xtr_raw, options.histogram_mask);
    if (!standardizer.ok()) return standardizer.status();
    const Eigen::MatrixXd Xtr = standardizer->Transform(Xtr_raw);
    const Eigen::MatrixXd Xte = standardizer->Transform(Rows(X, split.test));
    LmnnOptions lmnn_options = options.lmnn;
    lmnn_options.seed = options.lmnn.seed + s;
    absl::StatusOr<LmnnResult> lmnn = FitLmnnDiagonal(Xtr, ytr, lmnn_options);
    if (!lmnn.ok()) return lmnn.status();
    weights.col(static_cast<int>(s)) = lmnn->diagonal;
    absl::StatusOr<KnnClassifier> learned = KnnClassifier::Create(Xtr, ytr, lmnn->diagonal, options.k);
    absl::StatusOr<KnnClassifier> euclid = KnnClassifier::Create(Xtr, ytr, Eigen::VectorXd::Ones(D), options.k);
    if (!learned.ok()) return learned.status();
    if (!euclid.ok()) return euclid.status();
    const Eigen::VectorXi pl = learned->Predict(Xte).labels;
    const Eigen::VectorXi pe = euclid->Predict(Xte).labels;
    pooled_truth.insert(pooled_truth.end(), yte.data(), yte.data() + yte.size());
    pooled_lmnn.insert(pooled_lmnn.end(), pl.data(), pl.data() + pl.size());
    pooled_euclidean.insert(pooled_euclidean.end(), pe.data(), pe.data() + pe.size());
    out.lmnn_accuracy.push_back(static_cast<double>((pl.array() == yte.array()).count()) / yte.size());
    out.euclidean_accuracy.push_back(static_cast<double>((pe.array() == yte.array()).count()) / yte.size());
  }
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
  MeanSd(out.lmnn_accuracy, &out.lmnn_mean, &out.lmnn_sd);
  MeanSd(out.euclidean_accuracy, &out.euclidean_mean, &out.euclidean_sd);
  out.weight_mean = weights.rowwise().mean();
  const int S = static_cast<int>(weights.cols());
  out.weight_sd = S > 1 ? ((weights.colwise() - out.weight_mean).array().square().rowwise().sum() / (S - 1.0)).sqrt().matrix()
                        : Eigen::VectorXd::Zero(D).eval();
  return out;
}

}  // namespace graspd::models
