// models/eval/bootstrap.h against closed forms of the resampled mean's distribution.

#include "models/eval/bootstrap.h"

#include <cmath>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace graspd::models {
namespace {

using ::testing::HasSubstr;

TEST(ClusterBootstrapTest, ConstantValuesGiveAPointInterval) {
  auto ci = ClusterBootstrapMean({0.7, 0.7, 0.7, 0.7}, {0, 1, 1, 2});
  ASSERT_TRUE(ci.ok()) << ci.status();
  EXPECT_DOUBLE_EQ(ci->mean, 0.7);
  EXPECT_DOUBLE_EQ(ci->lo, 0.7);
  EXPECT_DOUBLE_EQ(ci->hi, 0.7);
}

// Two equal groups, all 0 and all 1: a resample's mean is 0, 0.5 or 1 with probabilities
// 1/4, 1/2, 1/4. So the 95 % interval is [0, 1], and the 40 % one (tails 0.3) is [0.5, 0.5].
TEST(ClusterBootstrapTest, TwoGroupsMatchTheThreePointDistribution) {
  const std::vector<double> v = {0, 0, 0, 1, 1, 1};
  const std::vector<int> g = {4, 4, 4, 9, 9, 9};
  auto wide = ClusterBootstrapMean(v, g);
  ASSERT_TRUE(wide.ok()) << wide.status();
  EXPECT_DOUBLE_EQ(wide->mean, 0.5);
  EXPECT_DOUBLE_EQ(wide->lo, 0.0);
  EXPECT_DOUBLE_EQ(wide->hi, 1.0);
  BootstrapOptions narrow;
  narrow.confidence = 0.4;
  auto mid = ClusterBootstrapMean(v, g, narrow);
  ASSERT_TRUE(mid.ok()) << mid.status();
  EXPECT_DOUBLE_EQ(mid->lo, 0.5);
  EXPECT_DOUBLE_EQ(mid->hi, 0.5);
}

// Ten singleton groups, five 0 and five 1: ten times a resample's mean is Binomial(10, 1/2), whose
// 2.5 % and 97.5 % quantiles are 2 and 8 (P(X <= 1) = 0.011, P(X <= 2) = 0.055). The same ten
// values in two groups (correlated items) give the wide [0, 1] of the test above.
TEST(ClusterBootstrapTest, SingletonGroupsMatchTheBinomialAndGroupingWidens) {
  const std::vector<double> v = {0, 1, 0, 1, 0, 1, 0, 1, 0, 1};
  auto singletons = ClusterBootstrapMean(v, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9});
  ASSERT_TRUE(singletons.ok()) << singletons.status();
  EXPECT_DOUBLE_EQ(singletons->lo, 0.2);
  EXPECT_DOUBLE_EQ(singletons->hi, 0.8);
  auto clustered = ClusterBootstrapMean(v, {0, 1, 0, 1, 0, 1, 0, 1, 0, 1});
  ASSERT_TRUE(clustered.ok()) << clustered.status();
  EXPECT_DOUBLE_EQ(clustered->lo, 0.0);
  EXPECT_DOUBLE_EQ(clustered->hi, 1.0);
}

// The mean weights each group by its size (it is the mean over items): a group of one 1 and a
// group of three 0 have mean 1/4, and a resample's mean is 0, 1/4 or 1 (probabilities 1/4, 1/2,
// 1/4), so the 95 % interval is [0, 1].
TEST(ClusterBootstrapTest, MeanIsOverItemsAndSeedsReproduce) {
  const std::vector<double> v = {1, 0, 0, 0};
  const std::vector<int> g = {0, 1, 1, 1};
  BootstrapOptions o;
  o.seed = 42;
  auto a = ClusterBootstrapMean(v, g, o);
  auto b = ClusterBootstrapMean(v, g, o);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_DOUBLE_EQ(a->mean, 0.25);
  EXPECT_DOUBLE_EQ(a->lo, 0.0);
  EXPECT_DOUBLE_EQ(a->hi, 1.0);
  EXPECT_EQ(a->lo, b->lo);
  EXPECT_EQ(a->hi, b->hi);
}

// A statistic undefined on some resamples (as an AUC is on one class): with two groups, one
// all 0 and one all 1, and "the mean, if both groups are in the resample", only the resamples
// that pick both count, and each of them has mean 1/2 exactly.
TEST(ClusterBootstrapTest, UndefinedResamplesAreLeftOut) {
  const std::vector<double> v = {0, 0, 1, 1};
  const std::vector<int> g = {0, 0, 1, 1};
  auto ci = ClusterBootstrap(g, [&](const std::vector<int>& items) -> std::optional<double> {
    bool zero = false, one = false;
    double sum = 0;
    for (int i : items) {
      zero = zero || v[i] == 0;
      one = one || v[i] == 1;
      sum += v[i];
    }
    if (!zero || !one) return std::nullopt;
    return sum / items.size();
  });
  ASSERT_TRUE(ci.ok()) << ci.status();
  EXPECT_DOUBLE_EQ(ci->mean, 0.5);
  EXPECT_DOUBLE_EQ(ci->lo, 0.5);
  EXPECT_DOUBLE_EQ(ci->hi, 0.5);
  int calls = 0;  // defined on the first call (every item) only
  auto never = ClusterBootstrap(g, [&](const std::vector<int>&) -> std::optional<double> {
    return calls++ == 0 ? std::optional<double>(1.0) : std::nullopt;
  });
  EXPECT_THAT(never.status().message(), HasSubstr("undefined on every resample"));
  auto undefined = ClusterBootstrap(g, [](const std::vector<int>&) -> std::optional<double> { return std::nullopt; });
  EXPECT_THAT(undefined.status().message(), HasSubstr("undefined on the items"));
}

TEST(ClusterBootstrapTest, BadInputNamesTheProblem) {
  EXPECT_THAT(ClusterBootstrapMean({}, {}).status().message(), HasSubstr("no values"));
  EXPECT_THAT(ClusterBootstrapMean({1.0}, {0, 1}).status().message(), HasSubstr("1 values but 2 group ids"));
  EXPECT_THAT(ClusterBootstrapMean({1.0, NAN}, {0, 1}).status().message(), HasSubstr("value 1 is nan"));
  BootstrapOptions o;
  o.confidence = 1.0;
  EXPECT_THAT(ClusterBootstrapMean({1.0}, {0}, o).status().message(), HasSubstr("confidence must be in (0, 1), got 1"));
  o = {};
  o.num_resamples = 0;
  EXPECT_THAT(ClusterBootstrapMean({1.0}, {0}, o).status().message(), HasSubstr("num_resamples must be >= 1, got 0"));
}

}  // namespace
}  // namespace graspd::models
