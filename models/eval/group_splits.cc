#include "models/eval/group_splits.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "absl/strings/str_cat.h"

namespace graspd::models {

absl::Status GroupSplitOptions::Validate() const {
  if (num_splits < 1) {
    return absl::InvalidArgumentError(absl::StrCat("GroupSplitOptions: num_splits = ", num_splits, ", need >= 1"));
  }
  if (!(train_fraction > 0.0 && train_fraction < 1.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("GroupSplitOptions: train_fraction = ", train_fraction, ", need (0, 1)"));
  }
  if (!(min_class_fraction >= 0.0 && min_class_fraction <= 0.5)) {
    return absl::InvalidArgumentError(
        absl::StrCat("GroupSplitOptions: min_class_fraction = ", min_class_fraction, ", need [0, 0.5]"));
  }
  if (max_attempts < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("GroupSplitOptions: max_attempts = ", max_attempts, ", need >= 1"));
  }
  return absl::OkStatus();
}

namespace {

// Smallest class fraction of a part: min_c count_c / |part| (0 for an empty part).
double SmallestClassFraction(const std::vector<int>& class_counts) {
  int total = 0;
  for (int c : class_counts) total += c;
  if (total == 0) return 0.0;
  const int smallest = *std::min_element(class_counts.begin(), class_counts.end());
  return static_cast<double>(smallest) / total;
}

// Every class count >= min_fraction * part size (the same test as MeetsClassFloor).
bool MeetsFloor(const std::vector<int>& class_counts, double min_fraction) {
  int total = 0;
  for (int c : class_counts) total += c;
  for (int c : class_counts) {
    if (c < min_fraction * static_cast<double>(total)) return false;
  }
  return true;
}

// Class index per row (0..C-1, ascending label order) and the number of classes.
std::vector<int> ClassIndices(const Eigen::VectorXi& labels, int* num_classes) {
  std::map<int, int> index;
  for (Eigen::Index i = 0; i < labels.size(); ++i) index.emplace(labels[i], 0);
  int next = 0;
  for (auto& [label, idx] : index) idx = next++;
  std::vector<int> out(static_cast<std::size_t>(labels.size()));
  for (Eigen::Index i = 0; i < labels.size(); ++i) out[static_cast<std::size_t>(i)] = index[labels[i]];
  *num_classes = next;
  return out;
}

}  // namespace

bool MeetsClassFloor(const Eigen::VectorXi& labels, const TrainTestSplit& split, double min_class_fraction) {
  if (min_class_fraction <= 0.0) return true;
  int C = 0;
  const std::vector<int> cls = ClassIndices(labels, &C);
  for (const std::vector<int>* part : {&split.train, &split.test}) {
    std::vector<int> counts(static_cast<std::size_t>(C), 0);
    for (int i : *part) ++counts[static_cast<std::size_t>(cls[static_cast<std::size_t>(i)])];
    for (int c : counts) {
      if (c < min_class_fraction * static_cast<double>(part->size())) return false;
    }
  }
  return true;
}

double FeasibleClassFloor(const Eigen::VectorXi& labels, double wanted) {
  if (labels.size() == 0) return 0.0;
  int C = 0;
  const std::vector<int> cls = ClassIndices(labels, &C);
  std::vector<int> counts(static_cast<std::size_t>(C), 0);
  for (int c : cls) ++counts[static_cast<std::size_t>(c)];
  const double minority =
      static_cast<double>(*std::min_element(counts.begin(), counts.end())) / static_cast<double>(labels.size());
  return std::min(wanted, 0.75 * minority);
}

absl::StatusOr<std::vector<TrainTestSplit>> RepeatedGroupSplits(const Eigen::VectorXi& groups,
                                                                const Eigen::VectorXi& labels,
                                                                const GroupSplitOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (groups.size() != labels.size()) {
    return absl::InvalidArgumentError(absl::StrCat("RepeatedGroupSplits: ", groups.size(), " group ids but ",
                                                   labels.size(), " labels"));
  }
  const int n = static_cast<int>(labels.size());
  // Groups, in ascending id order; group_rows[g] = its rows.
  std::map<int, std::vector<int>> rows_by_id;
  for (int i = 0; i < n; ++i) rows_by_id[groups[i]].push_back(i);
  const int G = static_cast<int>(rows_by_id.size());
  if (G < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("RepeatedGroupSplits: ", G, " group(s) in ", n, " rows; need >= 2 to hold one out"));
  }
  std::vector<std::vector<int>> group_rows;
  for (auto& [id, rows] : rows_by_id) group_rows.push_back(std::move(rows));

  int C = 0;
  const std::vector<int> cls = ClassIndices(labels, &C);
  std::vector<int> class_total(static_cast<std::size_t>(C), 0);
  for (int c : cls) ++class_total[static_cast<std::size_t>(c)];
  for (int c = 0; c < C; ++c) {
    if (class_total[c] < options.min_class_fraction * n) {
      int label = 0;
      for (int i = 0; i < n; ++i) {
        if (cls[i] == c) label = labels[i];
      }
      return absl::InvalidArgumentError(absl::StrCat("RepeatedGroupSplits: class ", label, " has ", class_total[c],
                                                     " of ", n, " rows, below min_class_fraction ",
                                                     options.min_class_fraction));
    }
  }
  // counts[g][c] = rows of class c in group g: a draw is checked in O(G C), not O(n).
  std::vector<std::vector<int>> counts(static_cast<std::size_t>(G), std::vector<int>(static_cast<std::size_t>(C), 0));
  for (int g = 0; g < G; ++g) {
    for (int i : group_rows[g]) ++counts[g][cls[i]];
  }
  const int g_train = std::clamp(static_cast<int>(std::lround(options.train_fraction * G)), 1, G - 1);

  std::mt19937_64 rng(options.seed);
  std::vector<int> order(static_cast<std::size_t>(G));
  std::vector<TrainTestSplit> splits;
  splits.reserve(static_cast<std::size_t>(options.num_splits));
  for (int s = 0; s < options.num_splits; ++s) {
    std::vector<int> best_order;
    double best_fraction = -1.0;
    for (int attempt = 0; attempt < options.max_attempts; ++attempt) {
      for (int g = 0; g < G; ++g) order[g] = g;
      std::shuffle(order.begin(), order.end(), rng);
      std::vector<int> train_counts(static_cast<std::size_t>(C), 0), test_counts(static_cast<std::size_t>(C), 0);
      for (int q = 0; q < G; ++q) {
        std::vector<int>& part = q < g_train ? train_counts : test_counts;
        for (int c = 0; c < C; ++c) part[c] += counts[order[q]][c];
      }
      const double fraction = std::min(SmallestClassFraction(train_counts), SmallestClassFraction(test_counts));
      if (fraction > best_fraction) {
        best_fraction = fraction;
        best_order = order;
      }
      if (MeetsFloor(train_counts, options.min_class_fraction) &&
          MeetsFloor(test_counts, options.min_class_fraction)) {
        best_order = order;  // this draw qualifies
        break;
      }
    }
    TrainTestSplit split;
    for (int q = 0; q < G; ++q) {
      const std::vector<int>& rows = group_rows[best_order[q]];
      std::vector<int>& part = q < g_train ? split.train : split.test;
      part.insert(part.end(), rows.begin(), rows.end());
    }
    std::sort(split.train.begin(), split.train.end());
    std::sort(split.test.begin(), split.test.end());
    splits.push_back(std::move(split));
  }
  return splits;
}

absl::StatusOr<std::vector<TrainTestSplit>> GroupKFolds(const Eigen::VectorXi& groups, int num_folds,
                                                        std::uint64_t seed) {
  if (num_folds < 2) {
    return absl::InvalidArgumentError(absl::StrCat("GroupKFolds: num_folds = ", num_folds, ", need >= 2"));
  }
  std::vector<int> ids(groups.data(), groups.data() + groups.size());
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  if (ids.size() < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("GroupKFolds: ", ids.size(), " distinct group(s), need >= 2 to hold whole groups out"));
  }
  std::mt19937_64 rng(seed);
  std::shuffle(ids.begin(), ids.end(), rng);
  const int K = std::min(num_folds, static_cast<int>(ids.size()));
  std::map<int, int> fold_of;
  for (std::size_t g = 0; g < ids.size(); ++g) fold_of[ids[g]] = static_cast<int>(g) % K;
  std::vector<TrainTestSplit> folds(static_cast<std::size_t>(K));
  for (Eigen::Index i = 0; i < groups.size(); ++i) {
    const int f = fold_of[groups[i]];
    for (int k = 0; k < K; ++k) {
      (k == f ? folds[static_cast<std::size_t>(k)].test : folds[static_cast<std::size_t>(k)].train)
          .push_back(static_cast<int>(i));
    }
  }
  return folds;
}

}  // namespace graspd::models
