#include "grasp/cloud/kdtree.h"

#include <algorithm>
#include <utility>

#include <nanoflann.hpp>

namespace grasp {
namespace {

// nanoflann's dataset adaptor over a std::vector<Eigen::Vector3f> that outlives the tree.
struct PointsAdaptor {
  const std::vector<Eigen::Vector3f>* points;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*points)[i][static_cast<int>(dim)]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox& /*bb*/) const {
    return false;  // let nanoflann compute the bounding box
  }
};

using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointsAdaptor>,
                                                  PointsAdaptor, 3, std::uint32_t>;

}  // namespace

struct KdTree::Impl {
  explicit Impl(const std::vector<Eigen::Vector3f>* points)
      : adaptor{points}, index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(/*leaf_max_size=*/12)) {
    // nanoflann 1.4 builds the index in the constructor.
  }
  PointsAdaptor adaptor;
  Index index;
};

KdTree::KdTree(const std::vector<Eigen::Vector3f>* points) : impl_(std::make_unique<Impl>(points)) {}
KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

void KdTree::Knn(const Eigen::Vector3f& query, int k, std::vector<std::uint32_t>* indices,
                 std::vector<float>* squared_distances) const {
  indices->clear();
  squared_distances->clear();
  const std::size_t n = impl_->adaptor.kdtree_get_point_count();
  if (k <= 0 || n == 0) return;
  const std::size_t want = std::min<std::size_t>(static_cast<std::size_t>(k), n);
  indices->resize(want);
  squared_distances->resize(want);
  const std::size_t found = impl_->index.knnSearch(query.data(), want, indices->data(), squared_distances->data());
  indices->resize(found);
  squared_distances->resize(found);
}

void KdTree::Radius(const Eigen::Vector3f& query, float radius, std::vector<std::uint32_t>* indices,
                    std::vector<float>* squared_distances, bool sorted) const {
  indices->clear();
  squared_distances->clear();
  if (!(radius > 0.0f) || impl_->adaptor.kdtree_get_point_count() == 0) return;
  // The L2 metric works on squared distances, so the search radius is radius^2. The match
  // buffer is per thread so that repeated queries do not allocate.
  thread_local std::vector<std::pair<std::uint32_t, float>> matches;
  matches.clear();
  impl_->index.radiusSearch(query.data(), radius * radius, matches, nanoflann::SearchParams(32, 0.0f, false));
  if (sorted) {
    std::sort(matches.begin(), matches.end(), [](const auto& a, const auto& b) {
      return a.second < b.second || (a.second == b.second && a.first < b.first);
    });
  }
  indices->reserve(matches.size());
  squared_distances->reserve(matches.size());
  for (const auto& [i, d2] : matches) {
    indices->push_back(i);
    squared_distances->push_back(d2);
  }
}

}  // namespace grasp
