#include "grasp/metrics/convex_hull.h"

#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include <libqhull_r/qhull_ra.h>

namespace grasp {
namespace {

// qhull writes diagnostics to a FILE*; send them nowhere. Opened once; stdio locks make the
// shared handle safe across threads.
FILE* NullFile() {
  static FILE* file = std::fopen("/dev/null", "w");
  return file ? file : stderr;
}

}  // namespace

ConvexHull ComputeConvexHull(const Eigen::MatrixXd& points, bool with_facets, const char* qhull_options) {
  ConvexHull hull;
  const int dim = static_cast<int>(points.rows());
  const int n = static_cast<int>(points.cols());
  if (dim < 2 || dim > 8 || n < dim + 1) {
    hull.error = absl::StrCat("need at least dim+1 points in 2..8 dimensions, got ", n, " points in ", dim, "-D");
    return hull;
  }
  // qhull takes a non-const, row-major (point after point) array: Eigen's column-major dim x n is
  // exactly that layout; copy it because qhull may keep pointers into it during the run.
  std::vector<coordT> coords(points.data(), points.data() + static_cast<std::size_t>(dim) * n);
  qhT qh_storage;
  qhT* qh = &qh_storage;
  FILE* err = NullFile();
  qh_zero(qh, err);
  std::string command = absl::StrCat("qhull ", qhull_options ? qhull_options : "");
  const int exitcode = qh_new_qhull(qh, dim, n, coords.data(), False, command.data(), nullptr, err);
  if (exitcode == 0) {
    qh_getarea(qh, qh->facet_list);
    hull.volume = qh->totvol;
    hull.ok = true;
    if (with_facets) {
      int count = 0;
      facetT* facet;
      FORALLfacets { ++count; }
      hull.normals.resize(dim, count);
      hull.offsets.resize(count);
      int k = 0;
      FORALLfacets {
        for (int d = 0; d < dim; ++d) hull.normals(d, k) = facet->normal[d];
        hull.offsets[k] = facet->offset;
        ++k;
      }
    }
  } else {
    hull.error = absl::StrCat("qhull exit code ", exitcode);
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  return hull;
}

}  // namespace grasp
