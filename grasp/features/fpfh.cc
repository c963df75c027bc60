#include "grasp/features/fpfh.h"

#include <algorithm>
#include <cmath>

#include <pcl/features/pfh_tools.h>

namespace grasp {
namespace {

constexpr float kPi = 3.14159265358979f;

int Bin(float value, float lo, float hi) {
  const int b = static_cast<int>(std::floor((value - lo) / (hi - lo) * kFpfhBinsPerFeature));
  return std::clamp(b, 0, kFpfhBinsPerFeature - 1);
}

}  // namespace

FpfhCache::FpfhCache(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                     const KdTree& tree, const FpfhParams& params)
    : points_(points), normals_(normals), tree_(tree), params_(params) {
  nbr_slot_.assign(points.size(), -1);
  spfh_slot_.assign(points.size(), -1);
  fpfh_slot_.assign(points.size(), -1);
}

void FpfhCache::Neighbours(std::uint32_t i, const std::uint32_t** idx, const float** dist, int* count) {
  if (nbr_slot_[i] < 0) {
    // k + 1 nearest (the point itself comes back first); keep the others within the radius.
    tree_.Knn(points_[i], params_.max_neighbours + 1, &knn_idx_, &knn_d2_);
    nbr_slot_[i] = static_cast<std::int32_t>(nbr_start_.size());
    nbr_start_.push_back(nbr_idx_.size());
    const float r2 = params_.radius_m * params_.radius_m;
    int kept = 0;
    for (std::size_t k = 0; k < knn_idx_.size() && kept < params_.max_neighbours; ++k) {
      if (knn_idx_[k] == i || knn_d2_[k] > r2) continue;
      nbr_idx_.push_back(knn_idx_[k]);
      nbr_dist_.push_back(std::sqrt(knn_d2_[k]));
      ++kept;
    }
    nbr_count_.push_back(kept);
  }
  const std::size_t slot = static_cast<std::size_t>(nbr_slot_[i]);
  *count = nbr_count_[slot];
  *idx = nbr_idx_.data() + nbr_start_[slot];
  *dist = nbr_dist_.data() + nbr_start_[slot];
}

const float* FpfhCache::Spfh(std::uint32_t i) {
  if (spfh_slot_[i] >= 0) return spfh_data_.data() + static_cast<std::size_t>(spfh_slot_[i]) * kFpfhSize;
  const std::uint32_t* idx;
  const float* dist;
  int count = 0;
  Neighbours(i, &idx, &dist, &count);
  const std::size_t offset = spfh_data_.size();
  spfh_slot_[i] = static_cast<std::int32_t>(offset / kFpfhSize);
  spfh_data_.resize(offset + kFpfhSize, 0.0f);
  ++spfh_count_;
  if (count == 0) return spfh_data_.data() + offset;
  const Eigen::Vector4f p(points_[i].x(), points_[i].y(), points_[i].z(), 0.0f);
  const Eigen::Vector4f n(normals_[i].x(), normals_[i].y(), normals_[i].z(), 0.0f);
  const float increment = 1.0f / static_cast<float>(count);
  float h[kFpfhSize] = {};
  for (int k = 0; k < count; ++k) {
    const std::uint32_t j = idx[k];
    const Eigen::Vector4f q(points_[j].x(), points_[j].y(), points_[j].z(), 0.0f);
    const Eigen::Vector4f m(normals_[j].x(), normals_[j].y(), normals_[j].z(), 0.0f);
    float theta = 0, alpha = 0, phi = 0, d = 0;
    if (!pcl::computePairFeatures(p, n, q, m, theta, alpha, phi, d)) continue;
    h[Bin(theta, -kPi, kPi)] += increment;
    h[kFpfhBinsPerFeature + Bin(alpha, -1.0f, 1.0f)] += increment;
    h[2 * kFpfhBinsPerFeature + Bin(phi, -1.0f, 1.0f)] += increment;
  }
  std::copy(h, h + kFpfhSize, spfh_data_.begin() + static_cast<std::ptrdiff_t>(offset));
  return spfh_data_.data() + offset;
}

const float* FpfhCache::Fpfh(std::uint32_t i) {
  if (fpfh_slot_[i] >= 0) return fpfh_data_.data() + static_cast<std::size_t>(fpfh_slot_[i]) * kFpfhSize;
  float h[kFpfhSize];
  {
    const float* own = Spfh(i);
    std::copy(own, own + kFpfhSize, h);
  }
  const std::uint32_t* idx;
  const float* dist;
  int count = 0;
  Neighbours(i, &idx, &dist, &count);
  // Copy the neighbour list: Spfh() below may grow (and move) the neighbour storage.
  std::vector<std::uint32_t>& nbr = fpfh_nbr_scratch_;
  std::vector<float>& nd = fpfh_dist_scratch_;
  nbr.assign(idx, idx + count);
  nd.assign(dist, dist + count);
  if (count > 0) {
    const float inv_k = 1.0f / static_cast<float>(count);
    for (int k = 0; k < count; ++k) {
      if (nd[k] <= 0.0f) continue;  // duplicate point: no defined weight
      // weight = (1/k) (1/omega), omega = d / r
      const float weight = inv_k * params_.radius_m / nd[k];
      const float* s = Spfh(nbr[k]);
      for (int b = 0; b < kFpfhSize; ++b) h[b] += weight * s[b];
    }
  }
  for (int block = 0; block < 3; ++block) {
    float sum = 0.0f;
    for (int b = 0; b < kFpfhBinsPerFeature; ++b) sum += h[block * kFpfhBinsPerFeature + b];
    const float scale = sum > 0.0f ? 1.0f / sum : 0.0f;
    for (int b = 0; b < kFpfhBinsPerFeature; ++b) h[block * kFpfhBinsPerFeature + b] *= scale;
  }
  const std::size_t offset = fpfh_data_.size();
  fpfh_slot_[i] = static_cast<std::int32_t>(offset / kFpfhSize);
  fpfh_data_.insert(fpfh_data_.end(), h, h + kFpfhSize);
  ++fpfh_count_;
  return fpfh_data_.data() + offset;
}

}  // namespace grasp
