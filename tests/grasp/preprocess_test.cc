#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/io/cloud_io.h"
#include "tests/util/analytic_clouds.h"

namespace grasp {
namespace {

using testutil::SurfaceOptions;

PointCloud Sphere(double r, const Eigen::Vector3d& centre, std::optional<Eigen::Vector3d> view, int n = 6000) {
  SurfaceOptions o;
  o.num_points = n;
  o.seed = 21;
  o.X_CO.translation() = centre;
  o.visible_from = view;
  return testutil::SampleSphere(r, o);
}

TEST(PreprocessTest, EmptyCloudIsInvalid) {
  const auto r = Preprocess(PointCloud{}, PreprocessOptions{});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("0 points"), std::string::npos) << r.status();
}

TEST(PreprocessTest, DropsNonFinitePoints) {
  PointCloud c = Sphere(0.05, {0, 0, 0.5}, std::nullopt, 2000);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  c.points[3].x() = nan;
  c.points[10].y() = inf;
  c.points[11].z() = -inf;
  PreprocessOptions o;
  o.voxel_size_m = 0.0;  // no downsampling: every finite point survives
  const auto r = Preprocess(c, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ((*r)->stats.non_finite_removed, 3u);
  EXPECT_EQ((*r)->cloud.size(), c.size() - 3);
  for (const auto& p : (*r)->cloud.points) ASSERT_TRUE(p.allFinite());

  PointCloud all_nan;
  all_nan.points.assign(5, Eigen::Vector3f::Constant(nan));
  const auto bad = Preprocess(all_nan, o);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("non-finite 5"), std::string::npos) << bad.status();
}

TEST(PreprocessTest, CropsToWorkspace) {
  const PointCloud c = Sphere(0.05, {0, 0, 0.5}, std::nullopt, 3000);
  PreprocessOptions o;
  o.voxel_size_m = 0.0;
  o.workspace.enabled = true;
  o.workspace.min = {-1, -1, 0.5};  // upper half of the sphere only
  o.workspace.max = {1, 1, 1};
  std::size_t outside = 0;
  for (const auto& p : c.points) outside += p.z() < 0.5f;
  const auto r = Preprocess(c, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ((*r)->stats.outside_workspace_removed, outside);
  EXPECT_EQ((*r)->cloud.size(), c.size() - outside);
  for (const auto& p : (*r)->cloud.points) ASSERT_GE(p.z(), 0.5f);

  o.workspace.min = {2, 2, 2};
  o.workspace.max = {3, 3, 3};
  const auto none = Preprocess(c, o);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(none.status().message().find("workspace"), std::string::npos) << none.status();
  EXPECT_NE(none.status().message().find("(2, 2, 2)"), std::string::npos) << none.status();
}

TEST(PreprocessTest, RejectsBadOptions) {
  const PointCloud c = Sphere(0.05, {0, 0, 0.5}, std::nullopt, 100);
  PreprocessOptions o;
  o.normal_neighbours = 1;
  EXPECT_EQ(Preprocess(c, o).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.workspace.enabled = true;
  o.workspace.min = {1, 0, 0};
  o.workspace.max = {0, 1, 1};
  EXPECT_EQ(Preprocess(c, o).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.voxel_size_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(Preprocess(c, o).status().code(), absl::StatusCode::kInvalidArgument);
  PointCloud mismatched = c;
  mismatched.rgb.resize(3);
  EXPECT_EQ(Preprocess(mismatched, PreprocessOptions{}).status().code(), absl::StatusCode::kInvalidArgument);
  // A far outlier makes the voxel grid too large: an error, not a silently skipped filter.
  PointCloud far = c;
  far.normals.clear();
  far.points.push_back({1e5f, 0, 0});
  const auto r = Preprocess(far, PreprocessOptions{});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("too large"), std::string::npos) << r.status();
}

TEST(PreprocessTest, VoxelGridKeepsOneCentroidPerLeaf) {
  SurfaceOptions so;
  so.num_points = 5000;
  so.seed = 5;
  so.color = std::array<std::uint8_t, 3>{10, 20, 30};
  const PointCloud c = testutil::SampleBox({0.06, 0.04, 0.1}, so);
  PreprocessOptions o;
  o.voxel_size_m = 0.01;
  const auto r = Preprocess(c, o);
  ASSERT_TRUE(r.ok()) << r.status();
  // Independent leaf assignment: floor((p - min) / leaf).
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f);
  for (const auto& p : c.points) lo = lo.cwiseMin(p);
  std::map<std::tuple<long, long, long>, std::pair<Eigen::Vector3d, int>> leaves;
  for (const auto& p : c.points) {
    const Eigen::Vector3d l = ((p - lo).cast<double>() / 0.01).array().floor();
    auto& e = leaves[{static_cast<long>(l.x()), static_cast<long>(l.y()), static_cast<long>(l.z())}];
    if (e.second == 0) e.first.setZero();
    e.first += p.cast<double>();
    ++e.second;
  }
  ASSERT_EQ((*r)->cloud.size(), leaves.size());
  EXPECT_EQ((*r)->stats.after_downsample, leaves.size());
  std::set<std::tuple<long, long, long>> seen;
  for (const auto& [key, e] : leaves) {
    const Eigen::Vector3d centroid = e.first / e.second;
    bool found = false;
    for (const auto& p : (*r)->cloud.points) found |= (p.cast<double>() - centroid).norm() < 1e-6;
    EXPECT_TRUE(found) << "missing leaf centroid " << centroid.transpose();
  }
  ASSERT_TRUE((*r)->cloud.has_rgb());
  EXPECT_EQ((*r)->cloud.rgb[0], (std::array<std::uint8_t, 3>{10, 20, 30}));
  EXPECT_DOUBLE_EQ((*r)->voxel_size_m, 0.01);
}

TEST(PreprocessTest, NormalsAreUnitAlignedWithSurfaceAndFaceTheViewpoint) {
  const Eigen::Vector3d centre(0.02, -0.01, 0.6);
  const Eigen::Vector3d view = Eigen::Vector3d::Zero();
  const PointCloud c = Sphere(0.05, centre, view, 8000);
  const auto r = Preprocess(c, PreprocessOptions{});
  ASSERT_TRUE(r.ok()) << r.status();
  const PointCloud& out = (*r)->cloud;
  ASSERT_TRUE(out.has_normals());
  int aligned = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const Eigen::Vector3d p = out.points[i].cast<double>(), n = out.normals[i].cast<double>();
    ASSERT_NEAR(n.norm(), 1.0, 1e-5);
    EXPECT_GE(n.dot(view - p), 0.0) << "normal " << i << " faces away from the viewpoint";
    aligned += n.dot((p - centre).normalized()) > 0.95;  // the outward sphere normal
  }
  EXPECT_GT(aligned, 0.9 * out.size());

  // The far side of a full sphere is seen from inside the surface: its normals flip inward.
  const auto full = Preprocess(Sphere(0.05, centre, std::nullopt), PreprocessOptions{});
  ASSERT_TRUE(full.ok());
  for (std::size_t i = 0; i < (*full)->cloud.size(); ++i) {
    const Eigen::Vector3d p = (*full)->cloud.points[i].cast<double>();
    EXPECT_GE((*full)->cloud.normals[i].cast<double>().dot(view - p), 0.0);
  }
}

TEST(PreprocessTest, InputNormalsCanBeKept) {
  const Eigen::Vector3d centre(0, 0, 0.5);
  const PointCloud c = Sphere(0.05, centre, std::nullopt, 3000);
  PreprocessOptions o;
  o.use_input_normals = true;
  const auto r = Preprocess(c, o);
  ASSERT_TRUE(r.ok());
  // Outward everywhere, including the side facing away from the viewpoint at the origin.
  for (std::size_t i = 0; i < (*r)->cloud.size(); ++i) {
    const Eigen::Vector3d p = (*r)->cloud.points[i].cast<double>();
    EXPECT_GT((*r)->cloud.normals[i].cast<double>().dot((p - centre).normalized()), 0.9);
  }
}

TEST(PreprocessTest, ObjectFrameOfLongCylinderFollowsItsAxis) {
  SurfaceOptions so;
  so.num_points = 8000;
  so.seed = 9;
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -0.5).normalized();
  so.X_CO.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
  so.X_CO.translation() = Eigen::Vector3d(0.1, -0.2, 0.7);
  const double radius = 0.02, height = 0.2;
  const PointCloud c = testutil::SampleCylinder(radius, height, true, so);
  const auto r = Preprocess(c, PreprocessOptions{});
  ASSERT_TRUE(r.ok()) << r.status();
  const ObjectFrame& f = (*r)->frame;
  EXPECT_GT(std::abs(f.axes.col(0).dot(axis)), 0.999);
  EXPECT_NEAR((f.axes.transpose() * f.axes - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9);
  EXPECT_NEAR(f.axes.determinant(), 1.0, 1e-9);
  EXPECT_TRUE(f.centroid.isApprox(so.X_CO.translation(), 2e-3)) << f.centroid.transpose();
  const double voxel = PreprocessOptions{}.voxel_size_m;
  EXPECT_NEAR(f.extents()[0], height, 2 * voxel);
  EXPECT_NEAR(f.extents()[1], 2 * radius, 2 * voxel);
  EXPECT_NEAR(f.extents()[2], 2 * radius, 2 * voxel);
  EXPECT_GE(f.eigenvalues[0], f.eigenvalues[1]);
  EXPECT_GE(f.eigenvalues[1], f.eigenvalues[2]);
  // Variance of a uniform axial distribution dominates: about h^2/12 for the wall.
  EXPECT_GT(f.eigenvalues[0], 0.5 * height * height / 12);
}

TEST(PreprocessTest, RemovesSyntheticTableUnderObject) {
  SurfaceOptions table_o;
  table_o.num_points = 20000;
  table_o.seed = 2;
  PointCloud scene = testutil::SamplePlanePatch(0.6, table_o);  // z = 0
  SurfaceOptions obj_o;
  obj_o.num_points = 3000;
  obj_o.X_CO.translation() = Eigen::Vector3d(0, 0, 0.06);  // box from z = 0.01 to 0.11
  testutil::AppendCloud(testutil::SampleBox({0.05, 0.05, 0.1}, obj_o), &scene);
  scene.viewpoint = {0.2f, 0.1f, 0.5f};
  PreprocessOptions o;
  o.remove_table_plane = true;
  o.plane_distance_threshold_m = 0.005;
  o.seed = 3;
  const auto r = Preprocess(scene, o);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE((*r)->stats.table_plane.has_value());
  const Plane& plane = *(*r)->stats.table_plane;
  EXPECT_GT(plane.normal.dot(Eigen::Vector3d::UnitZ()), 0.999);  // oriented toward the viewpoint
  EXPECT_NEAR(plane.offset, 0.0, 1e-3);
  EXPECT_GE((*r)->stats.plane_removed, 20000u);
  for (const auto& p : (*r)->cloud.points) ASSERT_GT(p.z(), 0.005f);
  EXPECT_NEAR((*r)->frame.centroid.z(), 0.06, 0.01);

  // Same seed, same plane.
  const auto again = Preprocess(scene, o);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.value()->stats.table_plane->normal, plane.normal);
  EXPECT_EQ(again.value()->cloud.size(), (*r)->cloud.size());
}

TEST(PreprocessTest, RemovesTableFromTableMugScene) {
  const auto scene = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/table_mug.pcd");
  ASSERT_TRUE(scene.ok()) << scene.status();
  PreprocessOptions o;
  o.remove_table_plane = true;
  const auto r = Preprocess(*scene, o);
  ASSERT_TRUE(r.ok()) << r.status();
  const PreprocessStats& s = (*r)->stats;
  ASSERT_TRUE(s.table_plane.has_value());
  EXPECT_GT(s.table_plane->SignedDistance(scene->viewpoint.cast<double>()), 0.0);
  // The table is most of the scene; what is left is one mug-sized object.
  EXPECT_GT(s.plane_removed, scene->size() / 2);
  std::size_t near_plane = 0;
  for (const auto& p : scene->points) near_plane += std::abs(s.table_plane->SignedDistance(p.cast<double>())) <= 0.01;
  EXPECT_GT(near_plane, scene->size() / 2);
  for (const auto& p : (*r)->cloud.points) {
    ASSERT_GT(s.table_plane->SignedDistance(p.cast<double>()), o.plane_distance_threshold_m);
  }
  const Eigen::Vector3d ext = (*r)->frame.extents();
  EXPECT_LT(ext.maxCoeff(), 0.2) << ext.transpose();
  EXPECT_GT(ext.minCoeff(), 0.03) << ext.transpose();
  EXPECT_GT((*r)->cloud.size(), 500u);
}

}  // namespace
}  // namespace grasp
