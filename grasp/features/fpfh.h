#pragma once
// Fast Point Feature Histograms (Rusu, Blodow, Beetz, ICRA 2009), 33 bins, computed lazily per
// point and cached, so a batch of grasps describes each point of the cloud at most once.
//
// For a point p with neighbours N(p) (the <= k nearest within radius r, from the shared kd-tree):
//   SPFH(p)  = three 11-bin histograms of the pair features (theta, alpha, phi) of (p, q), q in
//              N(p) (PairFeatures below); each 11-bin block sums to 1.
//   FPFH(p)  = SPFH(p) + (1/|N(p)|) sum_q (1 / omega_q) SPFH(q),  omega_q = |p - q| / r
//              (distance in units of the support radius, so weights are >= 1 and unit-free),
//   then each 11-bin block is renormalised to sum 1 (PCL uses 100; the scale is ours).
// Bins: theta in [-pi, pi], alpha and phi (cosines) in [-1, 1], 11 equal bins each.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "grasp/cloud/kdtree.h"

namespace grasp {

inline constexpr int kFpfhBinsPerFeature = 11;
inline constexpr int kFpfhSize = 33;

/// Pair features of Rusu et al. (2009), in PCL's order and conventions (equal to
/// pcl::computePairFeatures up to the ~1e-5 rad error of the atan2 approximation; tested):
///   d = p2 - p1; the source s is p1 unless n2 makes the smaller angle with the line
///   (|n2.d| > |n1.d|), then p2 (and d -> -d, the normals swap);
///   u = n_s, v = (d x u) / |d x u|, w = u x v;
///   alpha = v . n_t,  phi = u . d / |d|,  theta = atan2(w . n_t, u . n_t).
/// False for coincident points or d parallel to the source normal.
bool PairFeatures(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2,
                  const Eigen::Vector3f& n2, float* theta, float* alpha, float* phi);

/// pcl::computePairFeatures (f1, f2, f3), for tests of PairFeatures.
bool PclPairFeatures(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2,
                     const Eigen::Vector3f& n2, float* theta, float* alpha, float* phi);

struct FpfhParams {
  float radius_m = 0.015f;
  int max_neighbours = 12;
};

/// Not copyable; borrows the points, normals and tree, which must outlive it. Not thread-safe
/// (the cache mutates); one per ComputeFeatures call.
class FpfhCache {
 public:
  FpfhCache(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
            const KdTree& tree, const FpfhParams& params);
  FpfhCache(const FpfhCache&) = delete;
  FpfhCache& operator=(const FpfhCache&) = delete;

  /// The 33-bin FPFH of point i (computed on first use). All zeros for an isolated point.
  const float* Fpfh(std::uint32_t i);

  std::size_t spfh_computed() const { return spfh_count_; }
  std::size_t fpfh_computed() const { return fpfh_count_; }

 private:
  const float* Spfh(std::uint32_t i);
  /// Neighbours of i (without i), nearest first; cached.
  void Neighbours(std::uint32_t i, const std::uint32_t** idx, const float** dist, int* count);

  const std::vector<Eigen::Vector3f>& points_;
  const std::vector<Eigen::Vector3f>& normals_;
  const KdTree& tree_;
  FpfhParams params_;
  std::vector<std::int32_t> nbr_slot_, spfh_slot_, fpfh_slot_;  // -1 = not computed
  std::vector<std::uint32_t> nbr_idx_;
  std::vector<float> nbr_dist_;
  std::vector<std::int32_t> nbr_count_;
  std::vector<std::size_t> nbr_start_;
  std::vector<std::uint32_t> fpfh_nbr_scratch_;
  std::vector<float> fpfh_dist_scratch_;
  std::vector<float> spfh_data_, fpfh_data_;
  std::vector<std::uint32_t> knn_idx_;
  std::vector<float> knn_d2_;
  std::size_t spfh_count_ = 0, fpfh_count_ = 0;
};

}  // namespace grasp
