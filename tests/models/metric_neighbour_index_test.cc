// Exactness of the fused float search (MetricNeighbourIndex): every distance kernel must
// return the neighbours, order and double values of a brute-force double search, including
// ties, near-ties below float resolution, k > n, subsets and zero metric weights.
#include "models/metric/metric_neighbour_index.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "models/linalg/pairwise_distances.h"
#include "models/metric/standardizer.h"

namespace graspd::models {
namespace {

const DistanceKernel kKernels[] = {DistanceKernel::kAmx, DistanceKernel::kAvx512, DistanceKernel::kAvx2, DistanceKernel::kPortable};

// The k nearest rows of `rows` (indices into X) to q in metric m, by (double distance, index).
std::vector<Neighbour> BruteForce(const Eigen::MatrixXd& X, const Eigen::VectorXd& m, const Eigen::RowVectorXd& q,
                                  const std::vector<int>& rows, int k) {
  // Same embedding and the same fixed-order sum as the index (its contract).
  std::vector<int> active;
  for (int d = 0; d < m.size(); ++d) {
    if (m[d] > 0.0) active.push_back(d);
  }
  const int a = static_cast<int>(active.size());
  std::vector<double> zq(a), zx(a);
  for (int c = 0; c < a; ++c) zq[c] = std::sqrt(m[active[c]]) * q[active[c]];
  std::vector<Neighbour> all;
  for (int p = 0; p < static_cast<int>(rows.size()); ++p) {
    for (int c = 0; c < a; ++c) zx[c] = std::sqrt(m[active[c]]) * X(rows[p], active[c]);
    all.push_back({p, SquaredDistance(zq.data(), zx.data(), a)});
  }
  std::sort(all.begin(), all.end(), [](const Neighbour& x, const Neighbour& y) {
    return x.squared_distance < y.squared_distance || (x.squared_distance == y.squared_distance && x.index < y.index);
  });
  all.resize(std::min<std::size_t>(all.size(), static_cast<std::size_t>(std::max(k, 0))));
  return all;
}

void ExpectTable(const NeighbourTable& t, int q, const std::vector<Neighbour>& want, const std::string& what) {
  ASSERT_EQ(t.k(), static_cast<int>(want.size())) << what;
  for (int c = 0; c < t.k(); ++c) {
    EXPECT_EQ(t.index(q, c), want[c].index) << what << " query " << q << " rank " << c;
    EXPECT_EQ(t.squared_distance(q, c), want[c].squared_distance) << what << " query " << q << " rank " << c;
  }
}

void CheckAgainstBruteForce(const Eigen::MatrixXd& X, const Eigen::VectorXd& m, const Eigen::MatrixXd& Q, int k,
                            const std::vector<int>& subset, int k_subset, const std::string& what) {
  std::vector<int> everyone(static_cast<std::size_t>(X.rows()));
  for (int i = 0; i < X.rows(); ++i) everyone[i] = i;
  for (DistanceKernel kernel : kKernels) {
    auto index = MetricNeighbourIndex::Create(X, m, kernel);
    ASSERT_TRUE(index.ok()) << index.status();
    const std::string label = what + " kernel " + std::to_string(static_cast<int>(index->kernel()));
    NeighbourTable all, in_subset;
    index->SearchWithSubset(Q, k, subset, k_subset, &all, &in_subset);
    ASSERT_EQ(all.index.rows(), Q.rows());
    for (int q = 0; q < Q.rows(); ++q) {
      ExpectTable(all, q, BruteForce(X, m, Q.row(q), everyone, k), label + " all");
      ExpectTable(in_subset, q, BruteForce(X, m, Q.row(q), subset, k_subset), label + " subset");
    }
    // Search is the subset-free case.
    const NeighbourTable plain = index->Search(Q, k);
    EXPECT_EQ(plain.index, all.index) << label;
    EXPECT_EQ(plain.squared_distance, all.squared_distance) << label;
    // NeighbourOrder::kSet: the same neighbours as a set (those of queries with exactly k
    // candidates are not recomputed), no distances; the subset table is unchanged.
    NeighbourTable set_all, set_subset;
    index->SearchEmbeddedWithSubset(index->Embed(Q), k, subset, k_subset, &set_all, &set_subset, NeighbourOrder::kSet);
    ASSERT_EQ(set_all.index.rows(), Q.rows()) << label;
    ASSERT_EQ(set_all.k(), all.k()) << label;
    EXPECT_EQ(set_all.squared_distance.cols(), 0) << label;
    for (int q = 0; q < Q.rows(); ++q) {
      std::vector<int> got, want;
      for (int c = 0; c < set_all.k(); ++c) got.push_back(set_all.index(q, c));
      for (const Neighbour& nb : BruteForce(X, m, Q.row(q), everyone, k)) want.push_back(nb.index);
      std::sort(got.begin(), got.end());
      std::sort(want.begin(), want.end());
      EXPECT_EQ(got, want) << label << " set query " << q;
    }
    EXPECT_EQ(set_subset.index, in_subset.index) << label;
    EXPECT_EQ(set_subset.squared_distance, in_subset.squared_distance) << label;
  }
}

Eigen::MatrixXd Gaussian(int rows, int cols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd X(rows, cols);
  for (int i = 0; i < X.size(); ++i) X.data()[i] = normal(rng);
  return X;
}

TEST(MetricNeighbourIndexExactTest, RandomDataOnRaggedSizesMatchesBruteForce) {
  // Sizes leave partial panels (16, 48 references; 6, 8 queries), partial 64-lane groups and
  // more than one 48-query block.
  const std::vector<std::tuple<int, int, int>> sizes = {{2000, 104, 100}, {97, 13, 61}, {49, 3, 7}, {5, 1, 3}};
  for (const auto& [n, D, m] : sizes) {
    const Eigen::MatrixXd X = Gaussian(n, D, 1 + n);
    const Eigen::MatrixXd Q = Gaussian(m, D, 2 + n);
    Eigen::VectorXd w = (Gaussian(D, 1, 3 + n).array().abs() + 0.1).matrix();
    if (D > 2) w[1] = 0.0;  // a dimension LMNN switched off
    std::vector<int> subset;
    for (int i = 0; i < n; i += 3) subset.push_back(i);
    CheckAgainstBruteForce(X, w, Q, 5, subset, 4, "n " + std::to_string(n));
  }
}

TEST(MetricNeighbourIndexExactTest, TiesAndNearTiesBelowFloatResolution) {
  // References: exact duplicates (ties in double -> lower index first) and copies moved by
  // 1e-9 (equal in float, different in double) around the k-th place.
  Eigen::MatrixXd X = Gaussian(300, 20, 7);
  const Eigen::MatrixXd Q = Gaussian(30, 20, 8);
  for (int q = 0; q < Q.rows(); ++q) {
    const int base = 10 * q;
    for (int c = 0; c < 4; ++c) X.row(base + c) = Q.row(q) + Eigen::RowVectorXd::Constant(20, 0.3);
    // Later rows closer in double by less than float resolution: must rank first.
    X(base + 4, 0) = Q(q, 0) + 0.3 - 1e-9;
    X.row(base + 4).tail(19) = X.row(base).tail(19);
    X.row(base + 5) = X.row(base);
    X(base + 5, 1) += 1e-9;
  }
  std::vector<int> subset;
  for (int i = 1; i < 300; i += 2) subset.push_back(i);
  for (int k : {1, 3, 5, 6}) {
    CheckAgainstBruteForce(X, Eigen::VectorXd::Ones(20), Q, k, subset, k, "ties k " + std::to_string(k));
  }
}

TEST(MetricNeighbourIndexExactTest, KLargerThanReferencesSubsetOrLanes) {
  const Eigen::MatrixXd X = Gaussian(70, 6, 9);
  const Eigen::MatrixXd Q = Gaussian(9, 6, 10);
  const std::vector<int> subset = {3, 9, 40};
  // k > n, k_subset > |subset|, k > the 64 lanes of the bound, and k = 0.
  CheckAgainstBruteForce(X, Eigen::VectorXd::Ones(6), Q, 100, subset, 10, "k > n");
  CheckAgainstBruteForce(X, Eigen::VectorXd::Ones(6), Q, 66, subset, 0, "k > lanes");
  CheckAgainstBruteForce(X, Eigen::VectorXd::Ones(6), Q, 0, subset, 2, "k = 0");
  CheckAgainstBruteForce(X, Eigen::VectorXd::Ones(6), Q, 5, {}, 5, "empty subset");
}

TEST(MetricNeighbourIndexExactTest, ConstantReferencesAllTie) {
  // Every reference at the same distance: the k lowest indices, in order.
  const Eigen::MatrixXd X = Eigen::MatrixXd::Constant(150, 4, 2.5);
  const Eigen::MatrixXd Q = Gaussian(5, 4, 11);
  CheckAgainstBruteForce(X, Eigen::VectorXd::Ones(4), Q, 7, {149, 148, 10}, 2, "constant");
}

TEST(MetricNeighbourIndexExactTest, LargeOffsetsKeepExactOrder) {
  // |z|^2 >> distances: the float expansion |x|^2 + |q|^2 - 2 x.q loses most digits; the
  // error margin must still keep every true neighbour.
  Eigen::MatrixXd X = Gaussian(400, 10, 12).array() * 1e-2 + 300.0;
  Eigen::MatrixXd Q = Gaussian(20, 10, 13).array() * 1e-2 + 300.0;
  CheckAgainstBruteForce(X, Eigen::VectorXd::Ones(10), Q, 5, {0, 1, 2, 3, 4, 5, 6, 7}, 3, "offset");
}

TEST(MetricNeighbourIndexExactTest, SetOrderAtTheKthPlaceTies) {
  // Duplicates exactly at the k-th place (k = 5): the kSet search must pick the same one of
  // the tied references as the exact search (lower index), and duplicates inside the k (the
  // candidate count is then still k) must both be kept.
  Eigen::MatrixXd X = Gaussian(400, 12, 31);
  const Eigen::MatrixXd Q = Gaussian(20, 12, 32);
  for (int q = 0; q < Q.rows(); ++q) {
    const int base = 20 * q;
    for (int c = 0; c < 6; ++c) X.row(base + c) = Q.row(q) + Eigen::RowVectorXd::Constant(12, 0.05 * (c < 4 ? c : 4));
    X.row(base + 7) = X.row(base + 1);  // a tie inside the five nearest
  }
  for (int k : {3, 5, 7}) CheckAgainstBruteForce(X, Eigen::VectorXd::Ones(12), Q, k, {1, 5, 7, 9}, 2, "kth ties k " + std::to_string(k));
}

TEST(MetricNeighbourIndexTest, EmbedStandardizedClippedEqualsEmbedOfTransformClipped) {
  // Ragged row count (blocks of 8), a switched-off dimension, values clipped on both sides,
  // a histogram column (mean 0, sd 1) and a constant one.
  const int n = 43, D = 9;
  Eigen::MatrixXd X = Gaussian(n, D, 41) * 3.0;
  X.col(4).setConstant(2.0);
  X(5, 2) = 40.0;
  X(6, 2) = -40.0;
  std::vector<bool> histogram(D, false);
  histogram[7] = true;
  const Standardizer standardizer = *Standardizer::Fit(Gaussian(200, D, 42), histogram);
  Eigen::VectorXd m = (Gaussian(D, 1, 43).array().abs() + 0.2).matrix();
  m[3] = 0.0;
  const auto index = MetricNeighbourIndex::Create(Gaussian(30, D, 44), m);
  ASSERT_TRUE(index.ok()) << index.status();
  const RowMatrixXd want = index->Embed(standardizer.TransformClipped(X));
  const RowMatrixXd got = index->EmbedStandardizedClipped(X, standardizer.mean(), standardizer.sd(), kStandardizedClip);
  ASSERT_EQ(got.rows(), want.rows());
  ASSERT_EQ(got.cols(), want.cols());
  for (Eigen::Index r = 0; r < got.rows(); ++r) {
    for (Eigen::Index c = 0; c < got.cols(); ++c) EXPECT_EQ(got(r, c), want(r, c)) << "row " << r << " column " << c;
  }
  EXPECT_GE(index->MaxEmbeddedMagnitude(kStandardizedClip), want.cwiseAbs().maxCoeff());
  EXPECT_EQ(index->MaxEmbeddedMagnitude(kStandardizedClip), m.cwiseSqrt().maxCoeff() * kStandardizedClip);
}

TEST(MetricNeighbourIndexTest, ReferencesBeyondTheSearchRangeAreRejected) {
  Eigen::MatrixXd X = Gaussian(20, 3, 14);
  X(3, 1) = 1e20;
  const auto index = MetricNeighbourIndex::Create(X, Eigen::VectorXd::Ones(3));
  ASSERT_FALSE(index.ok());
  EXPECT_EQ(index.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(index.status().message().find("reference 3 dimension 1 is 1e+20"), std::string::npos) << index.status();
  // The same value in a dimension the metric switches off is never embedded: accepted.
  Eigen::VectorXd m = Eigen::VectorXd::Ones(3);
  m[1] = 0.0;
  EXPECT_TRUE(MetricNeighbourIndex::Create(X, m).ok());
}

TEST(MetricNeighbourIndexExactTest, NearTiesBetweenBfloat16AndFloatResolution) {
  // Neighbours whose distances differ by 1e-3 .. 1e-6 relative: the same in one bfloat16
  // (8 bits), apart in float. The AMX path's split inner product and its wider margin must
  // still return exactly the brute-force order; the other paths must too.
  Eigen::MatrixXd X = Gaussian(640, 40, 21);
  const Eigen::MatrixXd Q = Gaussian(32, 40, 22);
  for (int q = 0; q < Q.rows(); ++q) {
    for (int c = 0; c < 12; ++c) {
      X.row(20 * q + c) = Q.row(q) + Eigen::RowVectorXd::Constant(40, 0.25);
      X(20 * q + c, c % 40) += (c % 2 ? 1.0 : -1.0) * std::pow(10.0, -3.0 - c / 4.0);
    }
  }
  Eigen::VectorXd m = Eigen::VectorXd::Ones(40);
  m[3] = 7.5;
  m[17] = 0.0;
  std::vector<int> subset;
  for (int i = 0; i < 640; i += 3) subset.push_back(i);
  for (int k : {1, 5, 9}) CheckAgainstBruteForce(X, m, Q, k, subset, k, "bf16 near ties k " + std::to_string(k));
}

}  // namespace
}  // namespace graspd::models
