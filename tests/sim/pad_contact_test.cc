// The pad contact model (PhysicsParams::pad_contacts): the patch geometry that sets its friction,
// tilt and spin limits, and the shake test's behaviour with it (bench/README.md, "Shake test").

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "sim/internal/contact_callback.h"
#include "sim/shake_simulator.h"
#include "tests/sim/sim_test_scenes.h"

namespace graspd::sim {
namespace {

using internal::ComputePadPatch;
using internal::PadPatch;
using testing::CentredSideGrasp;
using testing::LongBar;
using testing::RunOk;
using testing::TestOptions;
using testing::TopDownGrasp;

PadPatch Patch(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& depths) {
  return ComputePadPatch(points, std::vector<Eigen::Vector3d>(points.size(), Eigen::Vector3d::UnitZ()), depths);
}

TEST(PadPatchTest, RectangleGivesTheUniformPressureMeanRadius) {
  // The 2 x 3 cm patch of a pad on the 3 cm bar (bench/README.md): corners as a box collider
  // returns them, equal depths. Reference: midpoint rule over the rectangle.
  const double a = 0.01, b = 0.015;  // half extents
  const Eigen::Vector3d c(0.2, -0.1, 0.05);
  const PadPatch pad = Patch({c + Eigen::Vector3d(-a, -b, 0), c + Eigen::Vector3d(a, -b, 0),
                              c + Eigen::Vector3d(a, b, 0), c + Eigen::Vector3d(-a, b, 0)},
                             {5e-4, 5e-4, 5e-4, 5e-4});
  const int nx = 400, ny = 600;
  double sum = 0.0;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      sum += std::hypot(-a + (i + 0.5) * 2 * a / nx, -b + (j + 0.5) * 2 * b / ny);
    }
  }
  EXPECT_NEAR(pad.spin_radius, sum / (nx * ny), 1e-6);
  EXPECT_NEAR(pad.spin_radius, 0.0097, 1e-4);  // the README's r_mean
  EXPECT_LT((pad.p - c).norm(), 1e-12);
  EXPECT_NEAR(pad.depth, 5e-4, 1e-15);
  EXPECT_NEAR(pad.n.dot(Eigen::Vector3d::UnitZ()), 1.0, 1e-12);
  EXPECT_NEAR(pad.u.dot(pad.n), 0.0, 1e-12);
  // u is the principal (long) axis: edges 1.5 cm away along u, 1 cm along v.
  EXPECT_NEAR(std::abs(pad.u.y()), 1.0, 1e-9);
  EXPECT_NEAR(pad.tilt_u, b, 1e-9);
  EXPECT_NEAR(pad.tilt_v, a, 1e-9);
}

TEST(PadPatchTest, LineContactGivesAQuarterOfItsLengthAndNoTiltAcrossIt) {
  // A cylinder on a flat pad: two points at the ends of a 3 cm line.
  const PadPatch pad = Patch({{0, 0, 0}, {0.03, 0, 0}}, {1e-4, 1e-4});
  EXPECT_NEAR(pad.spin_radius, 0.03 / 4.0, 1e-12);
  EXPECT_NEAR(pad.tilt_u, 0.015, 1e-12);
  EXPECT_NEAR(pad.tilt_v, 0.0, 1e-12);  // it rolls freely about the line
  EXPECT_NEAR(std::abs(pad.u.x()), 1.0, 1e-9);
}

TEST(PadPatchTest, PressureCentroidFollowsTheDepths) {
  const PadPatch pad = Patch({{0, 0, 0}, {0.02, 0, 0}}, {1e-3, 3e-3});
  EXPECT_NEAR(pad.p.x(), 0.015, 1e-12);
  EXPECT_NEAR(pad.depth, 3e-3, 1e-15);
  // Twist about the segment's middle, whatever the pressure centroid: a quarter of its length.
  EXPECT_NEAR(pad.spin_radius, 0.005, 1e-12);
  EXPECT_NEAR(pad.tilt_u, 0.005, 1e-12);  // the edge nearer the pressure centroid
}

TEST(PadPatchTest, UnevenDepthsDoNotChangeTheTwistRadius) {
  // The same rectangle pressed harder on one side: the pressure centroid moves, the spin radius
  // (about the area centroid) does not.
  const double a = 0.01, b = 0.015;
  const std::vector<Eigen::Vector3d> corners = {{-a, -b, 0}, {a, -b, 0}, {a, b, 0}, {-a, b, 0}};
  const PadPatch even = Patch(corners, {5e-4, 5e-4, 5e-4, 5e-4});
  const PadPatch uneven = Patch(corners, {2e-4, 8e-4, 8e-4, 2e-4});
  EXPECT_NEAR(uneven.p.x(), 0.006, 1e-12);
  EXPECT_NEAR(uneven.spin_radius, even.spin_radius, 1e-12);
  EXPECT_NEAR(uneven.tilt_v, a - 0.006, 1e-9);  // 4 mm to the edge it would pivot on
}

TEST(PadPatchTest, OnePointHasNoExtent) {
  const PadPatch pad = Patch({{0.1, 0.2, 0.3}}, {0.0});
  EXPECT_EQ(pad.spin_radius, 0.0);
  EXPECT_EQ(pad.tilt_u, 0.0);
  EXPECT_EQ(pad.tilt_v, 0.0);
  EXPECT_LT((pad.p - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 1e-15);
}

// The pad model as sim_bench's "pad_physics" runs it.
ShakeOptions PadOptions(int trials, int iterations = 20) {
  ShakeOptions o = TestOptions(trials);
  o.physics.pad_contacts = true;
  o.physics.finger_inertia_scale = 100.0;
  o.physics.solver_iterations = iterations;
  return o;
}

TEST(PadContactTest, CentredGraspsHoldWithOneContactPerPad) {
  const ShakeResult box = RunOk(SimObject::Box({0.05, 0.05, 0.12}), CentredSideGrasp(0.025, 0.05), PadOptions(10));
  EXPECT_GE(box.num_held, 9);
  const ShakeResult cylinder = RunOk(SimObject::Cylinder(0.03, 0.12), CentredSideGrasp(0.03, 0.06), PadOptions(10));
  EXPECT_GE(cylinder.num_held, 9);
  for (const ShakeResult* r : {&box, &cylinder}) {
    for (const TrialResult& t : r->trials) EXPECT_LE(t.stats.contacts, 2 * t.stats.steps);
  }
}

TEST(PadContactTest, ZeroFrictionFails) {
  ShakeOptions o = PadOptions(3);
  SimObject box = SimObject::Box({0.05, 0.05, 0.12});
  box.friction = 0.0;
  const ShakeResult r = RunOk(box, CentredSideGrasp(0.025, 0.05), o);
  EXPECT_EQ(r.num_held, 0);
  for (const TrialResult& t : r.trials) EXPECT_NE(t.outcome, TrialOutcome::kCollidedOnApproach);
}

TEST(PadContactTest, BarSlipPointDoesNotDependOnTheIterationCount) {
  // The pad's twist capacity 2 mu F r_mean (0.31 N m) against the peak torque of the shake
  // (0.26 N m at 8 cm, 0.40 N m at 12 cm; bench/README.md): holds at 8 cm and slips at 12 cm
  // with 15 and with 40 QuickStep iterations alike.
  for (int iterations : {15, 40}) {
    SCOPED_TRACE(::testing::Message() << iterations << " iterations");
    const ShakeResult at8 = RunOk(LongBar(), TopDownGrasp({0.08, 0.0, 0.004}, {0, 1, 0}, 0.03), PadOptions(10, iterations));
    EXPECT_GE(at8.num_held, 8);
    const ShakeResult at12 = RunOk(LongBar(), TopDownGrasp({0.12, 0.0, 0.004}, {0, 1, 0}, 0.03), PadOptions(10, iterations));
    EXPECT_LE(at12.num_held, 2);
  }
}

TEST(PadContactTest, SameSeedGivesBitIdenticalResults) {
  ShakeOptions o = PadOptions(3);
  o.record_trajectory = true;
  const ShakeResult a = RunOk(SimObject::Box({0.05, 0.05, 0.12}), CentredSideGrasp(0.025, 0.05), o);
  const ShakeResult b = RunOk(SimObject::Box({0.05, 0.05, 0.12}), CentredSideGrasp(0.025, 0.05), o);
  ASSERT_EQ(a.trials.size(), b.trials.size());
  for (std::size_t i = 0; i < a.trials.size(); ++i) {
    EXPECT_EQ(a.trials[i].outcome, b.trials[i].outcome);
    EXPECT_EQ(a.trials[i].final_drift_m, b.trials[i].final_drift_m);
    EXPECT_EQ(a.trials[i].max_rotation_rad, b.trials[i].max_rotation_rad);
    EXPECT_EQ(a.trials[i].stats.contacts, b.trials[i].stats.contacts);
    ASSERT_EQ(a.trials[i].trajectory.size(), b.trials[i].trajectory.size());
    for (std::size_t k = 0; k < a.trials[i].trajectory.size(); ++k) {
      EXPECT_EQ(a.trials[i].trajectory[k].p_GO, b.trials[i].trajectory[k].p_GO);
      EXPECT_EQ(a.trials[i].trajectory[k].q_GO.coeffs(), b.trials[i].trajectory[k].q_GO.coeffs());
    }
  }
}

TEST(PadContactTest, NonPositiveFingerInertiaScaleIsRejected) {
  ShakeOptions o = TestOptions(1);
  o.physics.finger_inertia_scale = 0.0;
  const absl::Status s = o.Validate(grasp::GripperSpec{});
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("finger_inertia_scale"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace graspd::sim
