#pragma once
// A 3-D kd-tree over a fixed point set (nanoflann behind a pimpl, so nanoflann stays out of
// every other header). Built once per request by Preprocess and shared by every stage.
// Not copyable; movable. Queries are const and thread-safe.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

namespace grasp {

class KdTree {
 public:
  /// Indexes `points`; the vector must outlive the tree and must not change.
  explicit KdTree(const std::vector<Eigen::Vector3f>* points);
  ~KdTree();
  KdTree(KdTree&&) noexcept;
  KdTree& operator=(KdTree&&) noexcept;
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  /// The k nearest points to `query` (fewer if the cloud is smaller), nearest first.
  void Knn(const Eigen::Vector3f& query, int k, std::vector<std::uint32_t>* indices,
           std::vector<float>* squared_distances) const;
  /// All points within `radius` of `query`, nearest first; with `sorted` false, in an unspecified
  /// but deterministic order (skips the sort).
  void Radius(const Eigen::Vector3f& query, float radius, std::vector<std::uint32_t>* indices,
              std::vector<float>* squared_distances, bool sorted = true) const;

  /// Points q with |q - centre| <= radius and |plane_normal.(q - centre)| <= half_thickness: a
  /// disc-shaped slice through `centre` (plane_normal unit). Unspecified but deterministic order.
  /// Prunes kd-tree cells against the slab, so it costs about the slab's size, not the ball's.
  void Slab(const Eigen::Vector3f& centre, float radius, const Eigen::Vector3f& plane_normal, float half_thickness,
            std::vector<std::uint32_t>* indices) const;

  /// Points q inside the oriented box {|R^T (q - centre)|_k <= half_size_k for k = x, y, z}
  /// (R's columns are the box axes). Stops after `max_results` hits when > 0. Unspecified but
  /// deterministic order.
  void InOrientedBox(const Eigen::Vector3f& centre, const Eigen::Matrix3f& R, const Eigen::Vector3f& half_size,
                     std::vector<std::uint32_t>* indices, std::size_t max_results = 0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace grasp
