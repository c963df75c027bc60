// Behaviour of the ODE shake test (grasp-quality-gp-classification §IV.A): which grasps hold,
// which fail and why, determinism and thread-safety.

#include "sim/shake_simulator.h"

#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "sim/internal/ode_runtime.h"
#include "sim/mesh_primitives.h"
#include "sim/prepared_object.h"
#include "tests/sim/sim_test_scenes.h"

namespace graspd::sim {
namespace {

using testing::CentredSideGrasp;
using testing::LongBar;
using testing::RunOk;
using testing::SideGrasp;
using testing::TestOptions;
using testing::TopDownGrasp;

// Every field, bit for bit (EXPECT_EQ on doubles is exact).
void ExpectIdentical(const TrialResult& a, const TrialResult& b) {
  EXPECT_EQ(a.outcome, b.outcome);
  EXPECT_EQ(a.success, b.success);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.perturbation.gripper_offset_C, b.perturbation.gripper_offset_C);
  EXPECT_EQ(a.perturbation.gripper_rotation_C, b.perturbation.gripper_rotation_C);
  EXPECT_EQ(a.perturbation.object_offset_C, b.perturbation.object_offset_C);
  EXPECT_EQ(a.perturbation.object_rotation_C, b.perturbation.object_rotation_C);
  EXPECT_EQ(a.perturbation.friction, b.perturbation.friction);
  EXPECT_EQ(a.perturbation.mass_kg, b.perturbation.mass_kg);
  EXPECT_EQ(a.closed_width_m, b.closed_width_m);
  EXPECT_EQ(a.final_drift_m, b.final_drift_m);
  EXPECT_EQ(a.final_rotation_rad, b.final_rotation_rad);
  EXPECT_EQ(a.max_drift_m, b.max_drift_m);
  EXPECT_EQ(a.max_rotation_rad, b.max_rotation_rad);
  EXPECT_EQ(a.fall_time_s, b.fall_time_s);
  EXPECT_EQ(a.left_contact, b.left_contact);
  EXPECT_EQ(a.right_contact, b.right_contact);
  EXPECT_EQ(a.simulated_time_s, b.simulated_time_s);
  EXPECT_EQ(a.stats.steps, b.stats.steps);
  EXPECT_EQ(a.stats.narrowphase_runs, b.stats.narrowphase_runs);
  EXPECT_EQ(a.stats.contacts, b.stats.contacts);
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (std::size_t i = 0; i < a.trajectory.size(); ++i) {
    EXPECT_EQ(a.trajectory[i].time_s, b.trajectory[i].time_s);
    EXPECT_EQ(a.trajectory[i].p_GO, b.trajectory[i].p_GO);
    EXPECT_EQ(a.trajectory[i].q_GO.coeffs(), b.trajectory[i].q_GO.coeffs());
  }
}

void ExpectIdentical(const ShakeResult& a, const ShakeResult& b) {
  EXPECT_EQ(a.num_held, b.num_held);
  EXPECT_EQ(a.success_rate, b.success_rate);
  ASSERT_EQ(a.trials.size(), b.trials.size());
  for (std::size_t i = 0; i < a.trials.size(); ++i) {
    SCOPED_TRACE(::testing::Message() << "trial " << i);
    ExpectIdentical(a.trials[i], b.trials[i]);
  }
}


TEST(ShakeSimulatorTest, CentredGraspOnBoxHoldsInAtLeastNineOfTen) {
  // 5 x 5 x 12 cm box, 500 kg/m^3 -> 0.15 kg, side grasp at mid-height, 20 N per finger.
  const ShakeResult r = RunOk(SimObject::Box({0.05, 0.05, 0.12}), CentredSideGrasp(0.025, 0.05), TestOptions(10));
  ASSERT_EQ(r.trials.size(), 10u);
  EXPECT_GE(r.num_held, 9);
  EXPECT_DOUBLE_EQ(r.success_rate, r.num_held / 10.0);
  for (const TrialResult& t : r.trials) {
    if (!t.success) continue;
    EXPECT_TRUE(t.left_contact && t.right_contact);
    EXPECT_LE(t.final_drift_m, ShakeOptions{}.success.max_drift_m);
    EXPECT_LE(t.final_rotation_rad, ShakeOptions{}.success.max_rotation_rad);
    EXPECT_FALSE(t.fall_time_s.has_value());
    // The pads closed on the 5 cm box (within the perturbation's tilt and penetration).
    EXPECT_NEAR(t.closed_width_m, 0.05, 0.004);
    EXPECT_DOUBLE_EQ(t.simulated_time_s, ShakeOptions{}.protocol.TotalDuration());
  }
}

TEST(ShakeSimulatorTest, CentredGraspOnCylinderHoldsInAtLeastNineOfTen) {
  // r = 3 cm, h = 12 cm (0.17 kg), the scene of ode-shake-test.md.
  const ShakeResult r = RunOk(SimObject::Cylinder(0.03, 0.12), CentredSideGrasp(0.03, 0.06), TestOptions(10));
  EXPECT_GE(r.num_held, 9);
  EXPECT_GE(r.CountOutcome(TrialOutcome::kHeld), 9);
}

TEST(ShakeSimulatorTest, GraspAtTheTipOfALongBarFails) {
  // Top-down grasp 14 cm from the centre of the 30 cm bar (4 mm above its mid-plane: the palm
  // clears the top by 1 cm): the pads cover its last 2 cm, and
  // gravity's torque m g x = 0.27 kg * 9.81 * 0.14 m = 0.37 N m twists it out of the fingers.
  const ShakeResult tip = RunOk(LongBar(), TopDownGrasp({0.14, 0.0, 0.004}, {0, 1, 0}, 0.03), TestOptions(10));
  EXPECT_LE(tip.num_held, 1);
  for (const TrialResult& t : tip.trials) {
    EXPECT_NE(t.outcome, TrialOutcome::kCollidedOnApproach);
    EXPECT_NE(t.outcome, TrialOutcome::kDidNotClose);
    if (!t.success) EXPECT_GT(t.max_rotation_rad, ShakeOptions{}.success.max_rotation_rad * 0.5);
  }
  // The same bar grasped at its centre holds: the failure is the lever arm, not the bar.
  const ShakeResult centre = RunOk(LongBar(), TopDownGrasp({0.0, 0.0, 0.004}, {0, 1, 0}, 0.03), TestOptions(5));
  EXPECT_EQ(centre.num_held, 5);
}

TEST(ShakeSimulatorTest, OffCentreGraspOnTheBarHoldsAtEightAndSlipsByTwelveCentimetres) {
  // The default pad model: the pad's twist capacity 2 mu F r_mean = 0.31 N m against the peak
  // shake torque, which grows with the offset and is larger on the -x side, where gravity's and
  // the shake's torques add (bench/README.md "Pad model"): +x holds at 8 cm and slips by 12 cm,
  // -x slips by 8 cm. Pins the default physics (the shipped models' success labels).
  const ShakeResult at8 = RunOk(LongBar(), TopDownGrasp({0.08, 0.0, 0.004}, {0, 1, 0}, 0.03), TestOptions(10));
  EXPECT_GE(at8.num_held, 8);
  const ShakeResult at12 = RunOk(LongBar(), TopDownGrasp({0.12, 0.0, 0.004}, {0, 1, 0}, 0.03), TestOptions(10));
  EXPECT_LE(at12.num_held, 2);
  const ShakeResult at_minus8 = RunOk(LongBar(), TopDownGrasp({-0.08, 0.0, 0.004}, {0, 1, 0}, 0.03), TestOptions(10));
  EXPECT_LE(at_minus8.num_held, 2);
}

TEST(ShakeSimulatorTest, PointPatchSlipsBetweenSixAndTenCentimetres) {
  // The point patch (PhysicsParams::PointPatch()): where an off-centre grasp starts to slip is
  // set by how far QuickStep converges friction (bench/README.md, issue 4): with 50 iterations it
  // holds at 6 cm and slips at 10 cm.
  ShakeOptions o = TestOptions(10);
  o.physics = PhysicsParams::PointPatch();
  const ShakeResult at6 = RunOk(LongBar(), TopDownGrasp({0.06, 0.0, 0.004}, {0, 1, 0}, 0.03), o);
  EXPECT_GE(at6.num_held, 8);
  const ShakeResult at10 = RunOk(LongBar(), TopDownGrasp({0.10, 0.0, 0.004}, {0, 1, 0}, 0.03), o);
  EXPECT_LE(at10.num_held, 2);
}

TEST(ShakeSimulatorTest, ContactMergingLeavesPrimitivePatchesAlone) {
  // Box-face patch corners lie >= 2 cm apart: merging at 4 mm drops none of them, so the result
  // is bit-identical to no merging at all (ReduceContacts keeps the collider's order then).
  // Point contacts: the pad model folds each patch into one contact anyway.
  ShakeOptions merged = TestOptions(3), unmerged = TestOptions(3);
  merged.physics = unmerged.physics = PhysicsParams::PointPatch();
  ASSERT_GT(merged.physics.contact_merge_distance_m, 0.0);
  unmerged.physics.contact_merge_distance_m = 0.0;
  const SimObject box = SimObject::Box({0.05, 0.05, 0.12});
  ExpectIdentical(RunOk(box, CentredSideGrasp(0.025, 0.05), merged), RunOk(box, CentredSideGrasp(0.025, 0.05), unmerged));
}

TEST(ShakeSimulatorTest, ContactMergingCutsMeshContactsWithTheSameOutcomes) {
  // A lying 30 cm rod, r = 1.5 cm, as a 2k-triangle mesh, grasped top-down off-centre: the pad
  // touches it along a line of facets, where the trimesh collider returns near-duplicates.
  // Point contacts (PhysicsParams::PointPatch()): the pad model keeps one contact per pad.
  TriangleMesh rod = MakeCylinderMesh(0.015, 0.30, 100, 9);
  for (Eigen::Vector3d& v : rod.vertices) v = Eigen::Vector3d(v.z(), v.y(), -v.x());  // axis z -> x
  SimObject object = SimObject::Mesh(rod);
  object.density_kg_m3 = 1000.0;
  for (double x : {0.04, 0.08}) {
    SCOPED_TRACE(::testing::Message() << "grasp at x = " << x);
    ShakeOptions merged = TestOptions(5), unmerged = TestOptions(5);
    merged.physics = unmerged.physics = PhysicsParams::PointPatch();
    unmerged.physics.contact_merge_distance_m = 0.0;
    const grasp::Grasp g = TopDownGrasp({x, 0.0, 0.004}, {0, 1, 0}, 0.03);
    const ShakeResult a = RunOk(object, g, merged);
    const ShakeResult b = RunOk(object, g, unmerged);
    EXPECT_EQ(a.num_held, b.num_held);
    EXPECT_EQ(a.num_held, x < 0.06 ? 5 : 0);  // holds at 4 cm, slips at 8 cm, like the box bar
    long contacts_a = 0, steps_a = 0, contacts_b = 0, steps_b = 0;
    for (const TrialResult& t : a.trials) contacts_a += t.stats.contacts, steps_a += t.stats.steps;
    for (const TrialResult& t : b.trials) contacts_b += t.stats.contacts, steps_b += t.stats.steps;
    // Per step, at least 30 % fewer contacts (measured: 3.6-4.3 vs 7.2 per step).
    EXPECT_LT(static_cast<double>(contacts_a) / steps_a, 0.7 * static_cast<double>(contacts_b) / steps_b);
  }
}

TEST(ShakeSimulatorTest, ZeroFrictionFails) {
  for (const SimObject& base : {SimObject::Box({0.05, 0.05, 0.12}), SimObject::Cylinder(0.03, 0.12)}) {
    SimObject object = base;
    object.friction = 0.0;
    const double half = base.primitive.type == PrimitiveType::kBox ? 0.025 : 0.03;
    const ShakeResult r = RunOk(object, CentredSideGrasp(half, 2 * half), TestOptions(5));
    EXPECT_EQ(r.num_held, 0);
    EXPECT_EQ(r.success_rate, 0.0);
    for (const TrialResult& t : r.trials) {
      EXPECT_EQ(t.perturbation.friction, 0.0);  // mu (1 + s N) stays 0
      EXPECT_NE(t.outcome, TrialOutcome::kCollidedOnApproach);
      EXPECT_LT(t.simulated_time_s, ShakeOptions{}.protocol.TotalDuration());  // decided early
    }
  }
}

TEST(ShakeSimulatorTest, PalmInsideTheObjectCollidesOnApproach) {
  // Closing-region centre on the cylinder axis: the palm face (2 cm behind it) is 1 cm inside.
  const ShakeResult r = RunOk(SimObject::Cylinder(0.03, 0.12), SideGrasp({0, 0, 0}, 0.06), TestOptions(3));
  EXPECT_EQ(r.CountOutcome(TrialOutcome::kCollidedOnApproach), 3);
  for (const TrialResult& t : r.trials) EXPECT_LT(t.simulated_time_s, ShakeOptions{}.protocol.approach_duration_s);
}

TEST(ShakeSimulatorTest, GraspBesideTheObjectDoesNotClose) {
  // 20 cm to the side of the cylinder: the fingers close on air.
  const ShakeResult r = RunOk(SimObject::Cylinder(0.03, 0.12), SideGrasp({-0.015, 0.2, 0}, 0.06), TestOptions(3));
  EXPECT_EQ(r.CountOutcome(TrialOutcome::kDidNotClose), 3);
  for (const TrialResult& t : r.trials) {
    EXPECT_FALSE(t.left_contact);
    EXPECT_FALSE(t.right_contact);
  }
}

TEST(ShakeSimulatorTest, SameSeedGivesBitIdenticalResults) {
  ShakeOptions options = TestOptions(4, 42);
  options.record_trajectory = true;
  const SimObject object = SimObject::Cylinder(0.03, 0.12);
  const grasp::Grasp grasp = CentredSideGrasp(0.03, 0.06);
  const ShakeResult a = RunOk(object, grasp, options);
  const ShakeResult b = RunOk(object, grasp, options);
  ExpectIdentical(a, b);
  ASSERT_FALSE(a.trials.empty());
  EXPECT_FALSE(a.trials[0].trajectory.empty());

  // A different seed draws different perturbations.
  options.seed = 43;
  const ShakeResult c = RunOk(object, grasp, options);
  EXPECT_NE(a.trials[0].perturbation.gripper_offset_C, c.trials[0].perturbation.gripper_offset_C);
  EXPECT_NE(a.trials[0].seed, c.trials[0].seed);
}

TEST(ShakeSimulatorTest, TrialsAreIndependentOfTheirOrder) {
  // RunTrial(i) alone reproduces trials[i] of a full run (on another simulator).
  const ShakeOptions options = TestOptions(3, 7);
  absl::StatusOr<PreparedObject> object = PrepareObject(SimObject::Box({0.05, 0.05, 0.12}), options.limits);
  ASSERT_TRUE(object.ok()) << object.status();
  const grasp::Grasp grasp = CentredSideGrasp(0.025, 0.05);
  ShakeSimulator sim;
  absl::StatusOr<ShakeResult> all = sim.Run(*object, grasp, grasp::GripperSpec{}, options);
  ASSERT_TRUE(all.ok()) << all.status();
  ShakeSimulator other;
  for (int i : {2, 0, 1}) {
    absl::StatusOr<TrialResult> one = other.RunTrial(*object, grasp, grasp::GripperSpec{}, options, i);
    ASSERT_TRUE(one.ok()) << one.status();
    SCOPED_TRACE(::testing::Message() << "trial " << i);
    ExpectIdentical(all->trials[i], *one);
  }
}

TEST(ShakeSimulatorTest, TwoThreadsGiveTheSameResultsAsSerial) {
  EXPECT_TRUE(internal::RandomStreamIsThreadLocal())
      << "ODE's dRandInt is not interposed: steps are serialised across threads (still deterministic)";
  struct Job {
    SimObject object;
    grasp::Grasp grasp;
    ShakeOptions options;
  };
  ShakeOptions o1 = TestOptions(3, 11), o2 = TestOptions(3, 12);
  o1.record_trajectory = true;
  const std::vector<Job> jobs = {{SimObject::Cylinder(0.03, 0.12), CentredSideGrasp(0.03, 0.06), o1},
                                 {LongBar(), TopDownGrasp({0.06, 0.0, 0.004}, {0, 1, 0}, 0.03), o2}};
  std::vector<ShakeResult> serial;
  for (const Job& j : jobs) serial.push_back(RunOk(j.object, j.grasp, j.options));

  std::vector<absl::StatusOr<ShakeResult>> parallel(jobs.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    threads.emplace_back([&, i] {
      parallel[i] = RunShakeTest(jobs[i].object, jobs[i].grasp, grasp::GripperSpec{}, jobs[i].options);
    });
  }
  for (auto& t : threads) t.join();
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    ASSERT_TRUE(parallel[i].ok()) << parallel[i].status();
    SCOPED_TRACE(::testing::Message() << "job " << i);
    ExpectIdentical(serial[i], *parallel[i]);
  }
}

TEST(ShakeSimulatorTest, MeshAndCloudModelsOfACylinderHold) {
  const TriangleMesh mesh = MakeCylinderMesh(0.03, 0.12, 48, 4);
  const std::vector<Eigen::Vector3d> points = SampleMeshSurface(mesh, 3000, 5);
  struct Case {
    const char* name;
    SimObject object;
    double half_depth;  // of the collision geometry along the approach
  };
  SimObject spheres = SimObject::Cloud(points, CloudModel::kVoxelSpheres);
  spheres.cloud.voxel_size_m = 0.006;
  const std::vector<Case> cases = {
      {"mesh", SimObject::Mesh(mesh), 0.03},
      {"hull", SimObject::Cloud(points, CloudModel::kConvexHull), 0.03},
      {"pieces", SimObject::Cloud(points, CloudModel::kConvexPieces), 0.03},
      // Voxel spheres stand voxel/2 proud of the sampled surface.
      {"spheres", spheres, 0.03 + 0.003}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    ShakeOptions options = TestOptions(3);
    options.protocol.open_clearance_m = 0.013;
    const ShakeResult r = RunOk(c.object, CentredSideGrasp(c.half_depth, 0.06), options);
    EXPECT_GE(r.num_held, 2);
  }
}

TEST(ShakeSimulatorTest, RecordsTheTrajectoryAtTheRequestedPeriod) {
  ShakeOptions options = TestOptions(1);
  options.record_trajectory = true;
  options.trajectory_period_s = 0.05;
  const ShakeResult r = RunOk(SimObject::Cylinder(0.03, 0.12), CentredSideGrasp(0.03, 0.06), options);
  ASSERT_EQ(r.trials.size(), 1u);
  const TrialResult& t = r.trials[0];
  ASSERT_TRUE(t.success);
  // One sample every 50 steps over 4000 steps.
  EXPECT_EQ(t.trajectory.size(), static_cast<std::size_t>(options.protocol.TotalDuration() / 0.05 + 0.5));
  EXPECT_NEAR(t.trajectory.front().time_s, 0.05, 1e-12);
  // Held: the object ends (close to) where it was in the palm frame when the lift started.
  const int lift_sample = static_cast<int>((options.protocol.approach_duration_s + options.protocol.close_duration_s) / 0.05 + 0.5) - 1;
  EXPECT_NEAR((t.trajectory.back().p_GO - t.trajectory[lift_sample].p_GO).norm(), t.final_drift_m, 1e-9);
}

TEST(ShakeSimulatorTest, CancelledRunReturnsCancelled) {
  ShakeSimulator sim;
  absl::StatusOr<ShakeResult> r = sim.Run(SimObject::Cylinder(0.03, 0.12), CentredSideGrasp(0.03, 0.06),
                                          grasp::GripperSpec{}, TestOptions(2), [] { return true; });
  EXPECT_EQ(r.status().code(), absl::StatusCode::kCancelled);
}

}  // namespace
}  // namespace graspd::sim
