// Every bad input of the shake test is INVALID_ARGUMENT with a message naming the bad value,
// and nothing is simulated (RunShakeTest validates before building an ODE world).

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "sim/mesh_primitives.h"
#include "sim/prepared_object.h"
#include "sim/shake_simulator.h"
#include "tests/sim/sim_test_scenes.h"

namespace graspd::sim {
namespace {

using testing::CentredSideGrasp;
using testing::TestOptions;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void ExpectInvalid(const absl::Status& s, const std::string& needle) {
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_NE(std::string(s.message()).find(needle), std::string::npos)
      << "message \"" << s.message() << "\" does not mention \"" << needle << "\"";
}

absl::Status RunStatus(const SimObject& object, const grasp::Grasp& grasp = CentredSideGrasp(0.03, 0.06),
                 const ShakeOptions& options = TestOptions(1)) {
  return RunShakeTest(object, grasp, grasp::GripperSpec{}, options).status();
}

SimObject GoodCylinder() { return SimObject::Cylinder(0.03, 0.12); }

TEST(ValidationTest, EmptyMesh) { ExpectInvalid(RunStatus(SimObject::Mesh(TriangleMesh{})), "mesh is empty"); }

TEST(ValidationTest, FlatMeshIsDegenerate) {
  // A closed-looking tetrahedron squashed into the plane z = 0: zero volume.
  TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {0.05, 0, 0}, {0, 0.05, 0}, {0.05, 0.05, 0}};
  flat.triangles = {{0, 1, 2}, {1, 3, 2}, {0, 2, 1}, {1, 2, 3}};
  ExpectInvalid(RunStatus(SimObject::Mesh(flat)), "degenerate");
}

TEST(ValidationTest, MeshIndexOutOfRange) {
  TriangleMesh mesh = MakeBoxMesh({0.05, 0.05, 0.05});
  mesh.triangles[3][1] = 99;
  ExpectInvalid(RunStatus(SimObject::Mesh(mesh)), "references vertex 99");
}

TEST(ValidationTest, MeshOverTheSizeCaps) {
  ShakeOptions options = TestOptions(1);
  const TriangleMesh mesh = MakeCylinderMesh(0.03, 0.12, 100, 9);  // 1002 vertices, 2000 triangles
  options.limits.max_mesh_vertices = 1000;
  ExpectInvalid(RunStatus(SimObject::Mesh(mesh), CentredSideGrasp(0.03, 0.06), options), "1002 vertices, over the cap of 1000");
  options.limits.max_mesh_vertices = 200000;
  options.limits.max_mesh_triangles = 1999;
  ExpectInvalid(RunStatus(SimObject::Mesh(mesh), CentredSideGrasp(0.03, 0.06), options), "2000 triangles, over the cap of 1999");
}

TEST(ValidationTest, CloudOverTheSizeCaps) {
  ShakeOptions options = TestOptions(1);
  options.limits.max_cloud_points = 500;
  const auto points = SampleMeshSurface(MakeCylinderMesh(0.03, 0.12, 32), 501, 1);
  ExpectInvalid(RunStatus(SimObject::Cloud(points), CentredSideGrasp(0.03, 0.06), options), "501 points, over the cap of 500");
  // Voxel spheres: 1 mm voxels on a 3 x 12 cm cylinder give far more than 100 spheres.
  options.limits.max_cloud_points = 500000;
  options.limits.max_voxel_spheres = 100;
  SimObject spheres = SimObject::Cloud(points, CloudModel::kVoxelSpheres);
  spheres.cloud.voxel_size_m = 0.001;
  ExpectInvalid(RunStatus(spheres, CentredSideGrasp(0.03, 0.06), options), "over the cap of 100");
}

TEST(ValidationTest, TooFewOrCoplanarCloudPoints) {
  ExpectInvalid(RunStatus(SimObject::Cloud({{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}})), "3 points");
  std::vector<Eigen::Vector3d> plane;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) plane.emplace_back(0.005 * i, 0.005 * j, 0.0);
  }
  ExpectInvalid(RunStatus(SimObject::Cloud(plane)), "coplanar");
}

TEST(ValidationTest, NonFiniteCloudPoint) {
  auto points = SampleMeshSurface(MakeBoxMesh({0.05, 0.05, 0.05}), 100, 2);
  points[17].y() = kNaN;
  ExpectInvalid(RunStatus(SimObject::Cloud(points)), "cloud point 17");
}

TEST(ValidationTest, WidthOverTheGrippersMaximum) {
  ExpectInvalid(RunStatus(GoodCylinder(), CentredSideGrasp(0.03, 0.09)), "exceeds the gripper's max_width_m 0.085");
}

TEST(ValidationTest, NanGraspPose) {
  grasp::Grasp g = CentredSideGrasp(0.03, 0.06);
  g.position.x() = kNaN;
  ExpectInvalid(RunStatus(GoodCylinder(), g), "position (nan");
  g = CentredSideGrasp(0.03, 0.06);
  g.rotation(1, 2) = kNaN;
  ExpectInvalid(RunStatus(GoodCylinder(), g), "orientation is not finite");
}

TEST(ValidationTest, NanOrNonRigidObjectPose) {
  SimObject o = GoodCylinder();
  o.position_CO.z() = kNaN;
  ExpectInvalid(RunStatus(o), "object position");
  o = GoodCylinder();
  o.rotation_CO(0, 0) = 2.0;
  ExpectInvalid(RunStatus(o), "orthonormal");
}

TEST(ValidationTest, NonPositiveDensityOrMass) {
  for (double bad : {0.0, -1.0, kNaN}) {
    SimObject o = GoodCylinder();
    o.density_kg_m3 = bad;
    ExpectInvalid(RunStatus(o), "density_kg_m3");
    o = GoodCylinder();
    o.mass_kg = bad;
    ExpectInvalid(RunStatus(o), "mass_kg");
  }
}

TEST(ValidationTest, NegativeOrNanFriction) {
  // Zero friction is a valid (frictionless) experiment; see ShakeSimulatorTest.ZeroFrictionFails.
  for (double bad : {-0.1, kNaN, std::numeric_limits<double>::infinity()}) {
    SimObject o = GoodCylinder();
    o.friction = bad;
    ExpectInvalid(RunStatus(o), "object.friction");
  }
}

TEST(ValidationTest, BadPrimitiveSizes) {
  ExpectInvalid(RunStatus(SimObject::Box({0.05, -0.05, 0.05})), "box_size");
  ExpectInvalid(RunStatus(SimObject::Cylinder(0.0, 0.1)), "radius_m");
  ExpectInvalid(RunStatus(SimObject::Cylinder(0.03, 3.0)), "exceeds the cap");
}

TEST(ValidationTest, BadOptions) {
  ShakeOptions o = TestOptions(0);
  ExpectInvalid(RunStatus(GoodCylinder(), CentredSideGrasp(0.03, 0.06), o), "num_trials");
  o = TestOptions(1);
  o.protocol.grip_force_n = 25.0;
  ExpectInvalid(RunStatus(GoodCylinder(), CentredSideGrasp(0.03, 0.06), o), "grip_force_n 25");
  o = TestOptions(1);
  o.physics.time_step_s = 0.05;
  ExpectInvalid(RunStatus(GoodCylinder(), CentredSideGrasp(0.03, 0.06), o), "time_step_s");
  o = TestOptions(1);
  o.protocol.shake_frequency_hz = kNaN;
  ExpectInvalid(RunStatus(GoodCylinder(), CentredSideGrasp(0.03, 0.06), o), "shake_frequency_hz");
  o = TestOptions(1);
  o.perturbation.mass_relative_stddev = -0.1;
  ExpectInvalid(RunStatus(GoodCylinder(), CentredSideGrasp(0.03, 0.06), o), "mass_relative_stddev");
  o = TestOptions(1);
  o.physics.contact_merge_distance_m = -0.001;
  ExpectInvalid(RunStatus(GoodCylinder(), CentredSideGrasp(0.03, 0.06), o), "contact_merge_distance_m");
}

TEST(ValidationTest, BadGripperSpec) {
  grasp::GripperSpec spec;
  spec.finger_length_m = -0.01;
  const absl::Status s = RunShakeTest(GoodCylinder(), CentredSideGrasp(0.03, 0.06), spec, TestOptions(1)).status();
  ExpectInvalid(s, "finger_length_m");
}

TEST(ValidationTest, GoodInputIsAccepted) {
  EXPECT_TRUE(ValidateSimObject(GoodCylinder(), ObjectLimits{}).ok());
  EXPECT_TRUE(ValidateShakeRequest(CentredSideGrasp(0.03, 0.06), grasp::GripperSpec{}, TestOptions(1)).ok());
  SimObject frictionless = GoodCylinder();
  frictionless.friction = 0.0;
  EXPECT_TRUE(ValidateSimObject(frictionless, ObjectLimits{}).ok());
}

}  // namespace
}  // namespace graspd::sim
