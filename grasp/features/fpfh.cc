#include "grasp/features/fpfh.h"

#include <algorithm>
#include <cmath>

#include <pcl/features/pfh_tools.h>

namespace grasp {
namespace {

constexpr float kPi = 3.14159265358979f;

// atan2 to ~1e-5 rad: minimax polynomial for atan on [0, 1], then octant/quadrant fix-up.
float FastAtan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0.0f) return 0.0f;
  const float z = mn / mx, z2 = z * z;
  float a = z * (0.99997726f +
                 z2 * (-0.33262347f + z2 * (0.19354346f + z2 * (-0.11643287f + z2 * (0.05265332f + z2 * -0.01172120f)))));
  if (ay > ax) a = 0.5f * kPi - a;
  if (x < 0.0f) a = kPi - a;
  return y < 0.0f ? -a : a;
}

// floor((value - lo) / (hi - lo) * 11), clamped to [0, 10]; truncation = floor for the
// non-negative arguments that matter (negative ones clamp to 0 either way).
int Bin(float value, float lo, float scale) {
  const int b = static_cast<int>((value - lo) * scale);
  return std::clamp(b, 0, kFpfhBinsPerFeature - 1);
}
constexpr float kThetaScale = kFpfhBinsPerFeature / (2.0f * 3.14159265358979f);
constexpr float kCosScale = kFpfhBinsPerFeature / 2.0f;

}  // namespace

bool PairFeatures(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2,
                  const Eigen::Vector3f& n2, float* theta, float* alpha, float* phi) {
  // Plain float arithmetic (no Eigen cross()): this runs ~10^5 times per request.
  float dx = p2.x() - p1.x(), dy = p2.y() - p1.y(), dz = p2.z() - p1.z();
  const float dist = std::sqrt(dx * dx + dy * dy + dz * dz);
  if (dist == 0.0f) return false;
  const float inv = 1.0f / dist;
  dx *= inv, dy *= inv, dz *= inv;
  // Source = the point whose normal is closer to the line (larger |cos|).
  const float c1 = n1.x() * dx + n1.y() * dy + n1.z() * dz;
  const float c2 = n2.x() * dx + n2.y() * dy + n2.z() * dz;
  const Eigen::Vector3f* u = &n1;
  const Eigen::Vector3f* nt = &n2;
  if (std::abs(c1) < std::abs(c2)) {
    u = &n2;
    nt = &n1;
    dx = -dx, dy = -dy, dz = -dz;
    *phi = -c2;  // u . d with u = n2, d = (p1 - p2) / |p1 - p2|
  } else {
    *phi = c1;
  }
  const float ux = u->x(), uy = u->y(), uz = u->z();
  // v = (d x u) / |d x u|
  float vx = dy * uz - dz * uy, vy = dz * ux - dx * uz, vz = dx * uy - dy * ux;
  const float v_norm = std::sqrt(vx * vx + vy * vy + vz * vz);
  if (v_norm == 0.0f) return false;
  const float inv_v = 1.0f / v_norm;
  vx *= inv_v, vy *= inv_v, vz *= inv_v;
  // w = u x v
  const float wx = uy * vz - uz * vy, wy = uz * vx - ux * vz, wz = ux * vy - uy * vx;
  const float tx = nt->x(), ty = nt->y(), tz = nt->z();
  *alpha = vx * tx + vy * ty + vz * tz;
  *theta = FastAtan2(wx * tx + wy * ty + wz * tz, ux * tx + uy * ty + uz * tz);
  return true;
}

bool PclPairFeatures(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2,
                     const Eigen::Vector3f& n2, float* theta, float* alpha, float* phi) {
  float d = 0.0f;
  return pcl::computePairFeatures(Eigen::Vector4f(p1.x(), p1.y(), p1.z(), 0.0f),
                                  Eigen::Vector4f(n1.x(), n1.y(), n1.z(), 0.0f),
                                  Eigen::Vector4f(p2.x(), p2.y(), p2.z(), 0.0f),
                                  Eigen::Vector4f(n2.x(), n2.y(), n2.z(), 0.0f), *theta, *alpha, *phi, d);
}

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
  const float increment = 1.0f / static_cast<float>(count);
  float h[kFpfhSize] = {};
  for (int k = 0; k < count; ++k) {
    const std::uint32_t j = idx[k];
    float theta = 0, alpha = 0, phi = 0;
    if (!PairFeatures(points_[i], normals_[i], points_[j], normals_[j], &theta, &alpha, &phi)) continue;
    h[Bin(theta, -kPi, kThetaScale)] += increment;
    h[kFpfhBinsPerFeature + Bin(alpha, -1.0f, kCosScale)] += increment;
    h[2 * kFpfhBinsPerFeature + Bin(phi, -1.0f, kCosScale)] += increment;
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
