#pragma once
// Shape-primitive scores and elongatedness of paper 002 §2.2 ("scoring function for how well the
// object resembles a spherical, cylindrical and cuboid"; "ratio of the minor axes to the major
// axis"). Global: one value per object, computed once per request on the object's cells.
//
// Fits (on cell centroids q_i, so density does not bias them):
//  - sphere: algebraic least squares |q|^2 = 2 c.q + k, r = sqrt(k + |c|^2);
//    residual d_i = | |q_i - c| - r |.
//  - cylinder (capped): for each candidate axis a (the normal-scatter axis, i.e. the eigenvector
//    of min eigenvalue of sum n n^T since lateral normals are orthogonal to the axis, and the three
//    principal axes) fit a circle to the points projected on the plane orthogonal to a;
//    residual d_i = min(|rho_i - r|, distance to the nearer end plane); the best axis wins.
//  - cuboid: for the PCA frame and the dominant-normal frame, the bounding box in that frame;
//    residual d_i = distance to the nearest box face; the better frame wins.
// Score = exp(-rms / (0.1 s)) in (0, 1], s = mean half-extent of the two minor axes (the size a
// residual is compared against; floored at the cell size). 1 = perfect fit.

#include <Eigen/Core>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/features/object_cells.h"

namespace grasp {

struct ShapePrimitiveFit {
  double sphere_score = 0.0, cylinder_score = 0.0, cuboid_score = 0.0;  ///< (0, 1]
  double sphere_rms_m = 0.0, cylinder_rms_m = 0.0, cuboid_rms_m = 0.0;  ///< fit residuals [m]
  double sphere_radius_m = 0.0, cylinder_radius_m = 0.0;
  Eigen::Vector3d cylinder_axis = Eigen::Vector3d::UnitZ();
};

ShapePrimitiveFit FitShapePrimitives(const ObjectCells& cells, const ObjectFrame& frame);

/// Elongatedness (002 §2.2): extents along the principal axes sorted descending L1 >= L2 >= L3,
/// returns (L2 / L1, L3 / L1), each in [0, 1]; (0, 0) for a degenerate frame.
Eigen::Vector2d Elongatedness(const ObjectFrame& frame);

/// Circle through 2-D points by algebraic least squares (Kasa): |q|^2 = 2 c.q + k.
/// Returns false if fewer than 3 points or the system is singular.
bool FitCircle2d(const std::vector<Eigen::Vector2d>& q, Eigen::Vector2d* center, double* radius);

}  // namespace grasp
