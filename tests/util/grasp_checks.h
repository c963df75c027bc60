#pragma once
// Independent geometric checks of grasps for tests: they use only MakeGripperBoxes/BoxContains
// and brute force over the points, never the code under test (kd-tree, FCL).

#include <cstddef>
#include <vector>

#include "grasp/gripper.h"
#include "grasp/types.h"

namespace grasp::testutil {

/// Number of `points` inside the palm or either finger of `grasp` (brute force, BoxContains).
std::size_t PointsInsideGripper(const std::vector<Eigen::Vector3f>& points, const Grasp& grasp,
                                const GripperSpec& spec);

/// Number of `points` inside the closing region of `grasp`.
std::size_t PointsInClosingRegion(const std::vector<Eigen::Vector3f>& points, const Grasp& grasp,
                                  const GripperSpec& spec);

/// Width of a convex body along unit direction c, for the analytic solids (closed forms):
/// box of full sizes s in its frame R: sum_k s_k |c . R_k|; cylinder (radius r, height h, axis a):
/// 2 r sqrt(1 - (c.a)^2) + h |c.a|.
double BoxWidthAlong(const Eigen::Vector3d& size, const Eigen::Matrix3d& R, const Eigen::Vector3d& c);
double CylinderWidthAlong(double radius, double height, const Eigen::Vector3d& axis, const Eigen::Vector3d& c);

/// A grasp from its frame axes: closing x, approach z (axis = approach x closing).
Grasp MakeGrasp(const Eigen::Vector3d& position, const Eigen::Vector3d& closing, const Eigen::Vector3d& approach,
                double width);

}  // namespace grasp::testutil
