// Features of paper 002 §2.2 on clouds with known answers (tests/util/analytic_clouds.h) and on
// the real krylon.pcd.

#include "grasp/features/feature_extractor.h"

#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/features/colour.h"
#include "grasp/features/codebook_shapes.h"
#include "grasp/features/feature_layout.h"
#include "grasp/features/fpfh.h"
#include "grasp/features/object_cells.h"
#include "grasp/features/openings.h"
#include "grasp/features/shape_primitives.h"
#include "grasp/io/cloud_io.h"
#include "tests/util/analytic_clouds.h"

namespace grasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::unique_ptr<PreparedCloud> Prepare(const PointCloud& cloud, double voxel = 0.003) {
  PreprocessOptions options;
  options.voxel_size_m = voxel;
  options.use_input_normals = cloud.has_normals();  // analytic clouds carry exact outward normals
  auto prepared = Preprocess(cloud, options);
  EXPECT_TRUE(prepared.ok()) << prepared.status();
  return prepared.ok() ? std::move(*prepared) : nullptr;
}

/// R_CG with columns (closing, approach x closing, approach).
Grasp MakeGrasp(const Eigen::Vector3d& position, const Eigen::Vector3d& closing, const Eigen::Vector3d& approach,
                double width) {
  Grasp g;
  g.position = position;
  g.rotation.col(0) = closing.normalized();
  g.rotation.col(2) = approach.normalized();
  g.rotation.col(1) = g.rotation.col(2).cross(g.rotation.col(0));
  g.width_m = width;
  return g;
}

const FeatureGroup& Group(const std::string& name) {
  for (const auto& g : FeatureGroups())
    if (g.name == name) return g;
  ADD_FAILURE() << "no group " << name;
  static FeatureGroup none;
  return none;
}

double GroupSum(const Eigen::MatrixXd& F, int row, const std::string& name) {
  const FeatureGroup& g = Group(name);
  return F.row(row).segment(g.offset, g.size).sum();
}

Eigen::MatrixXd Features(const PreparedCloud& cloud, const std::vector<Grasp>& grasps) {
  auto F = ComputeFeatures(cloud, grasps, GripperSpec{}, FeatureOptions{});
  EXPECT_TRUE(F.ok()) << F.status();
  return F.ok() ? *F : Eigen::MatrixXd();
}

testutil::SurfaceOptions Dense(int n, std::uint64_t seed = 1) {
  testutil::SurfaceOptions o;
  o.num_points = n;
  o.seed = seed;
  return o;
}

TEST(FeatureLayoutTest, NamesAndGroupsAreContiguousAndComplete) {
  const auto& names = FeatureNames();
  const auto& groups = FeatureGroups();
  EXPECT_EQ(names.size(), static_cast<std::size_t>(layout::kNumFeatures));
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), names.size()) << "names must be unique";
  int offset = 0;
  for (const auto& g : groups) {
    EXPECT_EQ(g.offset, offset) << g.name;
    offset += g.size;
    for (int c = g.offset; c < g.offset + g.size; ++c) EXPECT_EQ(names[c].rfind(g.name + "/", 0), 0u) << names[c];
  }
  EXPECT_EQ(offset, layout::kNumFeatures);
  const std::map<std::string, std::pair<int, bool>> expected = {
      {"shape_primitives", {3, false}},   {"elongatedness", {2, false}},     {"relative_free_volume", {1, false}},
      {"relative_grasp_position", {3, false}}, {"openings", {3, false}},   {"fpfh_bow", {30, true}},
      {"intensity_hist", {11, true}},     {"gradient1_hist", {11, true}},    {"gradient2_hist", {11, true}},
      {"gradient3_hist", {11, true}},     {"colour_cnh", {15, true}},        {"colour_uniformity", {3, false}}};
  ASSERT_EQ(groups.size(), expected.size());
  for (const auto& g : groups) {
    ASSERT_TRUE(expected.count(g.name)) << g.name;
    EXPECT_EQ(g.size, expected.at(g.name).first) << g.name;
    EXPECT_EQ(g.is_histogram, expected.at(g.name).second) << g.name;
  }
}

TEST(FeaturesTest, ElongatednessOfLongCylinderIsDiameterOverLength) {
  const double r = 0.02, h = 0.20;
  auto cloud = Prepare(testutil::SampleCylinder(r, h, /*caps=*/true, Dense(12000)));
  ASSERT_TRUE(cloud);
  const Eigen::MatrixXd F = Features(*cloud, {MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.06)});
  ASSERT_EQ(F.rows(), 1);
  // Extents (h, 2r, 2r): both ratios 2r/h, within a voxel of the extents.
  const double expected = 2 * r / h;
  EXPECT_NEAR(F(0, layout::kElongatedness + 0), expected, 0.003 / h + 0.01);
  EXPECT_NEAR(F(0, layout::kElongatedness + 1), expected, 0.003 / h + 0.01);
}

TEST(FeaturesTest, ShapeScoresRankTheTrueShapeHighest) {
  struct Case {
    const char* name;
    PointCloud cloud;
    int best;  // 0 sphere, 1 cylinder, 2 cuboid
  };
  std::vector<Case> cases;
  cases.push_back({"sphere", testutil::SampleSphere(0.04, Dense(6000)), 0});
  cases.push_back({"cylinder", testutil::SampleCylinder(0.03, 0.16, true, Dense(8000)), 1});
  cases.push_back({"box", testutil::SampleBox({0.05, 0.08, 0.15}, Dense(8000)), 2});
  // Single views (back faces culled) of the same solids, with 0.5 mm noise.
  testutil::SurfaceOptions view = Dense(8000, 3);
  view.visible_from = Eigen::Vector3d(0.3, 0.2, 0.4);
  view.noise_stddev_m = 0.0005;
  cases.push_back({"sphere view", testutil::SampleSphere(0.04, view), 0});
  cases.push_back({"cylinder view", testutil::SampleCylinder(0.03, 0.16, true, view), 1});
  cases.push_back({"box view", testutil::SampleBox({0.05, 0.08, 0.15}, view), 2});
  for (const auto& c : cases) {
    auto cloud = Prepare(c.cloud);
    ASSERT_TRUE(cloud) << c.name;
    const Eigen::MatrixXd F = Features(*cloud, {MakeGrasp(cloud->frame.centroid, {1, 0, 0}, {0, 0, 1}, 0.05)});
    const Eigen::Vector3d scores = F.row(0).segment<3>(layout::kShapePrimitives).transpose();
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(scores[k], 0.0) << c.name;
      EXPECT_LE(scores[k], 1.0) << c.name;
      if (k != c.best) {
        EXPECT_GT(scores[c.best], scores[k]) << c.name << ": scores " << scores.transpose();
      }
    }
  }
}

TEST(FeaturesTest, OpeningFoundOnCupWithNormalOutOfTheCup) {
  testutil::CupShape shape;  // r 4 cm, h 10 cm, standing on z = -h/2, opening toward +z
  for (bool handle : {false, true}) {
    shape.handle = handle;
    auto cloud = Prepare(testutil::SampleCup(shape, Dense(12000)));
    ASSERT_TRUE(cloud);
    const ObjectCells cells = BuildObjectCells(*cloud);
    const Opening opening = DetectOpening(cells, cloud->frame, /*seed=*/0);
    ASSERT_TRUE(opening.present) << "handle " << handle << " inliers " << opening.inliers << " sectors "
                                 << opening.sectors_covered << " r " << opening.radius_m;
    EXPECT_GT(opening.normal.dot(Eigen::Vector3d::UnitZ()), std::cos(10 * kPi / 180));
    EXPECT_NEAR(opening.center.z(), 0.5 * shape.height, 0.01);
    EXPECT_NEAR(opening.center.head<2>().norm(), 0.0, 0.01);
    EXPECT_GT(opening.radius_m, shape.outer_radius - shape.wall_thickness - 0.006);
    EXPECT_LT(opening.radius_m, shape.outer_radius + 0.006);

    // Features: a grasp above the opening sees it at angle ~0 and positive distance; one on the
    // side of the cup, below the rim, at an obtuse angle and a negative distance.
    const Grasp above = MakeGrasp({0, 0, 0.5 * shape.height + 0.03}, {1, 0, 0}, {0, 0, -1}, 0.06);
    const Grasp side = MakeGrasp({shape.outer_radius, 0, -0.02}, {0, 1, 0}, {-1, 0, 0}, 0.06);
    const Eigen::MatrixXd F = Features(*cloud, {above, side});
    EXPECT_EQ(F(0, layout::kOpenings + 0), 1.0);
    EXPECT_LT(F(0, layout::kOpenings + 1), 0.2);
    EXPECT_NEAR(F(0, layout::kOpenings + 2), 0.03 / cloud->frame.extents().maxCoeff(), 0.05);
    EXPECT_GT(F(1, layout::kOpenings + 1), 0.5 * kPi);
    EXPECT_LT(F(1, layout::kOpenings + 2), 0.0);
  }
}

TEST(FeaturesTest, OpeningFollowsARotatedCup) {
  testutil::CupShape shape;
  testutil::SurfaceOptions o = Dense(12000, 5);
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 0, 1).normalized();
  o.X_CO = Eigen::Translation3d(0.1, -0.05, 0.6) * Eigen::AngleAxisd(kPi / 4, Eigen::Vector3d::UnitY());
  auto cloud = Prepare(testutil::SampleCup(shape, o));
  ASSERT_TRUE(cloud);
  const Opening opening = DetectOpening(BuildObjectCells(*cloud), cloud->frame, 0);
  ASSERT_TRUE(opening.present);
  EXPECT_GT(opening.normal.dot(axis), std::cos(10 * kPi / 180)) << opening.normal.transpose();
}

TEST(FeaturesTest, OpeningOfTheRealMugFacesAwayFromTheTable) {
  auto pc = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/table_mug.pcd");
  ASSERT_TRUE(pc.ok()) << pc.status();
  PreprocessOptions options;
  options.remove_table_plane = true;
  auto cloud = Preprocess(*pc, options);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  ASSERT_TRUE((*cloud)->stats.table_plane.has_value());
  const Opening opening = DetectOpening(BuildObjectCells(**cloud), (*cloud)->frame, 0);
  ASSERT_TRUE(opening.present) << "inliers " << opening.inliers << " sectors " << opening.sectors_covered;
  // The table normal points to the free side (toward the camera, up): the mug opens upward.
  const Eigen::Vector3d up = (*cloud)->stats.table_plane->normal;
  EXPECT_GT(opening.normal.dot(up), std::cos(30 * kPi / 180)) << opening.normal.transpose() << " vs " << up.transpose();
  // A mug's rim: a few centimetres in radius, above the table.
  EXPECT_GT(opening.radius_m, 0.025);
  EXPECT_LT(opening.radius_m, 0.06);
  EXPECT_GT((*cloud)->stats.table_plane->SignedDistance(opening.center), 0.05);
}

TEST(FeaturesTest, NoOpeningOnClosedSolids) {
  const std::vector<std::pair<const char*, PointCloud>> solids = {
      {"box", testutil::SampleBox({0.06, 0.08, 0.12}, Dense(8000))},
      {"closed cylinder", testutil::SampleCylinder(0.035, 0.12, true, Dense(8000))},
      {"sphere", testutil::SampleSphere(0.05, Dense(8000))}};
  for (const auto& [name, pc] : solids) {
    auto cloud = Prepare(pc);
    ASSERT_TRUE(cloud);
    const Eigen::MatrixXd F = Features(*cloud, {MakeGrasp(cloud->frame.centroid, {1, 0, 0}, {0, 0, 1}, 0.08)});
    EXPECT_EQ(F(0, layout::kOpenings + 0), 0.0) << name;
    EXPECT_DOUBLE_EQ(F(0, layout::kOpenings + 1), 0.5 * kPi) << name << ": neutral angle";
    EXPECT_EQ(F(0, layout::kOpenings + 2), 0.0) << name;
  }
}

TEST(FeaturesTest, OneColourCloudPutsAllColourMassInOneBinWithZeroEntropy) {
  testutil::SurfaceOptions o = Dense(8000);
  o.color = std::array<std::uint8_t, 3>{200, 30, 30};  // the chart's red
  auto cloud = Prepare(testutil::SampleBox({0.05, 0.08, 0.15}, o));
  ASSERT_TRUE(cloud);
  const std::vector<Grasp> grasps = {MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.07),
                                     MakeGrasp({0, 0, 0.07}, {0, 1, 0}, {1, 0, 0}, 0.085)};
  const Eigen::MatrixXd F = Features(*cloud, grasps);
  int red = -1;
  for (int k = 0; k < kNumChartColours; ++k)
    if (ColourChart()[k].name == "red") red = k;
  ASSERT_GE(red, 0);
  for (int g = 0; g < 2; ++g) {
    EXPECT_NEAR(F(g, layout::kColourCnh + red), 1.0, 1e-12);
    EXPECT_NEAR(GroupSum(F, g, "colour_cnh"), 1.0, 1e-12);
    // Uniformity of h = e_k: entropy 0, mean 1/15, variance (1/15)((14/15)^2 + 14/225) = 14/225.
    EXPECT_NEAR(F(g, layout::kColourUniformity + 0), 0.0, 1e-12);
    EXPECT_NEAR(F(g, layout::kColourUniformity + 1), 1.0 / 15, 1e-12);
    EXPECT_NEAR(F(g, layout::kColourUniformity + 2), 14.0 / 225, 1e-12);
    // One intensity: all intensity mass in bin floor(11 * (0.299*200 + 0.587*30 + 0.114*30)/255).
    const int bin = static_cast<int>(11 * (0.299 * 200 + 0.587 * 30 + 0.114 * 30) / 255);
    EXPECT_NEAR(F(g, layout::kIntensityHist + bin), 1.0, 1e-12);
    // A uniformly coloured object has no image gradients away from its silhouette: most mass
    // in the lowest gradient bin.
    EXPECT_GT(F(g, layout::kGradient1Hist), 0.5);
  }
}

TEST(FeaturesTest, TwoColourCloudHasEntropyOfAFairCoin) {
  // Two halves of a plane patch: red (x < 0) and blue (x > 0), grasp across the seam.
  testutil::SurfaceOptions o = Dense(6000);
  o.color = std::array<std::uint8_t, 3>{200, 30, 30};
  PointCloud pc = testutil::SamplePlanePatch(0.1, o);
  for (std::size_t i = 0; i < pc.size(); ++i) {
    if (pc.points[i].x() > 0) pc.rgb[i] = {30, 60, 200};
  }
  pc.viewpoint = {0.0f, 0.0f, 0.5f};  // a camera above the patch
  auto cloud = Prepare(pc, /*voxel=*/0.0);  // no voxel averaging: no mixed colours at the seam
  ASSERT_TRUE(cloud);
  // Closing along x over [-0.03, 0.03]: half the points of each colour (by symmetry, to sampling).
  const Eigen::MatrixXd F = Features(*cloud, {MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 0, -1}, 0.06)});
  const double p_red = F(0, layout::kColourCnh + 5), p_blue = F(0, layout::kColourCnh + 10);
  EXPECT_NEAR(p_red + p_blue, 1.0, 1e-12);
  EXPECT_NEAR(p_red, 0.5, 0.08);
  const double entropy = -(p_red * std::log(p_red) + p_blue * std::log(p_blue)) / std::log(15.0);
  EXPECT_NEAR(F(0, layout::kColourUniformity), entropy, 1e-9);
  EXPECT_NEAR(entropy, std::log(2.0) / std::log(15.0), 0.02);
  // The colour edge is an intensity edge: a grasp across it sees gradients, one inside the red
  // half (away from the seam and the border) sees none.
  const Eigen::MatrixXd G = Features(*cloud, {MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 0, -1}, 0.02),
                                              MakeGrasp({-0.025, 0, 0}, {1, 0, 0}, {0, 0, -1}, 0.02)});
  EXPECT_GT(1.0 - G(0, layout::kGradient1Hist), 0.1) << "mass above the lowest gradient bin at the seam";
  EXPECT_NEAR(G(1, layout::kGradient1Hist), 1.0, 1e-9);
}

TEST(FeaturesTest, CloudWithoutRgbGivesDocumentedNeutralValues) {
  auto cloud = Prepare(testutil::SampleBox({0.05, 0.08, 0.15}, Dense(6000)));
  ASSERT_TRUE(cloud);
  ASSERT_FALSE(cloud->cloud.has_rgb());
  const Eigen::MatrixXd F = Features(*cloud, {MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.07)});
  for (const char* g : {"intensity_hist", "gradient1_hist", "gradient2_hist", "gradient3_hist", "colour_cnh",
                        "colour_uniformity"}) {
    const FeatureGroup& group = Group(g);
    EXPECT_TRUE(F.row(0).segment(group.offset, group.size).isZero()) << g;
  }
  EXPECT_NEAR(GroupSum(F, 0, "fpfh_bow"), 1.0, 1e-9);
}

TEST(FeaturesTest, FpfhBagOfWordsSumsToOneAndIsZeroForAnEmptyRegion) {
  auto cloud = Prepare(testutil::SampleCylinder(0.03, 0.15, true, Dense(8000)));
  ASSERT_TRUE(cloud);
  const std::vector<Grasp> grasps = {MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.08),
                                     MakeGrasp({0, 0, 0.07}, {0, 1, 0}, {1, 0, 0}, 0.08),
                                     MakeGrasp({0.5, 0.5, 0.5}, {1, 0, 0}, {0, 1, 0}, 0.08)};  // nothing there
  const Eigen::MatrixXd F = Features(*cloud, grasps);
  EXPECT_NEAR(GroupSum(F, 0, "fpfh_bow"), 1.0, 1e-9);
  EXPECT_NEAR(GroupSum(F, 1, "fpfh_bow"), 1.0, 1e-9);
  EXPECT_EQ(GroupSum(F, 2, "fpfh_bow"), 0.0);
  EXPECT_EQ(F(2, layout::kFreeVolume), 0.0);
  // The flat cap and the curved side are different surfaces: their word histograms differ.
  EXPECT_GT((F.row(0) - F.row(1)).segment(layout::kFpfhBow, layout::kFpfhWords).cwiseAbs().sum(), 0.2);
}

TEST(FeaturesTest, RelativeGraspPositionAndFreeVolumeOnABox) {
  const Eigen::Vector3d size(0.06, 0.10, 0.16);
  auto cloud = Prepare(testutil::SampleBox(size, Dense(12000)));
  ASSERT_TRUE(cloud);
  GripperSpec spec;
  // Closing box 0.05 x 0.02 x 0.04, entirely inside the box: free volume = V_closing / V_box.
  const Grasp centre = MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.05);
  // Centred on the top face (z = +0.08): half of the closing box inside.
  const Grasp top = MakeGrasp({0, 0, 0.08}, {1, 0, 0}, {0, 1, 0}, 0.05);
  auto F = ComputeFeatures(*cloud, {centre, top}, spec, FeatureOptions{});
  ASSERT_TRUE(F.ok()) << F.status();
  const double v_closing = 0.05 * spec.finger_width_m * spec.finger_length_m;
  const double v_box = size.prod();
  EXPECT_NEAR((*F)(0, layout::kFreeVolume), v_closing / v_box, 0.15 * v_closing / v_box);
  // Half inside (the lattice has 5 layers along approach = y, not z: z is the axis direction
  // with 3 layers; the top face cuts the middle layer, so 1 or 2 of 3 layers count).
  EXPECT_GT((*F)(1, layout::kFreeVolume), 0.2 * v_closing / v_box);
  EXPECT_LT((*F)(1, layout::kFreeVolume), 0.8 * v_closing / v_box);
  // Position on the principal axes (major = z, 0.16 long): centre -> 0.5 on every axis; the top
  // face -> 0 or 1 on the major axis (the axis sign is the frame's convention).
  for (int j = 0; j < 3; ++j) EXPECT_NEAR((*F)(0, layout::kGraspPosition + j), 0.5, 0.03) << j;
  EXPECT_NEAR(std::abs((*F)(1, layout::kGraspPosition) - 0.5), 0.5, 0.03);
}

TEST(FeaturesTest, DeterministicAndBatchIndependent) {
  testutil::SurfaceOptions o = Dense(10000);
  o.color = std::array<std::uint8_t, 3>{40, 160, 60};
  testutil::CupShape shape;
  shape.handle = true;
  auto cloud = Prepare(testutil::SampleCup(shape, o));
  ASSERT_TRUE(cloud);
  std::vector<Grasp> grasps;
  for (int k = 0; k < 8; ++k) {
    const double t = 2 * kPi * k / 8;
    const Eigen::Vector3d dir(std::cos(t), std::sin(t), 0);
    grasps.push_back(MakeGrasp(0.04 * dir + Eigen::Vector3d(0, 0, 0.01 * k - 0.04), dir.cross(Eigen::Vector3d::UnitZ()),
                               -dir, 0.06));
  }
  const Eigen::MatrixXd A = Features(*cloud, grasps);
  const Eigen::MatrixXd B = Features(*cloud, grasps);
  EXPECT_EQ(A, B);
  // A grasp's row does not depend on the other grasps of the batch (the FPFH cache is exact).
  const Eigen::MatrixXd single = Features(*cloud, {grasps[3]});
  EXPECT_EQ(single.row(0), A.row(3));
  EXPECT_TRUE(A.allFinite());
}

TEST(FeaturesTest, RealKrylonCloudGivesFiniteBoundedFeatures) {
  auto pc = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/krylon.pcd");
  ASSERT_TRUE(pc.ok()) << pc.status();
  auto cloud = Prepare(*pc);
  ASSERT_TRUE(cloud);
  const ObjectFrame& f = cloud->frame;
  std::vector<Grasp> grasps;
  for (int k = -3; k <= 3; ++k) {
    // Across the can's minor axes, stepping along its major axis.
    grasps.push_back(MakeGrasp(f.centroid + 0.02 * k * f.axes.col(0), f.axes.col(1), f.axes.col(2), 0.08));
  }
  const Eigen::MatrixXd F = Features(*cloud, grasps);
  ASSERT_EQ(F.rows(), static_cast<int>(grasps.size()));
  EXPECT_TRUE(F.allFinite());
  for (int g = 0; g < F.rows(); ++g) {
    for (int c = 0; c < F.cols(); ++c) {
      if (c == layout::kOpenings + 2) continue;  // the signed distance may be negative
      if (c >= layout::kGraspPosition && c < layout::kGraspPosition + 3) {
        EXPECT_GT(F(g, c), -0.5) << FeatureNames()[c];  // may leave [0, 1] a little off the object
        EXPECT_LT(F(g, c), 1.5) << FeatureNames()[c];
        continue;
      }
      EXPECT_GE(F(g, c), 0.0) << FeatureNames()[c];
    }
    for (const auto& group : FeatureGroups()) {
      if (!group.is_histogram) continue;
      const double sum = F.row(g).segment(group.offset, group.size).sum();
      EXPECT_TRUE(std::abs(sum - 1.0) < 1e-9 || sum == 0.0) << group.name << " sums to " << sum;
    }
    EXPECT_NEAR(GroupSum(F, g, "fpfh_bow"), 1.0, 1e-9);
    // A spray can is a cylinder: the cylinder score beats the sphere score.
    EXPECT_GT(F(g, layout::kShapePrimitives + 1), F(g, layout::kShapePrimitives + 0));
  }
}

TEST(FeaturesTest, RejectsBadInputWithTheOffendingValue) {
  auto cloud = Prepare(testutil::SampleSphere(0.04, Dense(3000)));
  ASSERT_TRUE(cloud);
  const Grasp ok = MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 0, 1}, 0.05);
  FeatureOptions bad;
  bad.codebook.words = Eigen::MatrixXd::Zero(5, 33);
  auto r = ComputeFeatures(*cloud, {ok}, GripperSpec{}, bad);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("5 x 33"), std::string::npos) << r.status();
  Grasp nan = ok;
  nan.position.x() = std::nan("");
  r = ComputeFeatures(*cloud, {ok, nan}, GripperSpec{}, FeatureOptions{});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("grasps[1]"), std::string::npos) << r.status();
  FeatureOptions radius;
  radius.fpfh_radius_m = -1;
  EXPECT_EQ(ComputeFeatures(*cloud, {ok}, GripperSpec{}, radius).status().code(), absl::StatusCode::kInvalidArgument);
  PreparedCloud no_tree;
  no_tree.cloud = cloud->cloud;
  EXPECT_EQ(ComputeFeatures(no_tree, {ok}, GripperSpec{}, FeatureOptions{}).status().code(),
            absl::StatusCode::kInvalidArgument);
  auto empty = ComputeFeatures(*cloud, {}, GripperSpec{}, FeatureOptions{});
  ASSERT_TRUE(empty.ok());
  EXPECT_EQ(empty->rows(), 0);
  EXPECT_EQ(empty->cols(), layout::kNumFeatures);
}

TEST(FpfhTest, PairFeaturesMatchPcl) {
  std::mt19937_64 rng(11);
  std::normal_distribution<float> g(0.0f, 1.0f);
  int compared = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3f p1(g(rng), g(rng), g(rng)), p2(g(rng), g(rng), g(rng));
    const Eigen::Vector3f n1 = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
    const Eigen::Vector3f n2 = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
    float a[3], b[3];
    const bool ours = PairFeatures(p1, n1, p2, n2, &a[0], &a[1], &a[2]);
    const bool pcl = PclPairFeatures(p1, n1, p2, n2, &b[0], &b[1], &b[2]);
    ASSERT_EQ(ours, pcl);
    if (!ours) continue;
    for (int f = 0; f < 3; ++f) EXPECT_NEAR(a[f], b[f], 1e-4) << "feature " << f << " pair " << k;
    ++compared;
  }
  EXPECT_GT(compared, 1900);
  float t, al, ph;
  EXPECT_FALSE(PairFeatures({0, 0, 0}, {0, 0, 1}, {0, 0, 0}, {0, 0, 1}, &t, &al, &ph)) << "coincident points";
}

TEST(FpfhTest, FpfhOfAPlaneIsThreeCentreBins) {
  // Coplanar neighbours with equal normals: alpha = phi = theta = 0 for every pair, which falls
  // in the middle bin (5) of each 11-bin block; FPFH renormalizes each block to 1.
  const shapes::SurfaceSamples plane = shapes::SamplePlane(0.06, 0.003);
  const KdTree tree(&plane.points);
  FpfhCache cache(plane.points, plane.normals, tree, FpfhParams{});
  for (std::uint32_t i : {0u, 100u, 200u, 420u}) {
    const float* h = cache.Fpfh(i);
    for (int b = 0; b < kFpfhSize; ++b) {
      EXPECT_NEAR(h[b], (b % kFpfhBinsPerFeature) == 5 ? 1.0f : 0.0f, 1e-5) << "point " << i << " bin " << b;
    }
  }
  // Lazily cached: the four points and their neighbours only, not the whole patch.
  EXPECT_EQ(cache.fpfh_computed(), 4u);
  EXPECT_LE(cache.spfh_computed(), 4u * 13);  // each point and its 12 neighbours
}

TEST(ColourTest, ChartColoursQuantizeToThemselvesAndLabHasItsClosedForms) {
  const auto& chart = ColourChart();
  ASSERT_EQ(chart.size(), 15u);
  std::vector<std::array<std::uint8_t, 3>> srgb;
  for (const auto& c : chart) srgb.push_back(c.srgb);
  const auto lab = RgbToLab(srgb);
  for (int k = 0; k < 15; ++k) EXPECT_EQ(QuantizeLab(lab[k]), k) << chart[k].name;
  // CIELab of black = (0, 0, 0), of white = (100, 0, 0) (D65).
  EXPECT_NEAR(chart[0].lab.norm(), 0.0f, 0.5f);
  EXPECT_NEAR(chart[4].lab.x(), 100.0f, 0.5f);
  EXPECT_NEAR(chart[4].lab.tail<2>().norm(), 0.0f, 0.5f);
  EXPECT_EQ(ColourChartNames()[5], "red");
}

TEST(FpfhCodebookTest, DefaultIsDeterministicThirtyWords) {
  const FpfhCodebook a = FpfhCodebook::Default(), b = FpfhCodebook::Default();
  ASSERT_EQ(a.words.rows(), 30);
  ASSERT_EQ(a.words.cols(), 33);
  EXPECT_EQ(a.words, b.words);
  EXPECT_TRUE(a.words.allFinite());
  // Centres of FPFH descriptors: each 11-bin block of a word sums to 1 (a mean of sums of 1).
  for (int w = 0; w < 30; ++w)
    for (int block = 0; block < 3; ++block) EXPECT_NEAR(a.words.row(w).segment(11 * block, 11).sum(), 1.0, 1e-6);
  // k-means++ never picks one point twice while others remain: the words are distinct.
  for (int i = 0; i < 30; ++i)
    for (int j = i + 1; j < 30; ++j) EXPECT_GT((a.words.row(i) - a.words.row(j)).norm(), 1e-6);
}

TEST(FpfhCodebookTest, BuildIsSeededAndValidatesInput) {
  auto cyl = Prepare(testutil::SampleCylinder(0.03, 0.12, true, Dense(5000)));
  auto box = Prepare(testutil::SampleBox({0.05, 0.07, 0.1}, Dense(5000)));
  ASSERT_TRUE(cyl && box);
  const std::vector<const PreparedCloud*> clouds = {cyl.get(), box.get()};
  auto a = BuildFpfhCodebook(clouds, 30, 7);
  auto b = BuildFpfhCodebook(clouds, 30, 7);
  auto c = BuildFpfhCodebook(clouds, 30, 8);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok()) << a.status();
  EXPECT_EQ(a->words, b->words);
  EXPECT_NE(a->words, c->words);
  EXPECT_EQ(a->words.rows(), 30);
  // A trained codebook is accepted by ComputeFeatures.
  FeatureOptions options;
  options.codebook = *a;
  EXPECT_TRUE(ComputeFeatures(*cyl, {MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.07)}, GripperSpec{}, options).ok());
  EXPECT_EQ(BuildFpfhCodebook({}, 30, 0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(BuildFpfhCodebook(clouds, 30, 0, FeatureOptions{}, /*max_descriptors_per_cloud=*/10).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace grasp
