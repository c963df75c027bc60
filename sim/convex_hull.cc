#include "sim/convex_hull.h"

#include <cstdio>
#include <unordered_map>

#include "absl/strings/str_cat.h"

extern "C" {
#include "libqhull_r/qhull_ra.h"
}

namespace graspd::sim {

absl::StatusOr<ConvexHull> ComputeConvexHull(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 4) {
    return absl::InvalidArgumentError(absl::StrCat("convex hull needs >= 4 points, got ", points.size()));
  }
  // Centre the points: qhull's tolerances are relative to the coordinates' magnitude.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  std::vector<coordT> coords(3 * points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (int k = 0; k < 3; ++k) coords[3 * i + k] = points[i][k] - centroid[k];
  }

  FILE* devnull = std::fopen("/dev/null", "w");
  FILE* errfile = devnull != nullptr ? devnull : stderr;
  qhT qh_storage;
  qhT* qh = &qh_storage;
  qh_zero(qh, errfile);
  char options[] = "qhull Qt";
  const int exitcode = qh_new_qhull(qh, 3, static_cast<int>(points.size()), coords.data(), False, options,
                                    nullptr, errfile);
  absl::StatusOr<ConvexHull> result;
  if (exitcode == qh_ERRsingular || exitcode == qh_ERRprec) {
    result = absl::InvalidArgumentError(absl::StrCat("the ", points.size(),
                                                     " points are coplanar or collinear: no 3-D hull (qhull code ",
                                                     exitcode, ")"));
  } else if (exitcode != 0) {
    result = absl::InternalError(absl::StrCat("qhull failed with code ", exitcode));
  } else {
    ConvexHull hull;
    std::unordered_map<unsigned, std::uint32_t> index_of;  // qhull vertex id -> hull vertex index
    vertexT* vertex;
    FORALLvertices {
      index_of[vertex->id] = static_cast<std::uint32_t>(hull.vertices.size());
      const pointT* p = vertex->point;
      hull.vertices.emplace_back(p[0] + centroid.x(), p[1] + centroid.y(), p[2] + centroid.z());
    }
    facetT* facet;
    FORALLfacets {
      if (qh_setsize(qh, facet->vertices) != 3) continue;  // "Qt" makes every facet a triangle
      std::array<std::uint32_t, 3> tri;
      int k = 0;
      vertexT** vertexp;
      FOREACHvertex_(facet->vertices) tri[k++] = index_of.at(vertex->id);
      const Eigen::Vector3d n(facet->normal[0], facet->normal[1], facet->normal[2]);
      const Eigen::Vector3d& a = hull.vertices[tri[0]];
      const Eigen::Vector3d& b = hull.vertices[tri[1]];
      const Eigen::Vector3d& c = hull.vertices[tri[2]];
      // Orient (a, b, c) so that (b - a) x (c - a) points along the outward normal n.
      if ((b - a).cross(c - a).dot(n) < 0.0) std::swap(tri[1], tri[2]);
      // qhull's plane is n.(x - centroid) + offset = 0, so n.x = n.centroid - offset.
      hull.triangles.push_back(tri);
      hull.planes.emplace_back(n.x(), n.y(), n.z(), n.dot(centroid) - facet->offset);
    }
    if (hull.triangles.size() < 4) {
      result = absl::InvalidArgumentError("the points span no volume (degenerate convex hull)");
    } else {
      result = std::move(hull);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (devnull != nullptr) std::fclose(devnull);
  return result;
}

}  // namespace graspd::sim
