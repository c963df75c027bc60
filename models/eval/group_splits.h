#pragma once
// Repeated random train/test splits whose test part holds whole groups — here object
// instances — so every test row comes from an object never seen in training (issue 5:
// "objects held out by instance"). Paper 002 §3.2 splits its demonstrations 70/30 at random
// with >= 25 % of each class per part; paper 003 §V.A uses random 80/20 splits. Both split by
// row, so grasps of one object land on both sides and a nearest neighbour can be a grasp of the
// same object; grouping removes that leak.
//
// Per split: the distinct groups are shuffled and the first round(train_fraction * G) of them
// (clamped to [1, G - 1]) go to training, the rest to test. The draw is repeated until every
// class makes up >= min_class_fraction of the training rows and of the test rows (rejection
// sampling, up to max_attempts draws). Fallback when no draw qualifies: the draw whose smallest
// class fraction (over both parts and all classes) is largest, first such draw on ties — the
// groups stay disjoint, only the class floor is missed; MeetsClassFloor() tells the caller.
// All draws come from one std::mt19937_64(seed): same inputs + seed -> same splits.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/eval/random_splits.h"

namespace graspd::models {

struct GroupSplitOptions {
  int num_splits = 100;
  double train_fraction = 0.7;       ///< of the groups (not of the rows)
  double min_class_fraction = 0.25;  ///< per class, of the train rows and of the test rows (0 disables)
  int max_attempts = 1000;           ///< draws per split before the fallback
  std::uint64_t seed = 1;

  /// INVALID_ARGUMENT naming the offending field and value.
  absl::Status Validate() const;
};

/// @param groups  group (object instance) of each row, any integer ids
/// @param labels  class of each row, any integer labels
/// @return splits with ascending row indices; every row is in exactly one part, and no group
///         has rows in both parts.
///         INVALID_ARGUMENT for bad options, sizes that differ, fewer than 2 groups, or a class
///         whose overall row fraction is below min_class_fraction (no split could satisfy it).
absl::StatusOr<std::vector<TrainTestSplit>> RepeatedGroupSplits(const Eigen::VectorXi& groups,
                                                                const Eigen::VectorXi& labels,
                                                                const GroupSplitOptions& options = {});

/// K-fold cross-validation by group (our addition for model selection in the trainer; papers 002
/// §3.2 and 003 §V.A evaluate on random row splits): the distinct groups (ascending ids) are
/// shuffled with std::mt19937_64(seed) and dealt round-robin into min(num_folds, G) folds; fold f
/// tests on the rows of its groups and trains on all other rows. Every row is tested exactly
/// once; no group has rows on both sides of a fold. Classes are not balanced (a fold's training
/// part may lack a class; callers skip such folds).
/// @return folds with ascending row indices. INVALID_ARGUMENT for num_folds < 2 or fewer than 2
///         distinct groups.
absl::StatusOr<std::vector<TrainTestSplit>> GroupKFolds(const Eigen::VectorXi& groups, int num_folds,
                                                        std::uint64_t seed);

/// True if every class of `labels` is >= min_class_fraction of the split's train rows and of
/// its test rows (false when the fallback of RepeatedGroupSplits was used).
/// @pre the split's indices are rows of labels.
bool MeetsClassFloor(const Eigen::VectorXi& labels, const TrainTestSplit& split, double min_class_fraction);

/// A class floor that group splits can meet: min(wanted, 0.75 * minority fraction of labels).
/// Why below the minority fraction p: a floor of exactly p needs both parts at exactly p (one
/// part is always <= p), which whole groups rarely allow; on the 21-object zoo data a floor of p
/// fell back on every split of tool_use (p = 0.215) and cap (p = 0.026), 0.75 p on none.
/// 002 §3.2's 25 % is kept wherever the data allows it. @return 0 for an empty labels.
double FeasibleClassFloor(const Eigen::VectorXi& labels, double wanted = 0.25);

}  // namespace graspd::models
