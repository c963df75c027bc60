#include "models/metric/knn_classifier.h"

#include <algorithm>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "models/metric/metric_neighbour_index.h"
#include "models/metric/standardizer.h"

namespace graspd::models {
namespace {

TEST(KnnClassifierTest, VotesAreNeighbourFractionsInTheLearnedMetric) {
  // Dimension 0 carries the class; dimension 1 is a large nuisance that LMNN switched off.
  Eigen::MatrixXd X(6, 2);
  X << 0.0, 50.0,
       0.2, -40.0,
       0.4, 10.0,
       5.0, 0.0,
       5.2, 1.0,
       5.4, -1.0;
  Eigen::VectorXi y(6);
  y << 7, 7, 7, 3, 3, 3;
  Eigen::VectorXd m(2);
  m << 1.0, 0.0;
  auto knn = KnnClassifier::Create(X, y, m, 3);
  ASSERT_TRUE(knn.ok()) << knn.status();
  EXPECT_EQ(knn->classes(), (std::vector<int>{3, 7}));
  Eigen::MatrixXd Q(2, 2);
  Q << 0.1, -100.0,   // near class 7 in dim 0
       2.8, 0.0;      // neighbours 0.4 (7), 5.0 (3), 5.2 (3)
  const KnnPrediction p = knn->Predict(Q);
  EXPECT_EQ(p.labels[0], 7);
  EXPECT_DOUBLE_EQ(p.votes(0, knn->ClassColumn(7)), 1.0);
  EXPECT_EQ(p.labels[1], 3);
  EXPECT_DOUBLE_EQ(p.votes(1, knn->ClassColumn(3)), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(p.votes(1, knn->ClassColumn(7)), 1.0 / 3.0);
  EXPECT_EQ(knn->ClassColumn(5), -1);
  // Euclidean metric: the nuisance dimension dominates and the first query flips.
  auto euclid = KnnClassifier::Create(X, y, Eigen::VectorXd::Ones(2), 3);
  ASSERT_TRUE(euclid.ok());
  EXPECT_DOUBLE_EQ(euclid->Predict(Q).votes(0, euclid->ClassColumn(7)), 1.0 / 3.0);
}

TEST(KnnClassifierTest, MultiClassTieGoesToNearestNeighbourClass) {
  Eigen::MatrixXd X(4, 1);
  X << 0.0, 1.0, 2.0, 10.0;
  Eigen::VectorXi y(4);
  y << 1, 2, 3, 3;
  auto knn = KnnClassifier::Create(X, y, Eigen::VectorXd::Ones(1), 3);
  ASSERT_TRUE(knn.ok());
  Eigen::MatrixXd Q(1, 1);
  Q << 1.2;  // neighbours: 1.0 (2), 2.0 (3), 0.0 (1): a three-way tie -> class 2 (nearest)
  const KnnPrediction p = knn->Predict(Q);
  EXPECT_EQ(p.labels[0], 2);
  EXPECT_NEAR(p.votes.row(0).sum(), 1.0, 1e-15);
}

TEST(KnnClassifierTest, OrderFreeVoteFromASetSearchEqualsTheExactVote) {
  // Binary labels, odd k: no tie, so a kSet table (any order) gives the same labels and votes
  // as the exact, ordered one, and both the brute-force count. Duplicated rows of both classes
  // tie at the k-th place.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd X(300, 6), Q(80, 6);
  for (int i = 0; i < X.size(); ++i) X.data()[i] = normal(rng);
  for (int i = 0; i < Q.size(); ++i) Q.data()[i] = normal(rng);
  Eigen::VectorXi y(300);
  for (int i = 0; i < 300; ++i) y[i] = (i * 7) % 3 == 0 ? 1 : 0;
  for (int q = 0; q < 40; ++q) {
    for (int c = 0; c < 6; ++c) X.row(3 * q + c % 3 + 151 * (c / 3)) = Q.row(q) + Eigen::RowVectorXd::Constant(6, 0.1 * (c % 3));
  }
  const Eigen::VectorXd m = (Eigen::VectorXd(6) << 1.0, 0.5, 2.0, 0.0, 1.5, 1.0).finished();
  for (int k : {1, 3, 5, 7}) {
    auto knn = KnnClassifier::Create(X, y, m, k);
    ASSERT_TRUE(knn.ok());
    ASSERT_TRUE(knn->VoteIsOrderFree());
    NeighbourTable set_all, unused;
    knn->index().SearchEmbeddedWithSubset(knn->index().Embed(Q), k, {}, 0, &set_all, &unused, NeighbourOrder::kSet);
    const KnnPrediction from_set = knn->PredictFromNeighbours(set_all);
    const KnnPrediction exact = knn->Predict(Q);
    EXPECT_EQ(from_set.labels, exact.labels) << "k " << k;
    EXPECT_EQ(from_set.votes, exact.votes) << "k " << k;
    // Brute force: the k smallest (distance, index) in the metric, counted.
    for (int q = 0; q < Q.rows(); ++q) {
      std::vector<std::pair<double, int>> d;
      for (int i = 0; i < X.rows(); ++i) d.push_back({(X.row(i) - Q.row(q)).cwiseAbs2().dot(m), i});
      std::sort(d.begin(), d.end());
      int positives = 0;
      for (int c = 0; c < k; ++c) positives += y[d[c].second];
      EXPECT_EQ(from_set.votes(q, knn->ClassColumn(1)), static_cast<double>(positives) / k) << "k " << k << " q " << q;
      EXPECT_EQ(from_set.labels[q], 2 * positives > k ? 1 : 0) << "k " << k << " q " << q;
    }
  }
  // Ties are possible: even k, three classes, or fewer references than an odd k.
  EXPECT_FALSE(KnnClassifier::Create(X, y, m, 4)->VoteIsOrderFree());
  Eigen::VectorXi y3 = y;
  y3[0] = 2;
  EXPECT_FALSE(KnnClassifier::Create(X, y3, m, 5)->VoteIsOrderFree());
  EXPECT_FALSE(KnnClassifier::Create(X.topRows(4), y.head(4), m, 5)->VoteIsOrderFree());
  EXPECT_TRUE(KnnClassifier::Create(X.topRows(3), y.head(3), m, 5)->VoteIsOrderFree());
}

TEST(MetricNeighbourIndexTest, BatchedSearchMatchesBruteForce) {
  Eigen::MatrixXd X = Eigen::MatrixXd::Random(700, 5);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Random(600, 5);  // more than one GEMM block
  Eigen::VectorXd m(5);
  m << 0.3, 0.0, 2.0, 1.0, 0.05;
  auto index = MetricNeighbourIndex::Create(X, m);
  ASSERT_TRUE(index.ok());
  EXPECT_EQ(index->active_dimensions(), (std::vector<int>{0, 2, 3, 4}));
  const NeighbourTable nb = index->Search(Q, 4);
  ASSERT_EQ(nb.k(), 4);
  for (int q = 0; q < Q.rows(); q += 37) {
    Eigen::VectorXd d2(X.rows());
    for (int j = 0; j < X.rows(); ++j) d2[j] = ((Q.row(q) - X.row(j)).array().square() * m.transpose().array()).sum();
    Eigen::VectorXd sorted = d2;
    std::sort(sorted.data(), sorted.data() + sorted.size());
    for (int c = 0; c < 4; ++c) {
      EXPECT_NEAR(nb.squared_distance(q, c), sorted[c], 1e-12);
      EXPECT_NEAR(d2[nb.index(q, c)], sorted[c], 1e-12);
    }
  }
  Eigen::VectorXd bad = m;
  bad[1] = -1.0;
  EXPECT_FALSE(MetricNeighbourIndex::Create(X, bad).ok());
}

TEST(StandardizerTest, UnitVarianceExceptHistogramsAndConstantColumns) {
  Eigen::MatrixXd X(4, 4);
  X << 1.0, 0.2, 5.0, 10.0,
       3.0, 0.3, 5.0, 20.0,
       5.0, 0.1, 5.0, 30.0,
       7.0, 0.4, 5.0, 40.0;
  auto s = Standardizer::Fit(X, {false, true, false, false});
  ASSERT_TRUE(s.ok()) << s.status();
  const Eigen::MatrixXd Z = s->Transform(X);
  // column 0: mean 4, population sd sqrt(5)
  EXPECT_DOUBLE_EQ(s->mean()[0], 4.0);
  EXPECT_NEAR(s->sd()[0], std::sqrt(5.0), 1e-15);
  EXPECT_NEAR(Z.col(0).squaredNorm() / 4.0, 1.0, 1e-14);
  EXPECT_NEAR(Z.col(3).squaredNorm() / 4.0, 1.0, 1e-14);
  EXPECT_EQ(Z.col(1), X.col(1));          // histogram passes through
  EXPECT_DOUBLE_EQ(s->sd()[2], 1.0);      // constant column: sd = 1, only centred
  EXPECT_EQ(Z.col(2), Eigen::VectorXd::Zero(4));
  EXPECT_FALSE(Standardizer::Fit(X, {true}).ok());
  auto copy = Standardizer::FromParameters(s->mean(), s->sd(), s->histogram_mask());
  ASSERT_TRUE(copy.ok());
  EXPECT_EQ(copy->Transform(X), Z);
}

}  // namespace
}  // namespace graspd::models
