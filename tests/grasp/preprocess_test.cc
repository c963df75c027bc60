#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/cloud/table_band.h"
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

// A hammer lying on a table: a handle along x and a taller head at +x, off-centre in y (a claw),
// so that no axis is symmetric. Turned by `yaw` about the vertical through the origin.
PointCloud HammerScene(double yaw, bool with_table) {
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  SurfaceOptions handle;
  handle.num_points = 5000;
  handle.seed = 4;
  handle.X_CO = X_WS * Eigen::Translation3d(-0.01, 0.0, 0.013) *
                Eigen::AngleAxisd(M_PI / 2.0, Eigen::Vector3d::UnitY());  // cylinder axis z -> x
  PointCloud scene = testutil::SampleCylinder(0.012, 0.2, true, handle);
  SurfaceOptions head;
  head.num_points = 4000;
  head.seed = 5;
  head.X_CO = X_WS * Eigen::Translation3d(0.105, 0.015, 0.021);
  testutil::AppendCloud(testutil::SampleBox({0.03, 0.09, 0.042}, head), &scene);
  if (with_table) {
    SurfaceOptions table;
    table.num_points = 20000;
    table.seed = 6;
    table.X_CO = X_WS;
    PointCloud t = testutil::SamplePlanePatch(0.6, table);
    testutil::AppendCloud(scene, &t);
    scene = std::move(t);
  }
  scene.viewpoint = {0.0f, 0.0f, 0.6f};
  return scene;
}

// The object frame's signs follow the object, not the cloud's frame: relative_grasp_position
// reads them, and a tool turned on the table must keep its head at the same end of the major
// axis. With a table, the major axis points to the taller end (the head); without one the
// frame is still turned with the object (the third-moment rule). The old rule (largest
// component positive) flipped the major axis between yaw 0 and yaw pi.
TEST(PreprocessTest, ObjectFrameTurnsWithTheObjectAboutTheVertical) {
  for (const bool with_table : {true, false}) {
    PreprocessOptions o;
    o.remove_table_plane = with_table;
    o.plane_distance_threshold_m = 0.004;
    o.plane_weak_quantile = 0.0;
    o.voxel_size_m = 0.0;
    o.seed = 7;
    const auto ref = Preprocess(HammerScene(0.0, with_table), o);
    ASSERT_TRUE(ref.ok()) << ref.status();
    const ObjectFrame& f0 = (*ref)->frame;
    if (with_table) {
      ASSERT_TRUE((*ref)->stats.table_plane.has_value());
      EXPECT_GT(f0.axes(0, 0), 0.99) << "major toward the taller head (+x): " << f0.axes.col(0).transpose();
    }
    for (const double yaw : {1.0, 2.5, M_PI, 4.4, 6.0}) {
      const auto r = Preprocess(HammerScene(yaw, with_table), o);
      ASSERT_TRUE(r.ok()) << r.status();
      const ObjectFrame& f = (*r)->frame;
      const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      for (int j = 0; j < 3; ++j) {
        EXPECT_GT(f.axes.col(j).dot(R * f0.axes.col(j)), 0.99)
            << "table " << with_table << " yaw " << yaw << " axis " << j << ": " << f.axes.col(j).transpose()
            << " vs turned " << (R * f0.axes.col(j)).transpose();
      }
      EXPECT_LT((f.extent_min - f0.extent_min).cwiseAbs().maxCoeff(), 2e-3) << yaw;
      EXPECT_LT((f.extent_max - f0.extent_max).cwiseAbs().maxCoeff(), 2e-3) << yaw;
      EXPECT_NEAR(f.axes.determinant(), 1.0, 1e-9);
    }
  }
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

// SelectAboveTable on hand-placed points (plane z = 0, d = z): a seed, a chain of weak points
// 5.1-5.7 mm apart leading from it, an isolated weak point 5 cm away, table points below and in the band.
TEST(TableBandTest, HysteresisKeepsWeakPointsConnectedToASeed) {
  std::vector<Eigen::Vector3f> p = {
      {0.0f, 0.0f, 0.011f},     // 0 seed
      {0.004f, 0.0f, 0.007f},   // 1 weak, 5.66 mm from the seed
      {0.009f, 0.0f, 0.006f},   // 2 weak, 5.10 mm from 1
      {0.014f, 0.0f, 0.005f},   // 3 weak, 5.10 mm from 2
      {0.060f, 0.0f, 0.006f},   // 4 weak, isolated
      {0.020f, 0.0f, 0.0015f},  // 5 below the weak threshold: table
      {0.0f, 0.03f, -0.002f},   // 6..8 below the plane: the table's noise
      {0.0f, 0.04f, -0.003f},
      {0.0f, 0.05f, -0.001f},
  };
  std::vector<double> d;
  for (const auto& q : p) d.push_back(q.z());
  TableBandOptions o;  // threshold 10 mm, radius 6 mm
  const TableBand fixed = SelectAboveTable(p, d, o);
  EXPECT_EQ(fixed.keep, (std::vector<char>{1, 0, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_DOUBLE_EQ(fixed.weak_threshold_m, 0.01);
  o.weak_quantile = 0.4;  // index floor(0.4 * 2) = 0 of the sorted {-3, -2, -1} mm -> w = 3 mm
  const TableBand h = SelectAboveTable(p, d, o);
  EXPECT_NEAR(h.weak_threshold_m, 0.003, 1e-9);
  EXPECT_EQ(h.keep, (std::vector<char>{1, 1, 1, 1, 0, 0, 0, 0, 0}));
  EXPECT_EQ(h.grown, 3u);
  EXPECT_EQ(h.weak_dropped, 1u);
  // A step shorter than the seed's 5.66 mm to its nearest weak point: nothing grows.
  o.grow_radius_m = 0.0055;
  const TableBand short_step = SelectAboveTable(p, d, o);
  EXPECT_EQ(short_step.keep, (std::vector<char>{1, 0, 0, 0, 0, 0, 0, 0, 0}));
}

TEST(TableBandTest, QuantileRangeIsHalfOpenAndNamesTheField) {
  EXPECT_TRUE(ValidatePlaneWeakQuantile(0.0, "q").ok());
  EXPECT_TRUE(ValidatePlaneWeakQuantile(kDefaultPlaneWeakQuantile, "q").ok());
  EXPECT_TRUE(ValidatePlaneWeakQuantile(0.4999, "q").ok());
  for (double bad : {0.5, -1e-9, std::nan(""), std::numeric_limits<double>::infinity()}) {
    const absl::Status s = ValidatePlaneWeakQuantile(bad, "defaults.plane_weak_quantile");
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_EQ(std::string(s.message()), absl::StrCat("defaults.plane_weak_quantile must be in [0, 0.5), got ", bad));
  }
}

// A flat object (a 60 x 20 x 10 mm box, like the procedural pens and knives) on a table with 1 mm
// depth noise: the fixed 10 mm band keeps only its top; the hysteresis band (quantile 0.001) keeps
// its sides too and still removes the table.
TEST(PreprocessTest, HysteresisBandKeepsAFlatObjectOnANoisyTable) {
  SurfaceOptions table_o;
  table_o.num_points = 20000;
  table_o.seed = 4;
  table_o.noise_stddev_m = 0.001;
  PointCloud scene = testutil::SamplePlanePatch(0.5, table_o);  // z = 0 +- 1 mm
  SurfaceOptions obj_o;
  obj_o.num_points = 2000;
  obj_o.seed = 5;
  obj_o.noise_stddev_m = 0.001;
  obj_o.X_CO.translation() = Eigen::Vector3d(0, 0, 0.005);  // z from 0 to 0.010
  const PointCloud box = testutil::SampleBox({0.06, 0.02, 0.010}, obj_o);
  std::size_t box_above_5mm = 0;
  for (const auto& p : box.points) box_above_5mm += p.z() > 0.005f;
  testutil::AppendCloud(box, &scene);
  scene.viewpoint = {0.3f, 0.1f, 0.5f};
  PreprocessOptions fixed;
  fixed.remove_table_plane = true;
  fixed.plane_weak_quantile = 0.0;
  fixed.voxel_size_m = 0.0;
  fixed.seed = 3;
  PreprocessOptions hyst = fixed;
  hyst.plane_weak_quantile = 0.001;
  const auto f = Preprocess(scene, fixed);
  const auto h = Preprocess(scene, hyst);
  ASSERT_TRUE(f.ok()) << f.status();
  ASSERT_TRUE(h.ok()) << h.status();
  const PreprocessStats& s = (*h)->stats;
  // The deepest 0.1 % of the table's points below its plane: about 3 sd.
  EXPECT_GT(s.plane_weak_threshold_m, 0.0025);
  EXPECT_LT(s.plane_weak_threshold_m, 0.0040);
  EXPECT_GT(s.plane_band_grown, 0u);
  std::size_t from_table = 0;
  for (const auto& p : (*h)->cloud.points) from_table += std::abs(p.x()) > 0.035 || std::abs(p.y()) > 0.015;
  EXPECT_LE(from_table, 5u);
  EXPECT_GE((*h)->cloud.size(), box_above_5mm * 9 / 10);
  EXPECT_LT(static_cast<double>((*f)->cloud.size()), 0.6 * static_cast<double>((*h)->cloud.size()))
      << (*f)->cloud.size() << " vs " << (*h)->cloud.size();
  for (const auto& p : (*f)->cloud.points) ASSERT_GT(p.z(), 0.009f);
  EXPECT_EQ((*f)->stats.plane_weak_threshold_m, fixed.plane_distance_threshold_m);
  EXPECT_EQ((*f)->stats.plane_band_grown, 0u);
  // Same seed, same result.
  const auto again = Preprocess(scene, hyst);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ((*again)->cloud.points, (*h)->cloud.points);

  PreprocessOptions bad = hyst;
  bad.plane_weak_quantile = 0.6;
  const auto e = Preprocess(scene, bad);
  EXPECT_EQ(e.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(e.status().message().find("plane_weak_quantile"), std::string::npos) << e.status();
  bad = hyst;
  bad.plane_grow_radius_m = 0.0;
  EXPECT_NE(Preprocess(scene, bad).status().message().find("plane_grow_radius_m"), std::string::npos);
}

// The hysteresis band on the real table_mug.pcd: the table stays removed (one mug-sized object,
// as with the fixed band) and every kept point lies above the weak threshold.
TEST(PreprocessTest, HysteresisBandStillRemovesTheRealTable) {
  const auto scene = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/table_mug.pcd");
  ASSERT_TRUE(scene.ok()) << scene.status();
  PreprocessOptions o;
  o.remove_table_plane = true;
  o.plane_weak_quantile = 0.0;
  PreprocessOptions h = o;
  h.plane_weak_quantile = 0.001;
  EXPECT_EQ(PreprocessOptions{}.plane_weak_quantile, h.plane_weak_quantile);  // the default
  const auto fixed = Preprocess(*scene, o);
  const auto r = Preprocess(*scene, h);
  ASSERT_TRUE(fixed.ok() && r.ok());
  const PreprocessStats& s = (*r)->stats;
  EXPECT_LT(s.plane_weak_threshold_m, o.plane_distance_threshold_m);
  EXPECT_GT(s.plane_band_grown, 0u);
  for (const auto& p : (*r)->cloud.points) {
    ASSERT_GT(s.table_plane->SignedDistance(p.cast<double>()), s.plane_weak_threshold_m);
  }
  const Eigen::Vector3d ext = (*r)->frame.extents();
  EXPECT_LT(ext.maxCoeff(), 0.2) << ext.transpose() << " weak " << s.plane_weak_threshold_m << " grown "
                                 << s.plane_band_grown;
  EXPECT_GE((*r)->cloud.size(), (*fixed)->cloud.size());
}

// The fixed band (plane_weak_quantile = 0): every kept point lies above the inlier distance.
TEST(PreprocessTest, RemovesTableFromTableMugScene) {
  const auto scene = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/table_mug.pcd");
  ASSERT_TRUE(scene.ok()) << scene.status();
  PreprocessOptions o;
  o.remove_table_plane = true;
  o.plane_weak_quantile = 0.0;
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
