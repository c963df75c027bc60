// Closed forms for the object models: mesh and primitive mass properties, convex hulls, object
// preparation (centre-of-mass frame), the commanded palm trajectory.

#include <cmath>

#include <gtest/gtest.h>

#include "sim/convex_hull.h"
#include "sim/mass_properties.h"
#include "sim/mesh_primitives.h"
#include "sim/palm_trajectory.h"
#include "sim/prepared_object.h"

namespace graspd::sim {
namespace {

TEST(MassPropertiesTest, BoxMeshMatchesTheBoxClosedForm) {
  const Eigen::Vector3d size(0.04, 0.06, 0.10);
  const double rho = 700.0;
  TriangleMesh mesh = MakeBoxMesh(size);
  for (auto& v : mesh.vertices) v += Eigen::Vector3d(0.3, -0.2, 0.1);  // off the origin
  const MassProperties m = ClosedMeshMassProperties(mesh.vertices, mesh.triangles, rho);
  Primitive box;
  box.box_size = size;
  const MassProperties p = PrimitiveMassProperties(box, rho);
  EXPECT_NEAR(m.volume_m3, 0.04 * 0.06 * 0.10, 1e-15);
  EXPECT_NEAR(m.mass_kg, p.mass_kg, 1e-12);
  EXPECT_TRUE(m.center_of_mass.isApprox(Eigen::Vector3d(0.3, -0.2, 0.1), 1e-12));
  // I_xx = m (y^2 + z^2) / 12 etc.
  EXPECT_TRUE(m.inertia.isApprox(p.inertia, 1e-9)) << m.inertia << "\n" << p.inertia;
  EXPECT_NEAR(p.inertia(0, 0), p.mass_kg * (0.06 * 0.06 + 0.10 * 0.10) / 12.0, 1e-15);
}

TEST(MassPropertiesTest, FineCylinderMeshApproachesTheCylinder) {
  // An inscribed n-gon prism has area (n/2) r^2 sin(2 pi / n).
  const int n = 256;
  const double r = 0.03, L = 0.12, rho = 500.0;
  const TriangleMesh mesh = MakeCylinderMesh(r, L, n, 3);
  const MassProperties m = ClosedMeshMassProperties(mesh.vertices, mesh.triangles, rho);
  EXPECT_NEAR(m.volume_m3, 0.5 * n * r * r * std::sin(2 * M_PI / n) * L, 1e-12);
  Primitive cyl;
  cyl.type = PrimitiveType::kCylinder;
  cyl.radius_m = r;
  cyl.length_m = L;
  const MassProperties p = PrimitiveMassProperties(cyl, rho);
  EXPECT_NEAR(m.mass_kg / p.mass_kg, 1.0, 1e-3);
  EXPECT_NEAR(m.inertia(2, 2) / p.inertia(2, 2), 1.0, 2e-3);  // I_zz = m r^2 / 2
  EXPECT_NEAR(m.inertia(0, 0) / p.inertia(0, 0), 1.0, 2e-3);  // I_xx = m (3 r^2 + L^2) / 12
  EXPECT_NEAR(m.center_of_mass.norm(), 0.0, 1e-12);
}

TEST(MassPropertiesTest, InwardMeshHasNegativeVolume) {
  TriangleMesh mesh = MakeBoxMesh({0.1, 0.1, 0.1});
  for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  EXPECT_NEAR(ClosedMeshMassProperties(mesh.vertices, mesh.triangles, 1.0).volume_m3, -1e-3, 1e-15);
}

TEST(ConvexHullTest, HullOfBoxSurfacePointsIsTheBox) {
  const Eigen::Vector3d size(0.05, 0.08, 0.03);
  std::vector<Eigen::Vector3d> points = SampleMeshSurface(MakeBoxMesh(size), 2000, 3);
  for (int i = 0; i < 8; ++i) {  // add the corners: the hull is then exactly the box
    points.emplace_back((i & 1 ? 0.5 : -0.5) * size.x(), (i & 2 ? 0.5 : -0.5) * size.y(), (i & 4 ? 0.5 : -0.5) * size.z());
  }
  absl::StatusOr<ConvexHull> hull = ComputeConvexHull(points);
  ASSERT_TRUE(hull.ok()) << hull.status();
  const MassProperties m = ClosedMeshMassProperties(hull->vertices, hull->triangles, 1.0);
  EXPECT_NEAR(m.volume_m3, size.prod(), 1e-9);  // outward-oriented (positive) and exact
  ASSERT_EQ(hull->planes.size(), hull->triangles.size());
  for (std::size_t f = 0; f < hull->triangles.size(); ++f) {
    const Eigen::Vector4d& pl = hull->planes[f];
    EXPECT_NEAR(pl.head<3>().norm(), 1.0, 1e-12);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(pl.head<3>().dot(hull->vertices[hull->triangles[f][k]]), pl.w(), 1e-9);
    // Every input point is on the inner side of every face.
    for (const auto& p : points) EXPECT_LE(pl.head<3>().dot(p) - pl.w(), 1e-9);
  }
}

TEST(ConvexHullTest, CollinearPointsAreRejected) {
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(0.01 * i, 0.02 * i, 0.0);
  EXPECT_EQ(ComputeConvexHull(line).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(PrepareObjectTest, MeshBodyFrameSitsAtTheCentreOfMass) {
  // A box mesh whose vertices are offset by p in O, placed at X_CO: the body origin is X_CO p.
  TriangleMesh mesh = MakeBoxMesh({0.05, 0.05, 0.10});
  const Eigen::Vector3d p(0.01, 0.02, -0.03);
  for (auto& v : mesh.vertices) v += p;
  SimObject object = SimObject::Mesh(mesh, {0.5, 0.0, 0.2});
  object.rotation_CO = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  object.mass_kg = 0.2;
  absl::StatusOr<PreparedObject> prepared = PrepareObject(object, ObjectLimits{});
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  EXPECT_TRUE(prepared->mass.center_of_mass.isApprox(p, 1e-12));
  EXPECT_TRUE(prepared->X_CB.translation().isApprox(object.position_CO + object.rotation_CO * p, 1e-12));
  EXPECT_DOUBLE_EQ(prepared->mass.mass_kg, 0.2);
  // I_zz = m (x^2 + y^2) / 12 with the given mass.
  EXPECT_NEAR(prepared->mass.inertia(2, 2), 0.2 * (0.05 * 0.05 + 0.05 * 0.05) / 12.0, 1e-12);
  Eigen::Vector3d centroid_B = Eigen::Vector3d::Zero();
  for (const auto& v : prepared->vertices_B) centroid_B += v;
  EXPECT_NEAR((centroid_B / 8.0).norm(), 0.0, 1e-12);
  EXPECT_FALSE(prepared->mesh_was_flipped);
}

TEST(PrepareObjectTest, InwardMeshIsFlipped) {
  TriangleMesh mesh = MakeBoxMesh({0.05, 0.05, 0.05});
  for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  absl::StatusOr<PreparedObject> prepared = PrepareObject(SimObject::Mesh(mesh), ObjectLimits{});
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  EXPECT_TRUE(prepared->mesh_was_flipped);
  EXPECT_NEAR(prepared->mass.volume_m3, 0.05 * 0.05 * 0.05, 1e-15);
}

TEST(PrepareObjectTest, ConvexPiecesOfAnLShapeFollowItsCrossSection) {
  // An L-shaped cloud (a hammer-like head on a handle) along x: the single hull fills the
  // corner, the slab pieces do not, so their total volume is closer to the true volume.
  TriangleMesh handle = MakeBoxMesh({0.20, 0.02, 0.02});
  TriangleMesh head = MakeBoxMesh({0.04, 0.02, 0.10});
  std::vector<Eigen::Vector3d> points = SampleMeshSurface(handle, 4000, 1);
  for (auto p : SampleMeshSurface(head, 2000, 2)) points.push_back(p + Eigen::Vector3d(0.12, 0.0, 0.04));
  const double true_volume = 0.20 * 0.02 * 0.02 + 0.04 * 0.02 * 0.10;
  SimObject hull = SimObject::Cloud(points, CloudModel::kConvexHull);
  SimObject pieces = SimObject::Cloud(points, CloudModel::kConvexPieces);
  pieces.cloud.num_pieces = 8;
  absl::StatusOr<PreparedObject> a = PrepareObject(hull, ObjectLimits{});
  absl::StatusOr<PreparedObject> b = PrepareObject(pieces, ObjectLimits{});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->convex_pieces.size(), 1u);
  EXPECT_GE(b->convex_pieces.size(), 4u);
  EXPECT_GT(a->mass.volume_m3, 1.5 * true_volume);
  EXPECT_LT(std::abs(b->mass.volume_m3 - true_volume), 0.5 * std::abs(a->mass.volume_m3 - true_volume));
  // Each piece's origin (its vertex centroid) lies inside it: n.x_P <= d holds for x_P = 0.
  for (const ConvexPiece& piece : b->convex_pieces) {
    for (const auto& pl : piece.planes_P) EXPECT_GT(pl.w(), 0.0);
  }
}

TEST(PalmTrajectoryTest, PhasesFollowTheProtocol) {
  ShakeProtocol protocol;
  Eigen::Isometry3d X_CG = Eigen::Isometry3d::Identity();
  X_CG.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  X_CG.translation() = Eigen::Vector3d(0.1, 0.2, 0.3);
  const double d = 0.05;
  const PalmTrajectory traj(X_CG, protocol, d);
  const Eigen::Vector3d approach = X_CG.linear().col(2);
  // Start: d behind the grasp along -approach; end of approach and all of closing: at the grasp.
  EXPECT_TRUE(traj.Pose(0.0).translation().isApprox(X_CG.translation() - d * approach, 1e-12));
  EXPECT_TRUE(traj.Pose(traj.approach_end()).translation().isApprox(X_CG.translation(), 1e-12));
  EXPECT_TRUE(traj.Pose(0.5 * (traj.approach_end() + traj.close_end())).isApprox(X_CG, 1e-12));
  // Lift: halfway in time is halfway in height (s(1/2) = 1/2); the end is h above the grasp.
  const double t_mid_lift = 0.5 * (traj.close_end() + traj.lift_end());
  EXPECT_NEAR(traj.Pose(t_mid_lift).translation().z() - X_CG.translation().z(), 0.5 * protocol.lift_height_m, 1e-12);
  EXPECT_TRUE(traj.Pose(traj.lift_end()).isApprox(traj.lifted_pose(), 1e-12));
  // Shake: a quarter period after the ramp the shake offset is at its amplitude, along approach.
  const double t_peak = traj.lift_end() + protocol.shake_ramp_s + 0.25 / protocol.shake_frequency_hz;
  const Eigen::Isometry3d X_LS = traj.lifted_pose().inverse() * traj.Pose(t_peak);
  // sin(2 pi f (ramp + 1/(4 f))) with f = 2 Hz, ramp = 0.25 s: sin(pi + pi/2) = -1
  const double w = std::sin(2 * M_PI * protocol.shake_frequency_hz * (protocol.shake_ramp_s + 0.25 / protocol.shake_frequency_hz));
  EXPECT_TRUE(X_LS.translation().isApprox(w * protocol.shake_linear_amplitude_m * Eigen::Vector3d::UnitZ(), 1e-9));
  EXPECT_NEAR(Eigen::AngleAxisd(X_LS.linear()).angle(), protocol.shake_angular_amplitude_rad, 1e-9);
  // Settle: back at the lifted pose.
  EXPECT_TRUE(traj.Pose(traj.settle_end() - 1e-6).isApprox(traj.lifted_pose(), 1e-12));
  EXPECT_DOUBLE_EQ(traj.settle_end(), protocol.TotalDuration());
}

}  // namespace
}  // namespace graspd::sim
