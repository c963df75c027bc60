#include "grasp/cloud/kdtree.h"

#include <algorithm>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace grasp {
namespace {

std::vector<Eigen::Vector3f> RandomPoints(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  std::vector<Eigen::Vector3f> pts(n);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  return pts;
}

/// (squared distance, index) of every point, ascending.
std::vector<std::pair<float, std::uint32_t>> BruteForce(const std::vector<Eigen::Vector3f>& pts,
                                                        const Eigen::Vector3f& q) {
  std::vector<std::pair<float, std::uint32_t>> all;
  for (std::uint32_t i = 0; i < pts.size(); ++i) all.push_back({(pts[i] - q).squaredNorm(), i});
  std::sort(all.begin(), all.end());
  return all;
}

TEST(KdTreeTest, KnnMatchesBruteForce) {
  const auto pts = RandomPoints(3000, 7);
  const KdTree tree(&pts);
  const auto queries = RandomPoints(50, 8);
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  for (const auto& q : queries) {
    for (int k : {1, 5, 17}) {
      tree.Knn(q, k, &idx, &d2);
      const auto truth = BruteForce(pts, q);
      ASSERT_EQ(idx.size(), static_cast<std::size_t>(k));
      ASSERT_EQ(d2.size(), idx.size());
      for (int j = 0; j < k; ++j) {
        EXPECT_NEAR(d2[j], truth[j].first, 1e-9f) << "rank " << j;
        EXPECT_NEAR((pts[idx[j]] - q).squaredNorm(), d2[j], 1e-9f);
        if (j > 0) EXPECT_LE(d2[j - 1], d2[j]);
      }
    }
  }
}

TEST(KdTreeTest, RadiusMatchesBruteForce) {
  const auto pts = RandomPoints(3000, 9);
  const KdTree tree(&pts);
  const auto queries = RandomPoints(50, 10);
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  for (const auto& q : queries) {
    const float r = 0.03f;
    tree.Radius(q, r, &idx, &d2);
    std::vector<std::uint32_t> expected;
    for (const auto& [d, i] : BruteForce(pts, q)) {
      if (d <= r * r) expected.push_back(i);
    }
    std::vector<std::uint32_t> got = idx;
    std::sort(got.begin(), got.end());
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(got, expected);
    EXPECT_TRUE(std::is_sorted(d2.begin(), d2.end()));
  }
}

TEST(KdTreeTest, KnnReturnsAllPointsWhenKExceedsSize) {
  const auto pts = RandomPoints(4, 11);
  const KdTree tree(&pts);
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  tree.Knn(Eigen::Vector3f::Zero(), 10, &idx, &d2);
  EXPECT_EQ(idx.size(), 4u);
  std::sort(idx.begin(), idx.end());
  EXPECT_EQ(idx, (std::vector<std::uint32_t>{0, 1, 2, 3}));
}

TEST(KdTreeTest, DegenerateQueriesReturnNothing) {
  const auto pts = RandomPoints(100, 12);
  const KdTree tree(&pts);
  std::vector<std::uint32_t> idx{1, 2};
  std::vector<float> d2{1.f};
  tree.Radius(Eigen::Vector3f::Zero(), 0.0f, &idx, &d2);
  EXPECT_TRUE(idx.empty());
  EXPECT_TRUE(d2.empty());
  tree.Knn(Eigen::Vector3f::Zero(), 0, &idx, &d2);
  EXPECT_TRUE(idx.empty());

  const std::vector<Eigen::Vector3f> none;
  const KdTree empty(&none);
  empty.Knn(Eigen::Vector3f::Zero(), 3, &idx, &d2);
  EXPECT_TRUE(idx.empty());
  empty.Radius(Eigen::Vector3f::Zero(), 1.0f, &idx, &d2);
  EXPECT_TRUE(idx.empty());
}

TEST(KdTreeTest, MovedTreeStillAnswers) {
  const auto pts = RandomPoints(200, 13);
  KdTree a(&pts);
  KdTree b = std::move(a);
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  b.Knn(pts[42], 1, &idx, &d2);
  ASSERT_EQ(idx.size(), 1u);
  EXPECT_EQ(idx[0], 42u);
  EXPECT_FLOAT_EQ(d2[0], 0.0f);
}

}  // namespace
}  // namespace grasp
