// Virtual depth camera (sim/camera/): geometry of the rays, noise statistics, visibility,
// determinism, table rendering.
#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "sim/camera/depth_camera.h"
#include "sim/mesh_primitives.h"
#include "sim/objects/procedural_objects.h"

namespace graspd::sim {
namespace {

Eigen::Vector3d ToWorld(const RenderedCloud& r, std::size_t i) {
  const Eigen::Vector3d p = r.cloud.points[i].cast<double>();
  return r.frame == CloudFrame::kWorld ? p : Eigen::Vector3d(r.camera.X_WC() * p);
}

double DistanceToTriangle(const LabelledMesh& m, int tri, const Eigen::Vector3d& p_W) {
  const auto& t = m.mesh.triangles[tri];
  const auto& v = m.mesh.vertices;
  return (ClosestPointOnTriangle(p_W, v[t[0]], v[t[1]], v[t[2]]) - p_W).norm();
}

LabelledMesh BoxObject(const Eigen::Vector3d& size) {
  LabelledMesh m;
  m.object_class = ObjectClass::kUnknown;
  m.mesh = MakeBoxMesh(size);
  for (auto& v : m.mesh.vertices) v.z() += 0.5 * size.z();  // resting on z = 0
  m.labels.assign(m.mesh.triangles.size(), PartLabel::kBody);
  m.part_rgb[0] = {10, 200, 30};
  return m;
}

TEST(DepthCameraTest, LookAtFollowsTheOpticalConvention) {
  // Camera on -y looking at the origin, z up: world +x is image right, world +z is image up.
  const CameraPose pose = CameraPose::LookAt({0, -1, 0}, {0, 0, 0});
  const Eigen::Isometry3d X_CW = pose.X_WC().inverse();
  EXPECT_GT((X_CW * Eigen::Vector3d(0.1, 0, 0)).x(), 0.0);
  EXPECT_LT((X_CW * Eigen::Vector3d(0, 0, 0.1)).y(), 0.0);
  EXPECT_NEAR((X_CW * Eigen::Vector3d::Zero()).z(), 1.0, 1e-12);
  EXPECT_NEAR(pose.R_WC.determinant(), 1.0, 1e-12);
  const CameraPose down = CameraPose::LookAt({0, 0, 1}, {0, 0, 0});  // forward parallel to up
  EXPECT_TRUE(down.R_WC.allFinite());
  EXPECT_NEAR((down.R_WC.transpose() * down.R_WC - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
}

TEST(DepthCameraTest, TopDownViewOfABoxMatchesThePinholeModel) {
  const double a = 0.1, h = 0.05, eye_z = 0.6;
  const LabelledMesh box = BoxObject({a, a, h});
  const CameraPose pose = CameraPose::LookAt({0, 0, eye_z}, {0, 0, 0}, Eigen::Vector3d::UnitY());
  const CameraIntrinsics k;  // 320 x 240, f 262.5
  RenderOptions o;
  o.render_table = false;
  auto r = RenderDepthCloud(box, pose, k, o);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->cloud.size(), static_cast<std::size_t>(k.width * k.height));
  // Depth of the top face: D = eye_z - h; it spans f a / D pixels per side.
  const double D = eye_z - h, side_px = k.fx * a / D;
  for (std::size_t i = 0; i < r->cloud.size(); ++i) {
    if (r->labels[i] == PartLabel::kNone) continue;
    EXPECT_NEAR(r->cloud.points[i].z(), D, 1e-6);
  }
  EXPECT_NEAR(static_cast<double>(r->num_object_points), side_px * side_px, 4 * side_px + 4);
  EXPECT_EQ(r->num_table_points, 0u);
  const std::size_t centre = static_cast<std::size_t>(119) * k.width + 159;
  EXPECT_EQ(r->labels[centre], PartLabel::kBody);
  EXPECT_EQ(r->cloud.rgb[centre], (Rgb{10, 200, 30}));
}

TEST(DepthCameraTest, NoiseFreePointsLieOnTheFrontFacingSurface) {
  for (ObjectClass c : {ObjectClass::kMug, ObjectClass::kKnife, ObjectClass::kBottle}) {
    SCOPED_TRACE(std::string(ObjectClassName(c)));
    const LabelledMesh m = *RandomObject(c, 4);
    ViewSphere sphere;
    sphere.target_W = MeshBounds(m.mesh).center();
    for (std::uint64_t view = 0; view < 3; ++view) {
      const CameraPose pose = RandomViewpoint(sphere, view);
      RenderOptions o;
      o.with_normals = true;
      auto r = RenderDepthCloud(m, pose, CameraIntrinsics{}, o);
      ASSERT_TRUE(r.ok());
      EXPECT_GT(r->num_object_points, 200u);
      EXPECT_GT(r->num_table_points, 1000u);
      for (std::size_t i = 0; i < r->cloud.size(); ++i) {
        const bool finite = r->cloud.points[i].allFinite();
        ASSERT_EQ(finite, r->labels[i] != PartLabel::kNone);
        if (!finite) continue;
        const Eigen::Vector3d p_W = ToWorld(*r, i);
        if (r->labels[i] == PartLabel::kTable) {
          ASSERT_NEAR(p_W.z(), 0.0, 1e-6);
          continue;
        }
        const int tri = r->triangle[i];
        ASSERT_GE(tri, 0);
        ASSERT_EQ(r->labels[i], m.labels[tri]);
        ASSERT_LT(DistanceToTriangle(m, tri, p_W), 1e-6);
        // Front-facing: the outward face normal points back toward the camera.
        const auto& t = m.mesh.triangles[tri];
        const Eigen::Vector3d n = (m.mesh.vertices[t[1]] - m.mesh.vertices[t[0]])
                                      .cross(m.mesh.vertices[t[2]] - m.mesh.vertices[t[0]]);
        ASSERT_LT(n.dot(p_W - pose.p_WC), 0.0);
        ASSERT_LT(r->cloud.normals[i].cast<double>().dot(r->cloud.points[i].cast<double>()), 0.0);  // camera frame
        ASSERT_EQ(r->cloud.rgb[i], m.ColorOf(m.labels[tri]));
      }
    }
  }
}

TEST(DepthCameraTest, AxialNoiseHasTheHalfNormalMean) {
  const LabelledMesh m = *RandomObject(ObjectClass::kBottle, 2);
  const CameraPose pose = CameraPose::LookAt({0.35, -0.2, 0.3}, MeshBounds(m.mesh).center());
  RenderOptions clean;
  RenderOptions noisy = clean;
  const double sigma = 0.002;
  noisy.depth_noise_stddev_m = sigma;
  noisy.seed = 17;
  auto a = RenderDepthCloud(m, pose, CameraIntrinsics{}, clean);
  auto b = RenderDepthCloud(m, pose, CameraIntrinsics{}, noisy);
  ASSERT_TRUE(a.ok() && b.ok());
  double sum_dz = 0.0, sum_dist = 0.0, sum_ray = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < a->cloud.size(); ++i) {
    ASSERT_EQ(a->labels[i], b->labels[i]);  // noise never moves a point off its pixel
    if (a->labels[i] == PartLabel::kNone) continue;
    const Eigen::Vector3d pa = a->cloud.points[i].cast<double>(), pb = b->cloud.points[i].cast<double>();
    ASSERT_LT(pa.normalized().cross(pb.normalized()).norm(), 1e-6);  // same ray
    sum_dz += std::abs(pb.z() - pa.z());
    sum_ray += (pb - pa).norm();
    if (a->labels[i] != PartLabel::kTable) {
      sum_dist += DistanceToTriangle(m, a->triangle[i], b->camera.X_WC() * pb);
    }
    ++n;
  }
  ASSERT_GT(n, 20000);
  // |N(0, s^2)| has mean s sqrt(2 / pi) and sd s sqrt(1 - 2 / pi): 3 % is > 10 standard errors.
  const double half_normal = sigma * std::sqrt(2.0 / M_PI);
  EXPECT_NEAR(sum_dz / n, half_normal, 0.03 * half_normal);
  EXPECT_GE(sum_ray / n, sum_dz / n);  // displacement along the ray is |dz| |d_C| >= |dz|
  // Distance to the surface is the displacement projected on the normal: no larger on average.
  EXPECT_GT(sum_dist / n, 0.0);
  EXPECT_LT(sum_dist / n, 1.03 * sum_ray / n);
}

TEST(DepthCameraTest, SameSeedSameCloudOtherSeedOtherNoise) {
  const LabelledMesh m = *RandomObject(ObjectClass::kHammer, 8);
  const CameraPose pose = RandomViewpoint(ViewSphere{}, 3);
  RenderOptions o;
  o.depth_noise_stddev_m = 0.003;
  o.seed = 99;
  o.shade = true;
  auto a = RenderDepthCloud(m, pose, CameraIntrinsics::KinectLike(160, 120), o);
  auto b = RenderDepthCloud(m, pose, CameraIntrinsics::KinectLike(160, 120), o);
  o.seed = 100;
  auto c = RenderDepthCloud(m, pose, CameraIntrinsics::KinectLike(160, 120), o);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  ASSERT_EQ(a->cloud.size(), 160u * 120u);
  int differ = 0;
  for (std::size_t i = 0; i < a->cloud.size(); ++i) {
    if (!a->cloud.points[i].allFinite()) {
      EXPECT_FALSE(b->cloud.points[i].allFinite());
      continue;
    }
    ASSERT_EQ(a->cloud.points[i], b->cloud.points[i]);
    ASSERT_EQ(a->cloud.rgb[i], b->cloud.rgb[i]);
    differ += a->cloud.points[i] != c->cloud.points[i];
  }
  EXPECT_GT(differ, 1000);
  EXPECT_EQ(RandomViewpoint(ViewSphere{}, 3).p_WC, pose.p_WC);
}

TEST(DepthCameraTest, WorldFrameEqualsTransformedCameraFrameAndDenseCloudKeepsLabels) {
  const LabelledMesh m = *RandomObject(ObjectClass::kMug, 6);
  const CameraPose pose = RandomViewpoint(ViewSphere{}, 12);
  RenderOptions cam, world;
  world.frame = CloudFrame::kWorld;
  auto a = RenderDepthCloud(m, pose, CameraIntrinsics{}, cam);
  auto b = RenderDepthCloud(m, pose, CameraIntrinsics{}, world);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->cloud.viewpoint, Eigen::Vector3f::Zero());
  EXPECT_LT((b->cloud.viewpoint.cast<double>() - pose.p_WC).norm(), 1e-6);
  for (std::size_t i = 0; i < a->cloud.size(); ++i) {
    if (a->labels[i] == PartLabel::kNone) continue;
    ASSERT_LT((pose.X_WC() * a->cloud.points[i].cast<double>() - b->cloud.points[i].cast<double>()).norm(), 1e-6);
  }
  std::vector<PartLabel> labels;
  const grasp::PointCloud dense = DenseCloud(*a, /*drop_table=*/true, &labels);
  EXPECT_EQ(dense.size(), a->num_object_points);
  ASSERT_EQ(labels.size(), dense.size());
  EXPECT_TRUE(dense.has_rgb());
  for (PartLabel l : labels) EXPECT_TRUE(l != PartLabel::kTable && l != PartLabel::kNone);
  EXPECT_EQ(DenseCloud(*a).size(), a->num_object_points + a->num_table_points);
}

TEST(DepthCameraTest, ViewpointsSeeTheirSideOfTheMug) {
  MugParams p;
  const LabelledMesh mug = MakeMug(p);  // handle at +x
  auto renderer = MeshRenderer::Create(mug);
  ASSERT_TRUE(renderer.ok());
  auto count = [&](const CameraPose& pose, PartLabel l) {
    auto r = renderer->Render(pose, CameraIntrinsics{}, RenderOptions{});
    EXPECT_TRUE(r.ok());
    return std::count(r->labels.begin(), r->labels.end(), l);
  };
  const Eigen::Vector3d centre(0, 0, 0.05);
  EXPECT_GT(count(CameraPose::LookAt({0.5, 0, 0.15}, centre), PartLabel::kHandle), 50);
  EXPECT_EQ(count(CameraPose::LookAt({-0.5, 0, 0.05}, centre), PartLabel::kHandle), 0);  // behind the body
  EXPECT_GT(count(CameraPose::LookAt({0.05, 0.05, 0.6}, centre), PartLabel::kOpening), 50);  // from above
  EXPECT_EQ(count(CameraPose::LookAt({-0.5, 0.0, 0.01}, centre), PartLabel::kOpening), 0);  // rim hidden below
}

TEST(DepthCameraTest, TableIsOptionalAndViewSphereStaysAboveIt) {
  const LabelledMesh m = *RandomObject(ObjectClass::kKnife, 1);
  ViewSphere sphere;
  for (std::uint64_t s = 0; s < 20; ++s) {
    const CameraPose pose = RandomViewpoint(sphere, s);
    const double d = (pose.p_WC - sphere.target_W).norm();
    EXPECT_GE(d, sphere.min_distance_m - 1e-9);
    EXPECT_LE(d, sphere.max_distance_m + 1e-9);
    EXPECT_GE(pose.p_WC.z(), d * std::sin(sphere.min_elevation_rad) - 1e-9);
    EXPECT_LT((pose.R_WC.col(2) - (sphere.target_W - pose.p_WC).normalized()).norm(), 1e-9);
  }
  RenderOptions no_table;
  no_table.render_table = false;
  auto r = RenderDepthCloud(m, RandomViewpoint(sphere, 0), CameraIntrinsics{}, no_table);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->num_table_points, 0u);
  EXPECT_GT(r->num_object_points, 100u);
}

TEST(DepthCameraTest, RejectsBadInput) {
  const LabelledMesh m = *RandomObject(ObjectClass::kGlass, 1);
  const CameraPose pose = RandomViewpoint(ViewSphere{}, 0);
  CameraIntrinsics k;
  k.width = 0;
  EXPECT_EQ(RenderDepthCloud(m, pose, k, {}).status().code(), absl::StatusCode::kInvalidArgument);
  k = CameraIntrinsics{};
  k.fx = -1;
  EXPECT_FALSE(RenderDepthCloud(m, pose, k, {}).ok());
  RenderOptions o;
  o.depth_noise_stddev_m = -0.1;
  EXPECT_FALSE(RenderDepthCloud(m, pose, CameraIntrinsics{}, o).ok());
  CameraPose skew = pose;
  skew.R_WC(0, 0) += 0.1;
  EXPECT_FALSE(RenderDepthCloud(m, skew, CameraIntrinsics{}, {}).ok());
  EXPECT_FALSE(MeshRenderer::Create(LabelledMesh{}).ok());
}

}  // namespace
}  // namespace graspd::sim
