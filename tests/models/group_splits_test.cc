// RepeatedGroupSplits: whole groups (object instances) on one side, group fraction, class floor,
// seed determinism, fallback and bad input.

#include "models/eval/group_splits.h"

#include <algorithm>
#include <random>
#include <set>

#include "gmock/gmock.h"
#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"

namespace graspd::models {
namespace {

using ::testing::HasSubstr;

struct GroupedLabels {
  Eigen::VectorXi groups;
  Eigen::VectorXi labels;
};

// `num_groups` groups of 4..16 rows with ids 100, 107, 114, ... (not 0..G-1, not contiguous in
// row order: rows are interleaved). Group g's rows are positive with probability p_g, half the
// groups mostly positive (0.85), half mostly negative (0.15), so a random draw of groups often
// misses the class floor.
GroupedLabels MakeGroupedLabels(int num_groups, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> size(4, 16);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<int> g, y;
  for (int k = 0; k < num_groups; ++k) {
    const double p = k % 2 == 0 ? 0.85 : 0.15;
    const int rows = size(rng);
    for (int r = 0; r < rows; ++r) {
      g.push_back(100 + 7 * k);
      y.push_back(u(rng) < p ? 1 : 0);
    }
  }
  // Interleave the rows so groups are not contiguous.
  std::vector<int> perm(g.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = static_cast<int>(i);
  std::shuffle(perm.begin(), perm.end(), rng);
  GroupedLabels out;
  out.groups.resize(static_cast<Eigen::Index>(g.size()));
  out.labels.resize(static_cast<Eigen::Index>(g.size()));
  for (std::size_t i = 0; i < perm.size(); ++i) {
    out.groups[static_cast<Eigen::Index>(i)] = g[perm[i]];
    out.labels[static_cast<Eigen::Index>(i)] = y[perm[i]];
  }
  return out;
}

std::set<int> GroupsOf(const Eigen::VectorXi& groups, const std::vector<int>& rows) {
  std::set<int> out;
  for (int i : rows) out.insert(groups[i]);
  return out;
}

double PositiveFraction(const Eigen::VectorXi& labels, const std::vector<int>& rows) {
  int pos = 0;
  for (int i : rows) pos += labels[i];
  return static_cast<double>(pos) / static_cast<double>(rows.size());
}

TEST(GroupSplitsTest, WholeGroupsOnOneSideAndSeventyPercentOfGroupsInTraining) {
  const GroupedLabels data = MakeGroupedLabels(30, 3);
  GroupSplitOptions options;
  options.num_splits = 40;
  auto splits = RepeatedGroupSplits(data.groups, data.labels, options);
  ASSERT_TRUE(splits.ok()) << splits.status();
  ASSERT_EQ(splits->size(), 40u);
  const int n = static_cast<int>(data.labels.size());
  for (const TrainTestSplit& split : *splits) {
    const std::set<int> train_groups = GroupsOf(data.groups, split.train);
    const std::set<int> test_groups = GroupsOf(data.groups, split.test);
    for (int g : test_groups) EXPECT_EQ(train_groups.count(g), 0u) << "group " << g << " on both sides";
    // round(0.7 * 30) = 21 groups in training, 9 held out.
    EXPECT_EQ(train_groups.size(), 21u);
    EXPECT_EQ(test_groups.size(), 9u);
    // Every row exactly once, ascending within each part.
    std::vector<int> all = split.train;
    all.insert(all.end(), split.test.begin(), split.test.end());
    std::sort(all.begin(), all.end());
    ASSERT_EQ(static_cast<int>(all.size()), n);
    for (int i = 0; i < n; ++i) ASSERT_EQ(all[i], i);
    EXPECT_TRUE(std::is_sorted(split.train.begin(), split.train.end()));
    EXPECT_TRUE(std::is_sorted(split.test.begin(), split.test.end()));
  }
}

TEST(GroupSplitsTest, ClassFloorHonouredWhereUnconstrainedDrawsMissIt) {
  const GroupedLabels data = MakeGroupedLabels(30, 5);
  GroupSplitOptions options;
  options.num_splits = 50;
  options.min_class_fraction = 0.4;  // tight: mostly-positive / mostly-negative groups must balance
  auto splits = RepeatedGroupSplits(data.groups, data.labels, options);
  ASSERT_TRUE(splits.ok()) << splits.status();
  for (const TrainTestSplit& split : *splits) {
    for (const std::vector<int>* part : {&split.train, &split.test}) {
      const double pos = PositiveFraction(data.labels, *part);
      EXPECT_GE(pos, 0.4);
      EXPECT_GE(1.0 - pos, 0.4);
    }
    EXPECT_TRUE(MeetsClassFloor(data.labels, split, 0.4));
  }
  // Without the floor the same data gives splits that miss it: the constraint is doing work.
  options.min_class_fraction = 0.0;
  auto free = RepeatedGroupSplits(data.groups, data.labels, options);
  ASSERT_TRUE(free.ok()) << free.status();
  int missed = 0;
  for (const TrainTestSplit& split : *free) missed += MeetsClassFloor(data.labels, split, 0.4) ? 0 : 1;
  EXPECT_GT(missed, 0);
}

TEST(GroupSplitsTest, SameSeedSameSplitsOtherSeedOtherSplits) {
  const GroupedLabels data = MakeGroupedLabels(20, 9);
  GroupSplitOptions options;
  options.num_splits = 10;
  options.seed = 42;
  auto a = RepeatedGroupSplits(data.groups, data.labels, options);
  auto b = RepeatedGroupSplits(data.groups, data.labels, options);
  options.seed = 43;
  auto c = RepeatedGroupSplits(data.groups, data.labels, options);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  bool any_difference = false;
  for (std::size_t s = 0; s < a->size(); ++s) {
    EXPECT_EQ((*a)[s].train, (*b)[s].train);
    EXPECT_EQ((*a)[s].test, (*b)[s].test);
    any_difference |= (*a)[s].test != (*c)[s].test;
  }
  EXPECT_TRUE(any_difference);
  // Splits within one run differ from each other too.
  EXPECT_NE((*a)[0].test, (*a)[1].test);
}

TEST(GroupSplitsTest, InfeasibleFloorFallsBackToDisjointGroups) {
  // Three pure groups: any 2/1 cut leaves a one-class test part, so no draw meets the floor.
  Eigen::VectorXi groups(40), labels(40);
  for (int i = 0; i < 40; ++i) {
    groups[i] = i < 10 ? 0 : (i < 20 ? 1 : 2);
    labels[i] = i < 20 ? 1 : 0;
  }
  GroupSplitOptions options;
  options.num_splits = 5;
  options.max_attempts = 20;
  auto splits = RepeatedGroupSplits(groups, labels, options);
  ASSERT_TRUE(splits.ok()) << splits.status();
  for (const TrainTestSplit& split : *splits) {
    EXPECT_FALSE(MeetsClassFloor(labels, split, options.min_class_fraction));
    const std::set<int> train_groups = GroupsOf(groups, split.train);
    for (int g : GroupsOf(groups, split.test)) EXPECT_EQ(train_groups.count(g), 0u);
    EXPECT_EQ(train_groups.size(), 2u);
  }
}

TEST(GroupSplitsTest, FeasibleClassFloorKeepsTwentyFivePercentOrLowersBelowTheMinority) {
  Eigen::VectorXi balanced(8), rare(40);
  balanced << 0, 1, 0, 1, 1, 0, 0, 1;
  rare.setZero();
  rare.head(4).setOnes();  // minority fraction 0.1
  EXPECT_DOUBLE_EQ(FeasibleClassFloor(balanced), 0.25);
  EXPECT_DOUBLE_EQ(FeasibleClassFloor(rare), 0.075);
  EXPECT_DOUBLE_EQ(FeasibleClassFloor(rare, 0.05), 0.05);
  // Nine objects, 78 % positive overall, objects 60-95 % positive: the minority fraction itself
  // as the floor cannot be met by whole objects, the feasible floor can.
  Eigen::VectorXi groups(90), labels(90);
  const int positives_per_object[9] = {6, 7, 8, 9, 7, 8, 9, 8, 8};
  for (int g = 0; g < 9; ++g) {
    for (int r = 0; r < 10; ++r) {
      groups[10 * g + r] = g;
      labels[10 * g + r] = r < positives_per_object[g] ? 1 : 0;
    }
  }
  GroupSplitOptions options;
  options.num_splits = 20;
  options.min_class_fraction = 20.0 / 90.0;  // the minority fraction
  auto strict = RepeatedGroupSplits(groups, labels, options);
  options.min_class_fraction = FeasibleClassFloor(labels);
  auto feasible = RepeatedGroupSplits(groups, labels, options);
  ASSERT_TRUE(strict.ok() && feasible.ok());
  int strict_met = 0, feasible_met = 0;
  for (const TrainTestSplit& s : *strict) strict_met += MeetsClassFloor(labels, s, 20.0 / 90.0);
  for (const TrainTestSplit& s : *feasible) feasible_met += MeetsClassFloor(labels, s, options.min_class_fraction);
  EXPECT_LT(strict_met, 20);
  EXPECT_EQ(feasible_met, 20);
}

TEST(GroupSplitsTest, BadOptionsAndInputsNameTheValue) {
  const GroupedLabels data = MakeGroupedLabels(10, 1);
  const auto expect_invalid = [&](const GroupSplitOptions& o, const std::string& text) {
    auto r = RepeatedGroupSplits(data.groups, data.labels, o);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << text;
    EXPECT_THAT(std::string(r.status().message()), HasSubstr(text));
    EXPECT_EQ(o.Validate().code(), absl::StatusCode::kInvalidArgument);
  };
  GroupSplitOptions o;
  o.num_splits = 0;
  expect_invalid(o, "num_splits = 0");
  o = {};
  o.train_fraction = 1.0;
  expect_invalid(o, "train_fraction = 1");
  o = {};
  o.train_fraction = -0.2;
  expect_invalid(o, "train_fraction = -0.2");
  o = {};
  o.min_class_fraction = 0.6;
  expect_invalid(o, "min_class_fraction = 0.6");
  o = {};
  o.max_attempts = 0;
  expect_invalid(o, "max_attempts = 0");
  EXPECT_TRUE(GroupSplitOptions{}.Validate().ok());

  // Sizes that differ.
  const Eigen::VectorXi short_groups = data.groups.head(data.groups.size() - 3);
  auto mismatch = RepeatedGroupSplits(short_groups, data.labels, {});
  EXPECT_EQ(mismatch.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(mismatch.status().message()),
              HasSubstr(absl::StrCat(short_groups.size(), " group ids but ", data.labels.size(), " labels")));
  // One group: nothing can be held out.
  auto one = RepeatedGroupSplits(Eigen::VectorXi::Constant(data.labels.size(), 4), data.labels, {});
  EXPECT_EQ(one.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(one.status().message()), HasSubstr("1 group(s)"));
  // A class rarer overall than the floor.
  Eigen::VectorXi rare = Eigen::VectorXi::Zero(data.labels.size());
  rare[0] = 1;
  auto below = RepeatedGroupSplits(data.groups, rare, {});
  EXPECT_EQ(below.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(below.status().message()), HasSubstr("class 1 has 1 of"));
}

TEST(GroupSplitsTest, GroupKFoldsTestEveryRowOnceWithWholeGroups) {
  Eigen::VectorXi groups(23);
  for (int i = 0; i < 23; ++i) groups[i] = (i * 7) % 8 + 100;  // 8 groups, interleaved
  auto folds = GroupKFolds(groups, 5, 3);
  ASSERT_TRUE(folds.ok()) << folds.status();
  ASSERT_EQ(folds->size(), 5u);
  std::vector<int> tested(23, 0);
  for (const TrainTestSplit& f : *folds) {
    EXPECT_EQ(f.train.size() + f.test.size(), 23u);
    std::set<int> train_groups, test_groups;
    for (int i : f.train) train_groups.insert(groups[i]);
    for (int i : f.test) test_groups.insert(groups[i]), ++tested[i];
    for (int g : test_groups) EXPECT_EQ(train_groups.count(g), 0u) << g;
    EXPECT_TRUE(std::is_sorted(f.test.begin(), f.test.end()));
  }
  for (int t : tested) EXPECT_EQ(t, 1);
  auto again = GroupKFolds(groups, 5, 3);
  auto other = GroupKFolds(groups, 5, 4);
  ASSERT_TRUE(again.ok() && other.ok());
  bool same = true, differs = false;
  for (std::size_t f = 0; f < 5; ++f) {
    same = same && (*again)[f].test == (*folds)[f].test;
    differs = differs || (*other)[f].test != (*folds)[f].test;
  }
  EXPECT_TRUE(same);
  EXPECT_TRUE(differs);
  EXPECT_EQ(GroupKFolds(groups, 20, 3)->size(), 8u);  // at most one fold per group
  EXPECT_FALSE(GroupKFolds(Eigen::VectorXi::Constant(5, 1), 5, 3).ok());
  EXPECT_FALSE(GroupKFolds(groups, 1, 3).ok());
}

}  // namespace
}  // namespace graspd::models
