#pragma once
// Opening detector of paper 002 §2.2 ("detects openings on objects, parametrized as a 3D circle"):
//  1. boundary cells: a cell whose neighbours (3x3x3 block), projected on its tangent plane,
//     leave an angular gap > pi/2 (the criterion of PCL's BoundaryEstimation, on cells);
//  2. RANSAC (seeded) over circles through 3 boundary cells, inlier if the distance to the 3-D
//     circle <= 0.75 cell; the best circle is refined by least squares (plane by PCA, circle by
//     the algebraic 2-D fit) on its inliers;
//  3. accepted as an opening only if it is a closed rim around a hole: radius in
//     [1.5 cells, 0.75 L1], inliers >= max(8, half the cells on its circumference), inliers in
//     >= 9 of 12 angular sectors, and (almost) no object cells inside the circle near its plane
//     (that rejects lids, discs and the half-arcs a single view leaves on a closed can).
// The opening normal points away from the object centroid (out of the opening).

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/features/object_cells.h"

namespace grasp {

struct Opening {
  bool present = false;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< rim centre in C [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(); ///< unit, out of the object
  double radius_m = 0.0;
  int inliers = 0;
  int sectors_covered = 0;                           ///< of 12
};

/// Ids of boundary cells (criterion 1 above), ascending.
std::vector<int> BoundaryCells(const ObjectCells& cells);

/// Detects at most one opening (the best-supported rim). Deterministic for a given seed.
Opening DetectOpening(const ObjectCells& cells, const ObjectFrame& frame, std::uint64_t seed);

/// The three opening features for a grasp centred at p_CG_C:
///  present in {0, 1};
///  angle = acos(n . (p - o) / |p - o|) in [0, pi] between the opening normal n and the direction
///          from the rim centre o to the grasp centre p (0 = above the opening);
///  signed distance = n . (p - o) / L1, L1 = largest object extent (> 0 outside the opening plane).
/// Without an opening: (0, pi/2, 0), the documented neutral values.
Eigen::Vector3d OpeningFeatures(const Opening& opening, const Eigen::Vector3d& p_CG_C, double largest_extent_m);

}  // namespace grasp
