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

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace grasp
