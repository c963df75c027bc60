#include "grasp/metrics/wrench_space.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "grasp/metrics/convex_hull.h"

namespace grasp {

Eigen::Matrix<double, 6, Eigen::Dynamic> ContactWrenches(const std::vector<WrenchContact>& contacts,
                                                         double friction_coefficient, int cone_edges,
                                                         const Eigen::Vector3d& center, double rho) {
  constexpr double kPi = 3.14159265358979323846;
  Eigen::Index count = 0;
  for (const auto& c : contacts) count += cone_edges + (c.torsion_ratio_m > 0.0 ? 2 : 0);
  Eigen::Matrix<double, 6, Eigen::Dynamic> W(6, count);
  const double inv_rho = 1.0 / std::max(rho, 1e-9);
  Eigen::Index col = 0;
  for (const auto& c : contacts) {
    const Eigen::Vector3d n = c.normal.normalized();
    // Tangent basis t1, t2 orthogonal to n.
    const Eigen::Vector3d helper = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    const Eigen::Vector3d t1 = n.cross(helper).normalized();
    const Eigen::Vector3d t2 = n.cross(t1);
    const Eigen::Vector3d r = c.position - center;
    for (int j = 0; j < cone_edges; ++j) {
      const double th = 2.0 * kPi * j / cone_edges;
      // f_ij = n + mu (cos th t1 + sin th t2); w = [f; r x f / rho]
      const Eigen::Vector3d f = n + friction_coefficient * (std::cos(th) * t1 + std::sin(th) * t2);
      W.col(col).head<3>() = f;
      W.col(col).tail<3>() = r.cross(f) * inv_rho;
      ++col;
    }
    if (c.torsion_ratio_m > 0.0) {
      for (double sign : {1.0, -1.0}) {
        // w = [n; (r x n + sign gamma n) / rho]
        W.col(col).head<3>() = n;
        W.col(col).tail<3>() = (r.cross(n) + sign * c.torsion_ratio_m * n) * inv_rho;
        ++col;
      }
    }
  }
  return W;
}

WrenchSpaceQuality EvaluateWrenchHull(const Eigen::Matrix<double, 6, Eigen::Dynamic>& wrenches) {
  WrenchSpaceQuality q;
  if (wrenches.cols() < 7) return q;
  // Affine rank (singular values of the centred set above 1e-9 of the largest): the hull has a
  // 6-D interior only if the points do not all lie in one hyperplane.
  // sigma_k^2 = eigenvalues of the 6x6 scatter C C^T, C = the centred wrenches.
  const Eigen::Matrix<double, 6, Eigen::Dynamic> centred = wrenches.colwise() - wrenches.rowwise().mean();
  const Eigen::Matrix<double, 6, 6> scatter = centred * centred.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(scatter, Eigen::EigenvaluesOnly);
  const Eigen::Matrix<double, 6, 1> sv = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  const double sv_max = sv.maxCoeff();
  if (!(sv_max > 0.0)) return q;
  q.rank = static_cast<int>((sv.array() > 1e-9 * sv_max).count());
  if (q.rank < 6) return q;
  // Fast path without pre-merging ("Q0"); qhull's robust default if that hits a precision error.
  ConvexHull hull = ComputeConvexHull(wrenches, /*with_facets=*/true, "Qt Q0");
  if (!hull.ok) hull = ComputeConvexHull(wrenches, /*with_facets=*/true, "Qt");
  if (!hull.ok) return q;
  q.hull_ok = true;
  q.volume = hull.volume;
  // epsilon = min_k (-offset_k); the origin is strictly inside iff every offset < 0.
  const double max_offset = hull.offsets.size() ? hull.offsets.maxCoeff() : 0.0;
  q.epsilon = max_offset < 0.0 ? -max_offset : 0.0;
  return q;
}

}  // namespace grasp
