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

/// Number of `points` the hand meets on its way to `grasp` (GripperSim's protocol), by sampling
/// the motion rather than by MakeSweptGripperBoxes: palm and fingers opened to
/// o = min(width + 2 clearance, max_width) at `steps` poses from pre_grasp_distance_m behind the
/// grasp to the grasp, then the fingers at `steps` widths from o down to width at the grasp.
std::size_t PointsOnApproach(const std::vector<Eigen::Vector3f>& points, const Grasp& grasp, const GripperSpec& spec,
                             double open_clearance_m, int steps = 25);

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
