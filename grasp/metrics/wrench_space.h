#pragma once
// Grasp wrench space (GWS) quality: epsilon (Ferrari & Canny's L1 metric, as in GraspIt) and the
// GWS volume, from point contacts with linearized friction cones (ode-shake-test.md, "Metric
// formulas"):
//   f_ij = n_i + mu (cos th_j t1_i + sin th_j t2_i),  th_j = 2 pi j / m,  j = 0..m-1
//   w_ij = [ f_ij ; (p_i - c) x f_ij / rho ]
// plus, for a soft contact with torsion ratio gamma_i (max torque about n_i per newton of normal
// force), the two wrenches of a normal force carrying the largest torsional friction:
//   w_i+- = [ n_i ; ((p_i - c) x n_i +- gamma_i n_i) / rho ].
// c = object centroid, rho = characteristic length (max distance of the object's points from c,
// as GraspIt), so torques and forces are commensurate. GWS = convex hull of all w (qhull "Qt");
// epsilon = min over facets of -offset (distance from the origin to the facet), 0 if the origin
// is not strictly inside; volume = 6-D hull volume. The wrench matrix's rank is checked by SVD
// first: a set spanning < 6 dimensions has no interior (epsilon = volume = 0) and would make
// qhull fail.

#include <vector>

#include <Eigen/Core>

namespace grasp {

struct WrenchContact {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< p_i in C [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< unit, into the object (force direction)
  double torsion_ratio_m = 0.0;                        ///< gamma_i; 0 = hard (point) contact
};

struct WrenchSpaceQuality {
  double epsilon = 0.0;
  double volume = 0.0;
  int rank = 0;          ///< affine rank of the wrench set (6 needed for a hull)
  bool hull_ok = false;  ///< qhull ran and succeeded
};

/// 6 x N primitive wrenches (N = sum over contacts of m, + 2 for soft contacts).
Eigen::Matrix<double, 6, Eigen::Dynamic> ContactWrenches(const std::vector<WrenchContact>& contacts,
                                                         double friction_coefficient, int cone_edges,
                                                         const Eigen::Vector3d& center, double rho);

/// Epsilon and volume of the convex hull of the columns of `wrenches` (rank-checked).
WrenchSpaceQuality EvaluateWrenchHull(const Eigen::Matrix<double, 6, Eigen::Dynamic>& wrenches);

}  // namespace grasp
