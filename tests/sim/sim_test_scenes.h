#pragma once
// Shared scenes of the sim tests: objects at the origin of C (gravity -z) and grasps on them.

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "grasp/types.h"
#include "sim/shake_options.h"
#include "sim/shake_result.h"
#include "sim/shake_simulator.h"
#include "sim/sim_object.h"

namespace graspd::sim::testing {

/// Top-down grasp: approach -z, closing along `closing_C` (horizontal unit vector), centre at p.
inline grasp::Grasp TopDownGrasp(const Eigen::Vector3d& p, const Eigen::Vector3d& closing_C, double width) {
  grasp::Grasp g;
  const Eigen::Vector3d approach(0, 0, -1);
  // columns (closing, axis, approach) right-handed: axis = approach x closing
  const Eigen::Vector3d axis = approach.cross(closing_C);
  g.rotation.col(0) = closing_C;
  g.rotation.col(1) = axis;
  g.rotation.col(2) = approach;
  g.position = p;
  g.width_m = width;
  return g;
}

/// Side grasp: approach +x, closing +y, axis +z (vertical).
inline grasp::Grasp SideGrasp(const Eigen::Vector3d& p, double width) {
  grasp::Grasp g;
  g.rotation.col(0) = Eigen::Vector3d::UnitY();
  g.rotation.col(1) = Eigen::Vector3d::UnitZ();
  g.rotation.col(2) = Eigen::Vector3d::UnitX();
  g.position = p;
  g.width_m = width;
  return g;
}

/// Side grasp on an upright object of half-depth `half_depth_x` centred at the origin: the
/// closing region's centre sits half_depth_x - 1.5 cm in front of the centre, so the palm
/// (2 cm behind it, default GripperSpec) clears the front face by 5 mm.
inline grasp::Grasp CentredSideGrasp(double half_depth_x, double width) {
  return SideGrasp({-(half_depth_x - 0.015), 0.0, 0.0}, width);
}

inline ShakeOptions TestOptions(int trials = 10, std::uint64_t seed = 1) {
  ShakeOptions o;
  o.num_trials = trials;
  o.seed = seed;
  return o;
}

/// A 30 cm x 3 cm x 3 cm bar along x (0.27 kg), for off-centre grasps.
inline SimObject LongBar() {
  SimObject bar = SimObject::Box({0.30, 0.03, 0.03});
  bar.density_kg_m3 = 1000.0;
  return bar;
}

/// RunShakeTest with the default gripper; a failed status fails the test (empty result).
inline ShakeResult RunOk(const SimObject& object, const grasp::Grasp& grasp, const ShakeOptions& options) {
  absl::StatusOr<ShakeResult> r = RunShakeTest(object, grasp, grasp::GripperSpec{}, options);
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? *r : ShakeResult{};
}

}  // namespace graspd::sim::testing
