// Rule-based task teacher (sim/teacher/) on hand-built grasps, plus a shake-test smoke test of a
// procedural mug grasped at its body.
#include <gtest/gtest.h>

#include "grasp/gripper.h"
#include "sim/objects/procedural_objects.h"
#include "sim/shake_simulator.h"
#include "sim/teacher/task_teacher.h"

namespace graspd::sim {
namespace {

/// Grasp with columns (closing, axis = approach x closing, approach).
grasp::Grasp MakeGrasp(const Eigen::Vector3d& p, const Eigen::Vector3d& closing, const Eigen::Vector3d& approach,
                       double width) {
  grasp::Grasp g;
  g.rotation.col(0) = closing.normalized();
  g.rotation.col(2) = approach.normalized();
  g.rotation.col(1) = g.rotation.col(2).cross(g.rotation.col(0));
  g.position = p;
  g.width_m = width;
  return g;
}

const grasp::GripperSpec kSpec;  // 8.5 cm opening, pads 2 cm (axis) x 4 cm (approach), fingers 1 cm

MugParams TestMug() {
  MugParams p;
  p.radius_bottom_m = 0.035;
  p.radius_top_m = 0.036;
  p.height_m = 0.10;
  p.wall_m = 0.004;
  p.handle_reach_m = 0.028;
  p.handle_radius_m = 0.0055;
  return p;
}

TaskTeacher Teacher(const LabelledMesh& m) {
  auto t = TaskTeacher::Create(m);
  EXPECT_TRUE(t.ok()) << t.status();
  return *std::move(t);
}

TeacherLabel L(const TaskTeacher& t, const grasp::Grasp& g, Task task,
               const Eigen::Isometry3d& X_CO = Eigen::Isometry3d::Identity()) {
  auto l = t.Label(g, kSpec, task, X_CO);
  EXPECT_TRUE(l.ok()) << l.status();
  return *l;
}

int Part(const std::array<int, kNumPartLabels>& a, PartLabel l) { return a[static_cast<int>(l)]; }

/// Side grasp of the mug body from -x (opposite the handle at +x), closing along y, at height z:
/// the closing region's centre 1.5 cm behind the front wall so the palm clears it by 5 mm.
grasp::Grasp MugBodyGrasp(const MugParams& p, double z) {
  const double r = p.radius_bottom_m + (p.radius_top_m - p.radius_bottom_m) * z / p.height_m;
  return MakeGrasp({-(r - 0.015), 0.0, z}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), 2 * r + 0.004);
}

/// Grasp of the handle's outer bar from +x (approach -x), closing along y.
grasp::Grasp MugHandleGrasp(const MugParams& p) {
  const double z_c = 0.5 * (p.handle_low + p.handle_high) * p.height_m;
  const double x_bar = p.radius_bottom_m - 0.6 * p.wall_m + p.handle_reach_m + 0.0005;  // centre line at theta = pi/2
  return MakeGrasp({x_bar + 0.005, 0.0, z_c}, Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX(),
                   2 * p.handle_radius_m + 0.006);
}

TEST(TaskTeacherTest, ParsesTaskNamesAndSynonyms) {
  EXPECT_EQ(*ParseTask("pouring"), Task::kPouring);
  EXPECT_EQ(*ParseTask("Tool-Use"), Task::kToolUse);
  EXPECT_EQ(*ParseTask("handle"), Task::kToolUse);
  EXPECT_EQ(*ParseTask("lift-up"), Task::kLiftUp);
  EXPECT_EQ(*ParseTask("corks"), Task::kCap);
  for (Task t : AllTasks()) EXPECT_EQ(*ParseTask(TaskName(t)), t);
  auto bad = ParseTask("juggling");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("juggling"), std::string::npos);
}

TEST(TaskTeacherTest, MugBodyGraspIsGoodForPouringHandoverAndLiftUp) {
  const MugParams p = TestMug();
  const TaskTeacher t = Teacher(MakeMug(p));
  const grasp::Grasp g = MugBodyGrasp(p, 0.045);
  const TeacherLabel pour = L(t, g, Task::kPouring);
  EXPECT_TRUE(pour.applicable);
  EXPECT_TRUE(pour.positive) << pour.reason;
  EXPECT_GT(Part(pour.grasped, PartLabel::kBody), 50);
  EXPECT_EQ(Part(pour.covered, PartLabel::kHandle), 0);
  EXPECT_EQ(pour.penetrating, 0);
  EXPECT_TRUE(L(t, g, Task::kHandover).positive);
  const TeacherLabel lift = L(t, g, Task::kLiftUp);
  EXPECT_TRUE(lift.positive) << lift.reason;
  const TeacherLabel tool = L(t, g, Task::kToolUse);
  EXPECT_FALSE(tool.applicable);
  EXPECT_FALSE(tool.positive);
  EXPECT_FALSE(L(t, g, Task::kCap).applicable);
}

TEST(TaskTeacherTest, MugHandleGraspIsBadForPouringAndHandover) {
  const MugParams p = TestMug();
  const TaskTeacher t = Teacher(MakeMug(p));
  const grasp::Grasp g = MugHandleGrasp(p);
  const TeacherLabel pour = L(t, g, Task::kPouring);
  EXPECT_TRUE(pour.applicable);
  EXPECT_FALSE(pour.positive);
  EXPECT_GT(Part(pour.grasped, PartLabel::kHandle), 10);
  EXPECT_EQ(Part(pour.grasped, PartLabel::kBody), 0);
  EXPECT_NE(pour.reason.find("handle"), std::string::npos) << pour.reason;
  EXPECT_FALSE(L(t, g, Task::kHandover).positive);
  EXPECT_FALSE(L(t, g, Task::kToolUse).applicable);  // a mug is no tool
  // The handle sits ~5 cm from the centre of mass: no lift-up grasp.
  const TeacherLabel lift = L(t, g, Task::kLiftUp);
  EXPECT_FALSE(lift.positive) << lift.reason;
  EXPECT_GT(lift.com_region_distance_m, 0.2 * t.max_extent_m());
}

TEST(TaskTeacherTest, GraspOverTheMugRimCoversTheOpening) {
  const MugParams p = TestMug();
  const TaskTeacher t = Teacher(MakeMug(p));
  // Top-down, closing across the whole rim: the closing region holds rim and opening disc.
  const grasp::Grasp across = MakeGrasp({0, 0, p.height_m - 0.005}, Eigen::Vector3d::UnitY(),
                                        -Eigen::Vector3d::UnitZ(), 2 * p.radius_top_m + 0.006);
  const TeacherLabel pour = L(t, across, Task::kPouring);
  EXPECT_FALSE(pour.positive) << pour.reason;
  EXPECT_GT(Part(pour.covered, PartLabel::kOpening), 0);
  EXPECT_NE(pour.reason.find("opening"), std::string::npos) << pour.reason;
  EXPECT_FALSE(L(t, across, Task::kLiftUp).positive);  // centre of mass ~4 cm below the pads
  EXPECT_TRUE(L(t, across, Task::kHandover).positive);
}

TEST(TaskTeacherTest, KnifeAtTheHandleIsToolUseAtTheBladeIsHandover) {
  const KnifeParams p;
  const TaskTeacher t = Teacher(MakeKnife(p));
  const double z_c = 0.5 * p.handle_thickness_m;
  // Top-down grasps, closing across the width (y), pads along x.
  const grasp::Grasp handle = MakeGrasp({-0.5 * p.handle_length_m, 0, z_c}, Eigen::Vector3d::UnitY(),
                                        -Eigen::Vector3d::UnitZ(), p.handle_width_m + 0.006);
  const double y_s = 0.3 * p.handle_width_m;  // the blade's spine (procedural_objects.cc)
  const grasp::Grasp blade = MakeGrasp({0.4 * p.blade_length_m, y_s - 0.5 * p.blade_width_m, z_c},
                                       Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitZ(), p.blade_width_m + 0.006);
  const grasp::Grasp junction = MakeGrasp({0.0, 0, z_c}, Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitZ(),
                                          std::max(p.handle_width_m, p.blade_width_m) + 0.03);

  const TeacherLabel tool_h = L(t, handle, Task::kToolUse);
  EXPECT_TRUE(tool_h.applicable);
  EXPECT_TRUE(tool_h.positive) << tool_h.reason;
  EXPECT_FALSE(L(t, handle, Task::kHandover).positive);
  EXPECT_FALSE(L(t, handle, Task::kPouring).applicable);

  const TeacherLabel tool_b = L(t, blade, Task::kToolUse);
  EXPECT_FALSE(tool_b.positive) << tool_b.reason;
  EXPECT_GT(Part(tool_b.grasped, PartLabel::kBlade), 10);
  EXPECT_TRUE(L(t, blade, Task::kHandover).positive);

  const TeacherLabel tool_j = L(t, junction, Task::kToolUse);  // on the handle but touching the blade
  EXPECT_FALSE(tool_j.positive) << tool_j.reason;
  EXPECT_NE(tool_j.reason.find("blade"), std::string::npos) << tool_j.reason;
}

TEST(TaskTeacherTest, HammerAndScrewdriverHandlesVersusWorkingEnds) {
  const HammerParams h;
  const TaskTeacher hammer = Teacher(MakeHammer(h));
  const double z_h = 0.5 * h.head_height_m;
  const grasp::Grasp grip = MakeGrasp({0.25 * h.handle_length_m, 0, z_h}, Eigen::Vector3d::UnitY(),
                                      -Eigen::Vector3d::UnitZ(), h.handle_width_m + 0.008);
  const grasp::Grasp head = MakeGrasp({h.handle_length_m, 0.03, z_h}, Eigen::Vector3d::UnitX(),
                                      -Eigen::Vector3d::UnitZ(), h.head_width_m + 0.008);
  EXPECT_TRUE(L(hammer, grip, Task::kToolUse).positive) << L(hammer, grip, Task::kToolUse).reason;
  EXPECT_FALSE(L(hammer, head, Task::kToolUse).positive);
  EXPECT_TRUE(L(hammer, head, Task::kHandover).positive) << L(hammer, head, Task::kHandover).reason;

  const ScrewdriverParams s;
  const TaskTeacher driver = Teacher(MakeScrewdriver(s));
  const grasp::Grasp handle = MakeGrasp({0.5 * s.handle_length_m, 0, s.handle_radius_m}, Eigen::Vector3d::UnitY(),
                                        -Eigen::Vector3d::UnitZ(), 2 * s.handle_radius_m + 0.006);
  const grasp::Grasp shaft = MakeGrasp({s.handle_length_m + 0.5 * s.shaft_length_m, 0, s.handle_radius_m},
                                       Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitZ(), 2 * s.shaft_radius_m + 0.006);
  EXPECT_TRUE(L(driver, handle, Task::kToolUse).positive) << L(driver, handle, Task::kToolUse).reason;
  const TeacherLabel on_shaft = L(driver, shaft, Task::kToolUse);
  EXPECT_FALSE(on_shaft.positive);
  EXPECT_GT(Part(on_shaft.grasped, PartLabel::kShaft), 0);
  EXPECT_TRUE(L(driver, shaft, Task::kHandover).positive);
}

TEST(TaskTeacherTest, BottleAndPenCaps) {
  const BottleParams b;
  const TaskTeacher bottle = Teacher(MakeBottle(b));
  const double z_cap = b.body_height_m + b.shoulder_height_m + b.neck_height_m;
  const grasp::Grasp cap = MakeGrasp({0, 0, z_cap + 0.5 * b.cap_height_m}, Eigen::Vector3d::UnitX(),
                                     -Eigen::Vector3d::UnitZ(), 2 * b.cap_radius_m + 0.004);
  const TeacherLabel at_cap = L(bottle, cap, Task::kCap);
  EXPECT_TRUE(at_cap.applicable);
  EXPECT_TRUE(at_cap.positive) << at_cap.reason;
  EXPECT_FALSE(L(bottle, cap, Task::kPouring).positive);  // a bottle pours through its cap
  const grasp::Grasp body = MakeGrasp({-(b.body_radius_m - 0.015), 0, 0.08}, Eigen::Vector3d::UnitY(),
                                      Eigen::Vector3d::UnitX(), 2 * b.body_radius_m + 0.004);
  EXPECT_FALSE(L(bottle, body, Task::kCap).positive);
  EXPECT_TRUE(L(bottle, body, Task::kPouring).positive) << L(bottle, body, Task::kPouring).reason;

  const PenParams p;
  const TaskTeacher pen = Teacher(MakePen(p));
  const double rc = p.radius_m + p.cap_extra_m;
  // Closing along z (vertical) on the lying pen, approach along -y from the side without the clip.
  const grasp::Grasp pen_cap = MakeGrasp({p.length_m - 0.5 * p.cap_length_m, -0.012, rc}, Eigen::Vector3d::UnitZ(),
                                         Eigen::Vector3d::UnitY(), 2 * rc + 0.004);
  const grasp::Grasp pen_body = MakeGrasp({0.4 * p.length_m, -0.012, rc}, Eigen::Vector3d::UnitZ(),
                                          Eigen::Vector3d::UnitY(), 2 * rc + 0.004);
  EXPECT_TRUE(L(pen, pen_cap, Task::kCap).positive) << L(pen, pen_cap, Task::kCap).reason;
  EXPECT_FALSE(L(pen, pen_body, Task::kCap).positive) << L(pen, pen_body, Task::kCap).reason;
  EXPECT_FALSE(L(pen, pen_cap, Task::kPouring).applicable);
}

TEST(TaskTeacherTest, AirGraspsAndPenetratingGraspsAreNegativeForEveryTask) {
  const MugParams p = TestMug();
  const TaskTeacher t = Teacher(MakeMug(p));
  const grasp::Grasp air = MakeGrasp({0.3, 0.3, 0.05}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), 0.05);
  grasp::Grasp squeeze = MugBodyGrasp(p, 0.045);
  squeeze.width_m = 2 * p.radius_bottom_m - 0.02;  // fingers 1 cm inside the wall
  auto a = t.LabelAll(air, kSpec);
  auto s = t.LabelAll(squeeze, kSpec);
  ASSERT_TRUE(a.ok() && s.ok());
  for (int i = 0; i < kNumTasks; ++i) {
    EXPECT_FALSE((*a)[i].positive);
    EXPECT_FALSE((*s)[i].positive);
    if ((*a)[i].applicable) { EXPECT_NE((*a)[i].reason.find("air"), std::string::npos) << (*a)[i].reason; }
    if ((*s)[i].applicable) { EXPECT_NE((*s)[i].reason.find("penetrate"), std::string::npos) << (*s)[i].reason; }
  }
  TeacherOptions lenient;
  lenient.reject_collisions = false;
  auto t2 = TaskTeacher::Create(MakeMug(p), lenient);
  ASSERT_TRUE(t2.ok());
  EXPECT_TRUE(t2->Label(squeeze, kSpec, Task::kHandover)->positive);
}

TEST(TaskTeacherTest, LabelIsInvariantToTheFrameTheGraspIsGivenIn) {
  const KnifeParams p;
  const TaskTeacher t = Teacher(MakeKnife(p));
  const grasp::Grasp g_O = MakeGrasp({-0.05, 0, 0.5 * p.handle_thickness_m}, Eigen::Vector3d::UnitY(),
                                     -Eigen::Vector3d::UnitZ(), p.handle_width_m + 0.006);
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
  X_CO.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  X_CO.translation() = Eigen::Vector3d(0.2, -0.1, 0.6);
  grasp::Grasp g_C = g_O;
  g_C.position = X_CO * g_O.position;
  g_C.rotation = X_CO.linear() * g_O.rotation;
  for (Task task : AllTasks()) {
    const TeacherLabel a = L(t, g_O, task), b = L(t, g_C, task, X_CO);
    EXPECT_EQ(a.positive, b.positive) << TaskName(task);
    EXPECT_EQ(a.grasped, b.grasped) << TaskName(task);
    EXPECT_EQ(a.covered, b.covered) << TaskName(task);
  }
}

TEST(TaskTeacherTest, RejectsBadInput) {
  const TaskTeacher t = Teacher(MakeGlass(GlassParams{}));
  grasp::Grasp g = MakeGrasp({0, 0, 0.05}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), 0.07);
  g.position.x() = std::nan("");
  EXPECT_EQ(t.Label(g, kSpec, Task::kPouring).status().code(), absl::StatusCode::kInvalidArgument);
  grasp::GripperSpec bad = kSpec;
  bad.finger_width_m = -1;
  g.position.x() = 0;
  EXPECT_FALSE(t.Label(g, bad, Task::kPouring).ok());
  TeacherOptions o;
  o.sample_spacing_m = 0;
  EXPECT_FALSE(TaskTeacher::Create(MakeGlass(GlassParams{}), o).ok());
  EXPECT_FALSE(TaskTeacher::Create(LabelledMesh{}).ok());
}

TEST(TaskTeacherTest, SameSeedSameSamplesAndLabels) {
  auto m = RandomObject(ObjectClass::kMug, 3);
  ASSERT_TRUE(m.ok());
  const TaskTeacher a = Teacher(*m), b = Teacher(*m);
  EXPECT_EQ(a.num_samples(), b.num_samples());
  const grasp::Grasp g = MakeGrasp({0, 0, 0.05}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), 0.08);
  for (Task task : AllTasks()) EXPECT_EQ(L(a, g, task).grasped, L(b, g, task).grasped);
}

TEST(ShakeSmokeTest, ProceduralMugHeldAtItsBody) {
  const MugParams p = TestMug();
  const LabelledMesh mug = MakeMug(p);
  auto object = ToSimObject(mug);
  ASSERT_TRUE(object.ok()) << object.status();
  const grasp::Grasp g = MugBodyGrasp(p, LabelledMeshMass(mug).center_of_mass.z());
  ShakeOptions options;
  options.num_trials = 2;
  options.seed = 5;
  auto result = RunShakeTest(*object, g, kSpec, options);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->trials.size(), 2u);
  for (const TrialResult& trial : result->trials) {
    EXPECT_NE(trial.outcome, TrialOutcome::kCollidedOnApproach);
    EXPECT_NE(trial.outcome, TrialOutcome::kUnstable);
    EXPECT_NE(trial.outcome, TrialOutcome::kDidNotClose);
  }
  EXPECT_GE(result->num_held, 1) << TrialOutcomeName(result->trials[0].outcome);
}

}  // namespace
}  // namespace graspd::sim
