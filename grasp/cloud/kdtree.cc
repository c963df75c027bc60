#include "grasp/cloud/kdtree.h"

#include <algorithm>
#include <limits>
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

/// The nanoflann tree flattened in pre-order with TIGHT bounds per node, for region queries
/// (slab, oriented box). nanoflann's own cells are bounded by split planes and are mostly empty
/// space on surface data; tight boxes prune several times more cells. Traversal is stack-free:
/// a node that misses the region jumps to `skip` (the node after its subtree).
struct FlatNode {
  Eigen::Vector3f lo, hi;
  std::uint32_t skip = 0;                 // index of the first node after this subtree
  std::uint32_t begin = 0, end = 0;       // leaf: point range in `ordered`; internal: begin == end
};

}  // namespace

struct KdTree::Impl {
  explicit Impl(const std::vector<Eigen::Vector3f>* points)
      : adaptor{points}, index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(/*leaf_max_size=*/32)) {
    // nanoflann 1.4 builds the index in the constructor; flatten it once.
    ordered.reserve(points->size());
    order.reserve(points->size());
    if (index.root_node != nullptr && !points->empty()) Flatten(index.root_node);
  }

  /// Appends `node`'s subtree in pre-order; returns its tight bounds.
  void Flatten(const Index::Node* node) {
    const std::size_t me = flat.size();
    flat.emplace_back();
    FlatNode f;
    if (node->child1 == nullptr && node->child2 == nullptr) {
      f.begin = static_cast<std::uint32_t>(ordered.size());
      f.lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
      f.hi = -f.lo;
      for (auto i = node->node_type.lr.left; i < node->node_type.lr.right; ++i) {
        const std::uint32_t id = index.vAcc[i];
        const Eigen::Vector3f& p = (*adaptor.points)[id];
        ordered.push_back(p);
        order.push_back(id);
        f.lo = f.lo.cwiseMin(p);
        f.hi = f.hi.cwiseMax(p);
      }
      f.end = static_cast<std::uint32_t>(ordered.size());
    } else {
      Flatten(node->child1);
      const FlatNode& a = flat[me + 1];
      const Eigen::Vector3f a_lo = a.lo, a_hi = a.hi;
      const std::size_t second = flat.size();
      Flatten(node->child2);
      f.lo = a_lo.cwiseMin(flat[second].lo);
      f.hi = a_hi.cwiseMax(flat[second].hi);
      f.begin = f.end = 0;
    }
    f.skip = static_cast<std::uint32_t>(flat.size());
    flat[me] = f;
  }

  /// Visits the points of every leaf whose bounds pass may_contain (also tested on internal
  /// nodes); visit(point, id) returns false to stop.
  template <class MayContain, class Visit>
  void Walk(const MayContain& may_contain, const Visit& visit) const {
    const std::uint32_t n = static_cast<std::uint32_t>(flat.size());
    for (std::uint32_t i = 0; i < n;) {
      const FlatNode& f = flat[i];
      if (!may_contain(f.lo, f.hi)) {
        i = f.skip;
        continue;
      }
      if (f.begin != f.end) {
        for (std::uint32_t k = f.begin; k < f.end; ++k) {
          if (!visit(ordered[k], order[k])) return;
        }
      }
      ++i;
    }
  }

  PointsAdaptor adaptor;
  Index index;
  std::vector<FlatNode> flat;
  std::vector<Eigen::Vector3f> ordered;  // points in leaf order
  std::vector<std::uint32_t> order;      // their indices in the caller's vector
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

void KdTree::Slab(const Eigen::Vector3f& centre, float radius, const Eigen::Vector3f& plane_normal,
                  float half_thickness, std::vector<std::uint32_t>* indices) const {
  indices->clear();
  const float r2 = radius * radius;
  const Eigen::Vector3f abs_n = plane_normal.cwiseAbs();
  impl_->Walk(
      [&](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
        // ball: squared distance from centre to the box > r^2 prunes
        const Eigen::Vector3f gap = (lo - centre).cwiseMax(centre - hi).cwiseMax(0.0f);
        if (gap.squaredNorm() > r2) return false;
        // slab: the box's projection on the normal, n.(mid - centre) +- |n|.half, misses [-h, h]
        const Eigen::Vector3f mid = 0.5f * (lo + hi), half = 0.5f * (hi - lo);
        return std::abs(plane_normal.dot(mid - centre)) <= half_thickness + abs_n.dot(half);
      },
      [&](const Eigen::Vector3f& p, std::uint32_t id) {
        const Eigen::Vector3f d = p - centre;
        if (std::abs(plane_normal.dot(d)) <= half_thickness && d.squaredNorm() <= r2) indices->push_back(id);
        return true;
      });
}

void KdTree::InOrientedBox(const Eigen::Vector3f& centre, const Eigen::Matrix3f& R, const Eigen::Vector3f& half_size,
                           std::vector<std::uint32_t>* indices, std::size_t max_results) const {
  indices->clear();
  const Eigen::Matrix3f Rt = R.transpose();
  const Eigen::Matrix3f abs_Rt = Rt.cwiseAbs();
  const Eigen::Vector3f world_half = abs_Rt.transpose() * half_size;  // half extents of the box's AABB
  impl_->Walk(
      [&](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
        // Separating-axis tests on the three world axes and the three box axes (a conservative
        // subset of the 15 axes: a node that survives may still miss the box).
        const Eigen::Vector3f mid = 0.5f * (lo + hi), half = 0.5f * (hi - lo);
        const Eigen::Vector3f d = mid - centre;
        if ((d.cwiseAbs().array() > (half + world_half).array()).any()) return false;
        const Eigen::Vector3f d_B = Rt * d;            // node centre in box axes
        const Eigen::Vector3f node_B = abs_Rt * half;  // node half extent on the box axes
        return (d_B.cwiseAbs().array() <= (half_size + node_B).array()).all();
      },
      [&](const Eigen::Vector3f& p, std::uint32_t id) {
        const Eigen::Vector3f p_B = Rt * (p - centre);
        if ((p_B.cwiseAbs().array() <= half_size.array()).all()) {
          indices->push_back(id);
          if (max_results > 0 && indices->size() >= max_results) return false;
        }
        return true;
      });
}

}  // namespace grasp
