#include "models/metric/metric_neighbour_index.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "models/linalg/pairwise_distances.h"

namespace graspd::models {
namespace {

// The k smallest values seen so far, ascending; worst() is +inf until k are held (k = 0: -inf,
// nothing is ever inserted).
class SortedTopK {
 public:
  explicit SortedTopK(int k) : k_(k), items_(static_cast<std::size_t>(k)) {}
  void Clear() {
    size_ = 0;
    worst_ = k_ > 0 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity();
  }
  float worst() const { return worst_; }
  // @pre v < worst()
  void Insert(float v, int index) {
    int pos = size_ < k_ ? size_++ : k_ - 1;
    while (pos > 0 && items_[pos - 1].squared_distance > v) {
      items_[pos] = items_[pos - 1];
      --pos;
    }
    items_[pos] = {index, v};
    if (size_ == k_) worst_ = static_cast<float>(items_[k_ - 1].squared_distance);
  }
  std::vector<Neighbour> neighbours() const { return {items_.begin(), items_.begin() + size_}; }

 private:
  int k_, size_ = 0;
  float worst_ = 0.0f;
  std::vector<Neighbour> items_;
};

}  // namespace

absl::StatusOr<MetricNeighbourIndex> MetricNeighbourIndex::Create(
    const Eigen::MatrixXd& X, const Eigen::VectorXd& metric_diagonal) {
  if (X.rows() < 1 || X.cols() != metric_diagonal.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("MetricNeighbourIndex: references are ", X.rows(), " x ", X.cols(),
                     ", metric diagonal has ", metric_diagonal.size(), " entries"));
  }
  if (!X.allFinite()) {
    return absl::InvalidArgumentError("MetricNeighbourIndex: references have non-finite entries");
  }
  for (int d = 0; d < metric_diagonal.size(); ++d) {
    if (!std::isfinite(metric_diagonal[d]) || metric_diagonal[d] < 0.0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "MetricNeighbourIndex: metric diagonal entry ", d, " is ", metric_diagonal[d],
          " (need finite and >= 0)"));
    }
  }
  MetricNeighbourIndex idx;
  idx.metric_diagonal_ = metric_diagonal;
  for (int d = 0; d < metric_diagonal.size(); ++d) {
    if (metric_diagonal[d] > 0.0) idx.active_.push_back(d);
  }
  const int a = static_cast<int>(idx.active_.size());
  idx.sqrt_m_.resize(a);
  for (int c = 0; c < a; ++c) idx.sqrt_m_[c] = std::sqrt(metric_diagonal[idx.active_[c]]);
  idx.Zd_ = idx.Embed(X);
  idx.packed_ = PackedReferences(idx.Zd_.cast<float>());
  return idx;
}

Eigen::MatrixXd MetricNeighbourIndex::Embed(const Eigen::MatrixXd& Q) const {
  const int a = static_cast<int>(active_.size());
  Eigen::MatrixXd Z(Q.rows(), a);
  // z_qc = sqrt(m_{d(c)}) q_{d(c)} over active dimensions c
  for (int c = 0; c < a; ++c) Z.col(c) = sqrt_m_[c] * Q.col(active_[c]);
  return Z;
}

template <typename ToReference>
void MetricNeighbourIndex::FillExact(const Eigen::RowVectorXd& zq, const std::vector<Neighbour>& nb,
                                     ToReference to_reference, int q, NeighbourTable* table) const {
  // Exact distances in double for the selected references, re-sorted (ties -> lower index).
  std::vector<Neighbour> exact(nb.size());
  for (std::size_t c = 0; c < nb.size(); ++c) {
    exact[c] = {nb[c].index, (zq - Zd_.row(to_reference(nb[c].index))).squaredNorm()};
  }
  std::sort(exact.begin(), exact.end(), [](const Neighbour& x, const Neighbour& y) {
    return x.squared_distance < y.squared_distance ||
           (x.squared_distance == y.squared_distance && x.index < y.index);
  });
  for (std::size_t c = 0; c < exact.size(); ++c) {
    table->index(q, static_cast<int>(c)) = exact[c].index;
    table->squared_distance(q, static_cast<int>(c)) = exact[c].squared_distance;
  }
}

NeighbourTable MetricNeighbourIndex::Search(const Eigen::MatrixXd& Q, int k) const {
  NeighbourTable table, unused;
  SearchWithSubset(Q, k, {}, 0, &table, &unused);
  return table;
}

void MetricNeighbourIndex::SearchWithSubset(const Eigen::MatrixXd& Q, int k, const std::vector<int>& subset,
                                            int k_subset, NeighbourTable* all, NeighbourTable* in_subset) const {
  const int m = static_cast<int>(Q.rows());
  const int n = size();
  const int s = static_cast<int>(subset.size());
  const int kk = std::max(0, std::min(k, n));
  const int ks = std::max(0, std::min(k_subset, s));
  all->index.resize(m, kk);
  all->squared_distance.resize(m, kk);
  in_subset->index.resize(m, ks);
  in_subset->squared_distance.resize(m, ks);
  if (m == 0 || (kk == 0 && ks == 0)) return;
  const Eigen::MatrixXd Zq = Embed(Q);
  // Position of each reference in `subset`, or -1.
  std::vector<int> subset_pos(static_cast<std::size_t>(n), -1);
  for (int p = 0; p < s; ++p) subset_pos[subset[p]] = p;
  constexpr int kBlock = 64;  // query rows per product: the n x 64 distance block stays in L2
  Eigen::MatrixXf D2t;  // n x block: column r = squared distances of query r (contiguous)
  SortedTopK top_all(kk), top_subset(ks);
  const auto identity = [](int i) { return i; };
  const auto subset_row = [&subset](int p) { return subset[p]; };
  for (int b0 = 0; b0 < m; b0 += kBlock) {
    const int bm = std::min(kBlock, m - b0);
    const Eigen::MatrixXf Zb = Zq.middleRows(b0, bm).cast<float>();
    // D2^T = 1 |z_q|^2^T + |z_x|^2 1^T - 2 Zx Zq^T  (one product for both searches)
    packed_.SquaredDistances(Zb, &D2t);
    for (int r = 0; r < bm; ++r) {
      // One scan selects both lists (strict <, ascending j: ties keep the lower index).
      const float* col = D2t.data() + static_cast<std::size_t>(r) * n;
      top_all.Clear();
      top_subset.Clear();
      const auto visit = [&](int j) {
        const float v = col[j];
        if (v < top_all.worst()) top_all.Insert(v, j);
        if (v < top_subset.worst() && subset_pos[j] >= 0) top_subset.Insert(v, subset_pos[j]);
      };
      // Chunks of 16 whose minimum cannot enter either list are skipped (most of them once
      // both lists are full); the chunk minimum is a branch-free reduction.
      constexpr int kChunk = 16;
      int j = 0;
      for (; j + kChunk <= n; j += kChunk) {
        // Pairwise tree (depth 4, independent lanes) instead of a 15-long dependency chain.
        float m8[8];
        for (int t = 0; t < 8; ++t) m8[t] = std::min(col[j + t], col[j + t + 8]);
        for (int t = 0; t < 4; ++t) m8[t] = std::min(m8[t], m8[t + 4]);
        const float lo = std::min(std::min(m8[0], m8[2]), std::min(m8[1], m8[3]));
        if (!(lo < std::max(top_all.worst(), top_subset.worst()))) continue;
        for (int t = 0; t < kChunk; ++t) visit(j + t);
      }
      for (; j < n; ++j) visit(j);
      const Eigen::RowVectorXd zq = Zq.row(b0 + r);
      if (kk > 0) FillExact(zq, top_all.neighbours(), identity, b0 + r, all);
      if (ks > 0) FillExact(zq, top_subset.neighbours(), subset_row, b0 + r, in_subset);
    }
  }
}

}  // namespace graspd::models
