#include "models/eval/random_splits.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

#include "absl/strings/str_cat.h"

namespace graspd::models {

absl::Status SplitOptions::Validate() const {
  if (num_splits < 1 || !(train_fraction > 0.0 && train_fraction < 1.0) ||
      !(min_class_fraction >= 0.0 && min_class_fraction <= 0.5) || max_attempts < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "SplitOptions: need num_splits >= 1, 0 < train_fraction < 1, 0 <= min_class_fraction <= 0.5, "
        "max_attempts >= 1; got ", num_splits, ", ", train_fraction, ", ", min_class_fraction, ", ", max_attempts));
  }
  return absl::OkStatus();
}

namespace {

bool ClassFractionsOk(const Eigen::VectorXi& labels, const std::vector<int>& part,
                      const std::map<int, int>& classes, double min_fraction) {
  if (min_fraction <= 0.0) return true;
  std::map<int, int> count;
  for (int i : part) ++count[labels[i]];
  for (const auto& [label, unused] : classes) {
    if (count[label] < min_fraction * static_cast<double>(part.size())) return false;
  }
  return true;
}

}  // namespace

absl::StatusOr<std::vector<TrainTestSplit>> RepeatedRandomSplits(const Eigen::VectorXi& labels,
                                                                 const SplitOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  const int n = static_cast<int>(labels.size());
  const int n_train = static_cast<int>(std::lround(options.train_fraction * n));
  if (n < 2 || n_train < 1 || n_train >= n) {
    return absl::InvalidArgumentError(absl::StrCat("RepeatedRandomSplits: ", n, " rows give ", n_train,
                                                   " training rows (need both parts non-empty)"));
  }
  std::map<int, int> classes;
  for (int i = 0; i < n; ++i) ++classes[labels[i]];
  for (const auto& [label, count] : classes) {
    if (count < options.min_class_fraction * n) {
      return absl::InvalidArgumentError(absl::StrCat(
          "RepeatedRandomSplits: class ", label, " has ", count, " of ", n,
          " rows, below min_class_fraction ", options.min_class_fraction));
    }
  }
  std::mt19937_64 rng(options.seed);
  std::vector<TrainTestSplit> splits;
  splits.reserve(options.num_splits);
  std::vector<int> perm(n);
  for (int s = 0; s < options.num_splits; ++s) {
    TrainTestSplit split;
    bool ok = false;
    for (int attempt = 0; attempt < options.max_attempts && !ok; ++attempt) {
      std::iota(perm.begin(), perm.end(), 0);
      std::shuffle(perm.begin(), perm.end(), rng);
      split.train.assign(perm.begin(), perm.begin() + n_train);
      split.test.assign(perm.begin() + n_train, perm.end());
      ok = ClassFractionsOk(labels, split.train, classes, options.min_class_fraction) &&
           ClassFractionsOk(labels, split.test, classes, options.min_class_fraction);
    }
    if (!ok) {
      // Stratified fallback: each class cut at train_fraction.
      split.train.clear();
      split.test.clear();
      for (const auto& [label, count] : classes) {
        std::vector<int> members;
        for (int i = 0; i < n; ++i) {
          if (labels[i] == label) members.push_back(i);
        }
        std::shuffle(members.begin(), members.end(), rng);
        const int cut = static_cast<int>(std::lround(options.train_fraction * count));
        split.train.insert(split.train.end(), members.begin(), members.begin() + cut);
        split.test.insert(split.test.end(), members.begin() + cut, members.end());
      }
    }
    std::sort(split.train.begin(), split.train.end());
    std::sort(split.test.begin(), split.test.end());
    splits.push_back(std::move(split));
  }
  return splits;
}

}  // namespace graspd::models
