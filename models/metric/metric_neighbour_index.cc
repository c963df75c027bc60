#include "models/metric/metric_neighbour_index.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "absl/strings/str_cat.h"
#include "models/linalg/column_scan.h"
#include "models/linalg/pairwise_distances.h"

namespace graspd::models {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kLanes = kScanLanes;
// Query rows per distance block: n x 16 floats (128 KiB for n = 2,000) leave room in L2 for
// the packed references and the double rows the exact recompute reads.
constexpr int kQueryBlock = 16;

// The smallest float >= bound (+inf for bounds beyond float range).
float UpperFloat(double bound) {
  if (!(bound < static_cast<double>(std::numeric_limits<float>::max()))) return kInf;
  const float f = static_cast<float>(bound);
  return static_cast<double>(f) >= bound ? f : std::nextafter(f, kInf);
}

// Exact distances in double for the candidates (indices through to_reference), sorted by
// (distance, index); the first k go to row q of *table.
template <typename ToReference>
void FillExact(const double* zq, const RowMatrixXd& Zd, std::vector<Neighbour>* candidates,
               ToReference to_reference, int q, NeighbourTable* table) {
  const int a = static_cast<int>(Zd.cols());
  for (Neighbour& c : *candidates) {
    c.squared_distance = SquaredDistance(zq, Zd.data() + static_cast<std::ptrdiff_t>(to_reference(c.index)) * a, a);
  }
  std::sort(candidates->begin(), candidates->end(), [](const Neighbour& x, const Neighbour& y) {
    return x.squared_distance < y.squared_distance || (x.squared_distance == y.squared_distance && x.index < y.index);
  });
  // At least k candidates: they include the k smallest float distances. (A kSet table has no
  // distance columns.)
  const bool distances = table->squared_distance.cols() > 0;
  for (int c = 0; c < table->k(); ++c) {
    table->index(q, c) = (*candidates)[c].index;
    if (distances) table->squared_distance(q, c) = (*candidates)[c].squared_distance;
  }
}

}  // namespace

absl::StatusOr<MetricNeighbourIndex> MetricNeighbourIndex::Create(const Eigen::MatrixXd& X,
                                                                  const Eigen::VectorXd& metric_diagonal,
                                                                  DistanceKernel kernel) {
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
  for (Eigen::Index i = 0; i < idx.Zd_.rows(); ++i) {
    for (Eigen::Index c = 0; c < idx.Zd_.cols(); ++c) {
      if (std::abs(idx.Zd_(i, c)) <= kMaxEmbeddedMagnitude) continue;
      const int d = idx.active_[static_cast<std::size_t>(c)];
      return absl::InvalidArgumentError(absl::StrCat("MetricNeighbourIndex: reference ", i, " dimension ", d, " is ",
                                                     X(i, d), " with metric weight ", metric_diagonal[d],
                                                     ": embedded value beyond ", kMaxEmbeddedMagnitude));
    }
  }
  idx.max_ref_norm2_ = idx.Zd_.rowwise().squaredNorm().maxCoeff();
  idx.packed_ = PackedReferences(idx.Zd_.cast<float>(), kernel);
  return idx;
}

RowMatrixXd MetricNeighbourIndex::Embed(const Eigen::MatrixXd& Q) const {
  const int a = static_cast<int>(active_.size());
  RowMatrixXd Z(Q.rows(), a);
  // z_qc = sqrt(m_{d(c)}) q_{d(c)} over active dimensions c
  for (int c = 0; c < a; ++c) Z.col(c) = sqrt_m_[c] * Q.col(active_[c]);
  return Z;
}

RowMatrixXd MetricNeighbourIndex::EmbedStandardizedClipped(const Eigen::MatrixXd& X, const Eigen::VectorXd& mean,
                                                          const Eigen::VectorXd& sd, double clip,
                                                          bool* all_finite) const {
  const int a = static_cast<int>(active_.size());
  const Eigen::Index m = X.rows();
  RowMatrixXd Z(m, a);
  // Blocks of 128 rows: per active column a contiguous run of X (column-major) is read and
  // transformed (vectorized), then written into the block's rows of Z, which stay in cache.
  constexpr Eigen::Index kRows = 128;
  constexpr double kMaxFinite = std::numeric_limits<double>::max();
  unsigned not_finite = 0;  // |x| <= DBL_MAX is false exactly for inf and NaN
  double t[kRows];
  for (Eigen::Index q0 = 0; q0 < m; q0 += kRows) {
    const Eigen::Index rows = std::min(kRows, m - q0);
    for (int c = 0; c < a; ++c) {
      const int d = active_[static_cast<std::size_t>(c)];
      const double* x = X.data() + static_cast<std::ptrdiff_t>(d) * m + q0;
      const double mu = mean[d], s = sd[d], w = sqrt_m_[c];
      // The next block's run of this column, a block of work ahead (104 interleaved runs are
      // more than the hardware prefetcher follows).
      if (q0 + kRows < m) {
        const char* next = reinterpret_cast<const char*>(x + kRows);
        const Eigen::Index bytes = std::min(kRows, m - q0 - kRows) * static_cast<Eigen::Index>(sizeof(double));
        for (Eigen::Index byte = 0; byte < bytes; byte += 64) __builtin_prefetch(next + byte);
      }
      // TransformClipped: (x - mean) / sd, then max(-clip), then min(clip); Embed: sqrt(m) z.
      for (Eigen::Index i = 0; i < rows; ++i) t[i] = w * std::min(std::max((x[i] - mu) / s, -clip), clip);
      for (Eigen::Index i = 0; i < rows; ++i) not_finite |= std::abs(x[i]) <= kMaxFinite ? 0u : 1u;
      double* z = Z.data() + q0 * a + c;
      for (Eigen::Index i = 0; i < rows; ++i) z[i * a] = t[i];
    }
  }
  const bool finite = not_finite == 0;
  if (all_finite != nullptr) *all_finite = finite;
  return Z;
}

double MetricNeighbourIndex::MaxEmbeddedMagnitude(double clip) const {
  double bound = 0.0;
  for (Eigen::Index c = 0; c < sqrt_m_.size(); ++c) bound = std::max(bound, sqrt_m_[c] * clip);
  return bound;
}

NeighbourTable MetricNeighbourIndex::Search(const Eigen::MatrixXd& Q, int k) const {
  NeighbourTable table, unused;
  SearchWithSubset(Q, k, {}, 0, &table, &unused);
  return table;
}

void MetricNeighbourIndex::SearchWithSubset(const Eigen::MatrixXd& Q, int k, const std::vector<int>& subset,
                                            int k_subset, NeighbourTable* all, NeighbourTable* in_subset) const {
  SearchEmbeddedWithSubset(Embed(Q), k, subset, k_subset, all, in_subset);
}

void MetricNeighbourIndex::SearchEmbeddedWithSubset(const RowMatrixXd& Zq, int k, const std::vector<int>& subset,
                                                    int k_subset, NeighbourTable* all,
                                                    NeighbourTable* in_subset, NeighbourOrder all_order) const {
  const int m = static_cast<int>(Zq.rows());
  const int n = size();
  const int s = static_cast<int>(subset.size());
  const int kk = std::max(0, std::min(k, n));
  const int ks = std::max(0, std::min(k_subset, s));
  all->index.resize(m, kk);
  const bool set_only = all_order == NeighbourOrder::kSet;
  all->squared_distance.resize(m, set_only ? 0 : kk);
  in_subset->index.resize(m, ks);
  in_subset->squared_distance.resize(m, ks);
  if (m == 0 || (kk == 0 && ks == 0)) return;
  // Position of each reference in `subset` (or -1), and membership as an additive penalty
  // (0 inside, +inf outside) for LaneMinima.
  std::vector<int> subset_pos(static_cast<std::size_t>(n), -1);
  std::vector<float> penalty;
  if (ks > 0) penalty.assign(static_cast<std::size_t>(n), kInf);
  for (int p = 0; p < s; ++p) {
    subset_pos[subset[p]] = p;
    if (ks > 0) penalty[subset[p]] = 0.0f;
  }
  // margin_q = 2 e_q, e_q = c (|z_q|^2 + max_x |z_x|^2) + c_abs: the kernel's error bound (header).
  const Eigen::VectorXd margin =
      2.0 * (packed_.ErrorBoundFactor() * (Zq.rowwise().squaredNorm().array() + max_ref_norm2_) +
             packed_.AbsoluteErrorBound()).matrix();
  const auto identity = [](int i) { return i; };
  const auto subset_row = [&subset](int p) { return subset[p]; };
  Eigen::MatrixXf D2t;  // n x block: column r = float squared distances of query b0 + r
  float lane_all[kLanes], lane_subset[kLanes];
  std::vector<float> block_min(static_cast<std::size_t>(n / kLanes * kBlockMinima) + 1);  // LaneMinima's, per query
  // Per query of a block: candidates of both lists. Phase 1 selects them for every query of
  // the block and requests their double rows; phase 2 recomputes exactly, by which time most
  // rows have arrived (they are scattered over the references, usually outside L2).
  std::vector<std::vector<Neighbour>> cand_all(kQueryBlock), cand_subset(kQueryBlock);
  // kSet: row q of *all is already written (exactly kk candidates, no recompute).
  bool all_done[kQueryBlock];
  std::vector<int> hits(static_cast<std::size_t>(n));  // IndicesAtMost's output
  const bool simd_scan = packed_.kernel() == DistanceKernel::kAvx512 || packed_.kernel() == DistanceKernel::kAmx;
  const auto prefetch_row = [this](int row) {
    const char* p = reinterpret_cast<const char*>(Zd_.data() + static_cast<std::ptrdiff_t>(row) * Zd_.cols());
    for (std::size_t byte = 0; byte < Zd_.cols() * sizeof(double); byte += 64) __builtin_prefetch(p + byte);
  };
  for (int b0 = 0; b0 < m; b0 += kQueryBlock) {
    const int bm = std::min(kQueryBlock, m - b0);
    packed_.SquaredDistances(Zq.middleRows(b0, bm).cast<float>(), &D2t);
    for (int r = 0; r < bm; ++r) {
      const int q = b0 + r;
      const float* col = D2t.data() + static_cast<std::ptrdiff_t>(r) * n;
      // Bounds B = T' + 2 e_q >= T + 2 e_q (T' from the lane minima): every reference whose
      // float distance is <= B is a candidate; they include every exact k-nearest (header).
      float bound_all = -kInf, bound_subset = -kInf;
      LaneMinima(col, ks > 0 ? penalty.data() : nullptr, n, lane_all, lane_subset, simd_scan, block_min.data());
      if (kk > 0) bound_all = UpperFloat(static_cast<double>(KthSmallestLane(lane_all, kk, simd_scan)) + margin[q]);
      if (ks > 0) bound_subset = UpperFloat(static_cast<double>(KthSmallestLane(lane_subset, ks, simd_scan)) + margin[q]);
      cand_all[r].clear();
      cand_subset[r].clear();
      const int num_hits = IndicesAtMost(col, n, std::max(bound_all, bound_subset), hits.data(), simd_scan, block_min.data());
      for (int h = 0; h < num_hits; ++h) {
        const int j = hits[static_cast<std::size_t>(h)];
        if (col[j] <= bound_all) cand_all[r].push_back({j, col[j]});
        if (ks > 0 && col[j] + penalty[j] <= bound_subset) cand_subset[r].push_back({subset_pos[j], col[j]});
      }
      // Exactly kk candidates are the kk nearest (header): ascending index, as found.
      all_done[r] = set_only && kk > 0 && static_cast<int>(cand_all[r].size()) == kk;
      if (all_done[r]) {
        for (int c = 0; c < kk; ++c) all->index(q, c) = cand_all[r][static_cast<std::size_t>(c)].index;
      }
      for (int h = 0; h < num_hits; ++h) {
        const int j = hits[static_cast<std::size_t>(h)];
        if ((!all_done[r] && col[j] <= bound_all) || (ks > 0 && col[j] + penalty[j] <= bound_subset)) prefetch_row(j);
      }
    }
    for (int r = 0; r < bm; ++r) {
      const int q = b0 + r;
      const double* zq = Zq.data() + static_cast<std::ptrdiff_t>(q) * Zq.cols();
      if (kk > 0 && !all_done[r]) FillExact(zq, Zd_, &cand_all[r], identity, q, all);
      if (ks > 0) FillExact(zq, Zd_, &cand_subset[r], subset_row, q, in_subset);
    }
  }
}

}  // namespace graspd::models
