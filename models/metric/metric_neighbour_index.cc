#include "models/metric/metric_neighbour_index.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "models/linalg/pairwise_distances.h"

namespace graspd::models {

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
  idx.Zf_ = idx.Zd_.cast<float>();
  idx.z2_ = idx.Zf_.rowwise().squaredNorm();
  return idx;
}

Eigen::MatrixXd MetricNeighbourIndex::Embed(const Eigen::MatrixXd& Q) const {
  const int a = static_cast<int>(active_.size());
  Eigen::MatrixXd Z(Q.rows(), a);
  // z_qc = sqrt(m_{d(c)}) q_{d(c)} over active dimensions c
  for (int c = 0; c < a; ++c) Z.col(c) = sqrt_m_[c] * Q.col(active_[c]);
  return Z;
}

NeighbourTable MetricNeighbourIndex::Search(const Eigen::MatrixXd& Q, int k) const {
  const int m = static_cast<int>(Q.rows());
  const int n = size();
  const int kk = std::max(0, std::min(k, n));
  NeighbourTable table;
  table.index.resize(m, kk);
  table.squared_distance.resize(m, kk);
  if (m == 0 || kk == 0) return table;
  const Eigen::MatrixXd Zq = Embed(Q);
  constexpr int kBlock = 256;  // query rows per GEMM: bounds the distance block to n x 256
  Eigen::MatrixXf D2t;  // n x block: column r = squared distances of query r (contiguous)
  std::vector<Neighbour> exact(kk);
  for (int b0 = 0; b0 < m; b0 += kBlock) {
    const int bm = std::min(kBlock, m - b0);
    const Eigen::MatrixXf Zb = Zq.middleRows(b0, bm).cast<float>();
    // D2^T = 1 |z_q|^2^T + |z_x|^2 1^T - 2 Zx Zq^T
    D2t.resize(n, bm);
    D2t.noalias() = -2.0f * Zf_ * Zb.transpose();
    D2t.colwise() += z2_;
    D2t.rowwise() += Zb.rowwise().squaredNorm().transpose();
    for (int r = 0; r < bm; ++r) {
      const std::vector<Neighbour> nb = SmallestK(D2t.col(r), kk);
      // Exact distances in double for the selected references, re-sorted (ties -> lower index).
      for (int c = 0; c < kk; ++c) {
        exact[c] = {nb[c].index, (Zq.row(b0 + r) - Zd_.row(nb[c].index)).squaredNorm()};
      }
      std::sort(exact.begin(), exact.end(), [](const Neighbour& x, const Neighbour& y) {
        return x.squared_distance < y.squared_distance ||
               (x.squared_distance == y.squared_distance && x.index < y.index);
      });
      for (int c = 0; c < kk; ++c) {
        table.index(b0 + r, c) = exact[c].index;
        table.squared_distance(b0 + r, c) = exact[c].squared_distance;
      }
    }
  }
  return table;
}

}  // namespace graspd::models
