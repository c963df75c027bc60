#include "models/eval/knn_comparison.h"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>

#include "absl/strings/str_cat.h"
#include "models/eval/split_rows.h"
#include "models/metric/knn_classifier.h"
#include "models/metric/standardizer.h"

namespace graspd::models {
namespace {

// What one split contributes; filled by whichever worker ran it, read in split order.
struct SplitOutcome {
  absl::Status status;
  Eigen::VectorXd diagonal;
  Eigen::VectorXi truth, lmnn, euclidean;
  double lmnn_accuracy = 0.0, euclidean_accuracy = 0.0, shrunk_accuracy = 0.0;
};

// The per-split procedure of the header comment (002 §3.2) for split `s`.
SplitOutcome RunSplit(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels, const TrainTestSplit& split,
                      std::size_t s, const LmnnOptions& lmnn, int k, const std::vector<bool>& histogram_mask,
                      double shrinkage, const Eigen::VectorXi& lmnn_groups) {
  SplitOutcome out;
  const Eigen::MatrixXd Xtr_raw = SelectRows(X, split.train);
  const Eigen::VectorXi ytr = SelectEntries(labels, split.train);
  out.truth = SelectEntries(labels, split.test);
  // Standardizer on the training part only (§3.2: non-histogram features to unit variance).
  absl::StatusOr<Standardizer> standardizer = Standardizer::Fit(Xtr_raw, histogram_mask);
  if (!standardizer.ok()) return out.status = standardizer.status(), out;
  const Eigen::MatrixXd Xtr = standardizer->Transform(Xtr_raw);
  const Eigen::MatrixXd Xte = standardizer->Transform(SelectRows(X, split.test));
  LmnnOptions lmnn_options = lmnn;
  lmnn_options.seed = lmnn.seed + s;
  const Eigen::VectorXi gtr = lmnn_groups.size() != 0 ? SelectEntries(lmnn_groups, split.train) : Eigen::VectorXi();
  absl::StatusOr<LmnnResult> fit = FitLmnnDiagonal(Xtr, ytr, lmnn_options, gtr);
  if (!fit.ok()) return out.status = fit.status(), out;
  out.diagonal = fit->diagonal;
  const int D = static_cast<int>(X.cols());
  absl::StatusOr<KnnClassifier> learned = KnnClassifier::Create(Xtr, ytr, fit->diagonal, k);
  if (!learned.ok()) return out.status = learned.status(), out;
  absl::StatusOr<KnnClassifier> euclid = KnnClassifier::Create(Xtr, ytr, Eigen::VectorXd::Ones(D), k);
  if (!euclid.ok()) return out.status = euclid.status(), out;
  out.lmnn = learned->Predict(Xte).labels;
  out.euclidean = euclid->Predict(Xte).labels;
  absl::StatusOr<double> lmnn_accuracy = Accuracy(out.truth, out.lmnn);
  if (!lmnn_accuracy.ok()) return out.status = lmnn_accuracy.status(), out;
  absl::StatusOr<double> euclidean_accuracy = Accuracy(out.truth, out.euclidean);
  if (!euclidean_accuracy.ok()) return out.status = euclidean_accuracy.status(), out;
  out.lmnn_accuracy = out.shrunk_accuracy = *lmnn_accuracy;
  out.euclidean_accuracy = *euclidean_accuracy;
  if (shrinkage > 0.0) {
    absl::StatusOr<KnnClassifier> shrunk =
        KnnClassifier::Create(Xtr, ytr, ShrinkTowardEuclidean(fit->diagonal, Xtr, shrinkage), k);
    if (!shrunk.ok()) return out.status = shrunk.status(), out;
    absl::StatusOr<double> shrunk_accuracy = Accuracy(out.truth, shrunk->Predict(Xte).labels);
    if (!shrunk_accuracy.ok()) return out.status = shrunk_accuracy.status(), out;
    out.shrunk_accuracy = *shrunk_accuracy;
  }
  return out;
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
  return CompareKnnOnSplits(X, labels, *splits, options.lmnn, options.k, options.histogram_mask, 0.0,
                            Eigen::VectorXi(), options.threads);
}

absl::StatusOr<KnnComparison> CompareKnnOnSplits(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels,
                                                 const std::vector<TrainTestSplit>& splits,
                                                 const LmnnOptions& lmnn, int k,
                                                 const std::vector<bool>& histogram_mask, double shrinkage,
                                                 const Eigen::VectorXi& lmnn_groups, int threads) {
  if (!(shrinkage >= 0.0 && shrinkage <= 1.0)) {
    return absl::InvalidArgumentError(absl::StrCat("CompareKnnOnSplits: shrinkage = ", shrinkage, ", need [0, 1]"));
  }
  if (threads < 0) {
    return absl::InvalidArgumentError(absl::StrCat("CompareKnnOnSplits: threads = ", threads, ", need >= 0"));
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
  const std::size_t num_splits = splits.size();
  if (threads == 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(threads), num_splits));

  // Splits are independent (split s always fits with seed lmnn.seed + s), so workers take them
  // in any order and the result is read back in split order: identical for every thread count.
  std::vector<SplitOutcome> outcomes(num_splits);
  if (threads <= 1) {
    for (std::size_t s = 0; s < num_splits; ++s) {
      outcomes[s] = RunSplit(X, labels, splits[s], s, lmnn, k, histogram_mask, shrinkage, lmnn_groups);
      if (!outcomes[s].status.ok()) return outcomes[s].status;
    }
  } else {
    // With workers, a split reports progress once, when it is done (LmnnOptions::progress is
    // not called concurrently and its count of finished fits stays right).
    LmnnOptions quiet = lmnn;
    quiet.progress = nullptr;
    std::atomic<std::size_t> next{0};
    std::mutex progress_mutex;
    const auto work = [&] {
      for (std::size_t s = next++; s < num_splits; s = next++) {
        outcomes[s] = RunSplit(X, labels, splits[s], s, quiet, k, histogram_mask, shrinkage, lmnn_groups);
        if (lmnn.progress) {
          const std::lock_guard<std::mutex> lock(progress_mutex);
          lmnn.progress(1.0);
        }
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
    for (const SplitOutcome& o : outcomes) {
      if (!o.status.ok()) return o.status;  // the first failing split, whatever ran first
    }
  }

  KnnComparison out;
  Eigen::MatrixXd weights(D, static_cast<int>(num_splits));
  std::vector<int> pooled_truth, pooled_lmnn, pooled_euclidean;
  for (std::size_t s = 0; s < num_splits; ++s) {
    const SplitOutcome& o = outcomes[s];
    weights.col(static_cast<int>(s)) = o.diagonal;
    pooled_truth.insert(pooled_truth.end(), o.truth.data(), o.truth.data() + o.truth.size());
    pooled_lmnn.insert(pooled_lmnn.end(), o.lmnn.data(), o.lmnn.data() + o.lmnn.size());
    pooled_euclidean.insert(pooled_euclidean.end(), o.euclidean.data(), o.euclidean.data() + o.euclidean.size());
    out.lmnn_accuracy.push_back(o.lmnn_accuracy);
    out.euclidean_accuracy.push_back(o.euclidean_accuracy);
    out.shrunk_accuracy.push_back(o.shrunk_accuracy);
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
