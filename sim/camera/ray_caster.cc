#include "sim/camera/ray_caster.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace graspd::sim {
namespace {
constexpr std::uint32_t kLeafSize = 4;

/// Slab test: the ray enters the box [lo, hi] before t_max and leaves it after t_min.
bool HitsBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& o,
             const Eigen::Vector3d& inv_d, double t_min, double t_max, double* t_enter) {
  double t0 = t_min, t1 = t_max;
  for (int k = 0; k < 3; ++k) {
    double a = (lo[k] - o[k]) * inv_d[k], b = (hi[k] - o[k]) * inv_d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return false;
  }
  *t_enter = t0;
  return true;
}

/// Moller-Trumbore: o + t d = a + u (b - a) + v (c - a); returns t or a negative value.
double RayTriangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const std::array<Eigen::Vector3d, 3>& tri) {
  const Eigen::Vector3d e1 = tri[1] - tri[0], e2 = tri[2] - tri[0];
  const Eigen::Vector3d pvec = d.cross(e2);
  const double det = e1.dot(pvec);
  if (std::abs(det) < 1e-30) return -1.0;  // ray parallel to the triangle's plane
  const double inv_det = 1.0 / det;
  const Eigen::Vector3d tvec = o - tri[0];
  const double u = tvec.dot(pvec) * inv_det;
  if (u < 0.0 || u > 1.0) return -1.0;
  const Eigen::Vector3d qvec = tvec.cross(e1);
  const double v = d.dot(qvec) * inv_det;
  if (v < 0.0 || u + v > 1.0) return -1.0;
  return e2.dot(qvec) * inv_det;
}
}  // namespace

TriangleBvh::TriangleBvh(const TriangleMesh& mesh) {
  tris_.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) tris_.push_back({mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]});
  order_.resize(tris_.size());
  std::iota(order_.begin(), order_.end(), 0u);
  if (tris_.empty()) return;
  std::vector<Eigen::Vector3d> centroid(tris_.size());
  for (std::size_t i = 0; i < tris_.size(); ++i) centroid[i] = (tris_[i][0] + tris_[i][1] + tris_[i][2]) / 3.0;
  // Iterative build: (node index, first, count) work items.
  struct Item { std::uint32_t node, first, count; };
  nodes_.reserve(2 * tris_.size() / kLeafSize + 2);
  nodes_.push_back({});
  std::vector<Item> stack = {{0, 0, static_cast<std::uint32_t>(tris_.size())}};
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    Eigen::Vector3d clo = lo, chi = hi;
    for (std::uint32_t i = it.first; i < it.first + it.count; ++i) {
      for (const auto& v : tris_[order_[i]]) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
      }
      clo = clo.cwiseMin(centroid[order_[i]]);
      chi = chi.cwiseMax(centroid[order_[i]]);
    }
    nodes_[it.node].lo = lo;
    nodes_[it.node].hi = hi;
    int axis = 0;
    (chi - clo).maxCoeff(&axis);
    if (it.count <= kLeafSize || chi[axis] - clo[axis] <= 0.0) {
      nodes_[it.node].first = it.first;
      nodes_[it.node].count = it.count;
      continue;
    }
    const std::uint32_t half = it.count / 2;
    std::nth_element(order_.begin() + it.first, order_.begin() + it.first + half, order_.begin() + it.first + it.count,
                     [&](std::uint32_t a, std::uint32_t b) { return centroid[a][axis] < centroid[b][axis]; });
    const auto left = static_cast<std::uint32_t>(nodes_.size());
    nodes_.push_back({});
    nodes_.push_back({});
    nodes_[it.node].first = left;
    nodes_[it.node].count = 0;
    stack.push_back({left, it.first, half});
    stack.push_back({left + 1, it.first + half, it.count - half});
  }
}

std::optional<RayHit> TriangleBvh::Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                                             double t_max) const {
  if (nodes_.empty()) return std::nullopt;
  const Eigen::Vector3d inv_d(1.0 / d.x(), 1.0 / d.y(), 1.0 / d.z());  // +-inf for zero components
  std::optional<RayHit> best;
  double t_best = t_max;
  // Median splits halve the triangle count per level: depth <= 32, the stack holds <= depth + 1.
  std::uint32_t stack[64];
  int top = 0;
  double t_enter = 0.0;
  if (!HitsBox(nodes_[0].lo, nodes_[0].hi, o, inv_d, t_min, t_best, &t_enter)) return std::nullopt;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (n.count > 0) {
      for (std::uint32_t i = n.first; i < n.first + n.count; ++i) {
        const double t = RayTriangle(o, d, tris_[order_[i]]);
        if (t > t_min && t < t_best) {
          t_best = t;
          best = RayHit{t, order_[i]};
        }
      }
      continue;
    }
    // Visit the nearer child first (pushed last).
    double ta = 0.0, tb = 0.0;
    const bool ha = HitsBox(nodes_[n.first].lo, nodes_[n.first].hi, o, inv_d, t_min, t_best, &ta);
    const bool hb = HitsBox(nodes_[n.first + 1].lo, nodes_[n.first + 1].hi, o, inv_d, t_min, t_best, &tb);
    if (ha && hb) {
      if (ta < tb) {
        stack[top++] = n.first + 1;
        stack[top++] = n.first;
      } else {
        stack[top++] = n.first;
        stack[top++] = n.first + 1;
      }
    } else if (ha) {
      stack[top++] = n.first;
    } else if (hb) {
      stack[top++] = n.first + 1;
    }
  }
  return best;
}

Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c) {
  // Voronoi regions of the vertices, edges and face, in barycentric terms.
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace graspd::sim
