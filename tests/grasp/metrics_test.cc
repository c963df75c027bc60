// Grasp-quality metrics (paper 003 Table 4.1, two-jaw forms in grasp/metrics/quality_metrics.h)
// on symmetric grasps with closed-form answers, and the wrench-space hull on wrench sets whose
// volume and epsilon are known exactly.

#include "grasp/metrics/quality_metrics.h"

#include <cmath>

#include <gtest/gtest.h>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/features/closing_region.h"
#include "grasp/features/object_cells.h"
#include "grasp/io/cloud_io.h"
#include "grasp/metrics/wrench_space.h"
#include "tests/util/analytic_clouds.h"

namespace grasp {
namespace {

constexpr double kPi = 3.14159265358979323846;
enum {
  kPointArrangement = 0,
  kTriangleSize,
  kFingerExtension,
  kFingerSpread,
  kFingerLimit,
  kGraspEnergy,
  kParallelSymmetry,
  kSkewness,
  kVolumeEnclosed,
  kWrenchSpaceVolume,
  kPerpendicularSymmetry,
  kEpsilon,
  kPadContactCos,
  kPadContactDepth
};

std::unique_ptr<PreparedCloud> Prepare(const PointCloud& cloud, double voxel = 0.003) {
  PreprocessOptions options;
  options.voxel_size_m = voxel;
  options.use_input_normals = cloud.has_normals();
  auto prepared = Preprocess(cloud, options);
  EXPECT_TRUE(prepared.ok()) << prepared.status();
  return prepared.ok() ? std::move(*prepared) : nullptr;
}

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

Eigen::MatrixXd Metrics(const PreparedCloud& cloud, const std::vector<Grasp>& grasps,
                        const MetricOptions& options = {}) {
  auto M = ComputeQualityMetrics(cloud, grasps, GripperSpec{}, options);
  EXPECT_TRUE(M.ok()) << M.status();
  return M.ok() ? *M : Eigen::MatrixXd();
}

testutil::SurfaceOptions Dense(int n, std::uint64_t seed = 1) {
  testutil::SurfaceOptions o;
  o.num_points = n;
  o.seed = seed;
  return o;
}

// A box 50 x 80 x 150 mm (major axis z, middle y, minor x), centred at the origin.
const Eigen::Vector3d kBox(0.05, 0.08, 0.15);

TEST(QualityMetricNamesTest, TwelveInTableOrderThenThePadContacts) {
  const auto& names = QualityMetricNames();
  ASSERT_EQ(names.size(), 14u);
  EXPECT_EQ(names[0], "point_arrangement");
  EXPECT_EQ(names[6], "parallel_symmetry");
  EXPECT_EQ(names[9], "wrench_space_volume");
  EXPECT_EQ(names[10], "perpendicular_symmetry");
  EXPECT_EQ(names[11], "epsilon");
  EXPECT_EQ(names[12], "pad_contact_cos");
  EXPECT_EQ(names[13], "pad_contact_depth");
}

TEST(JawContactsTest, PadsStopOnTheFacesOfABox) {
  auto cloud = Prepare(testutil::SampleBox(kBox, Dense(20000)));
  ASSERT_TRUE(cloud);
  // Closing along x across the 50 mm side, approach along y, opened to 70 mm.
  const Grasp g = MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.07);
  const JawContacts c = FindJawContacts(*cloud, g, GripperSpec{});
  ASSERT_TRUE(c.has_contact);
  // Voxel centroids sit within half a voxel inside the faces.
  EXPECT_NEAR(c.contact_width_m, kBox.x(), 0.003);
  EXPECT_NEAR(c.left_pad_m, -0.5 * kBox.x(), 0.0015);
  EXPECT_NEAR(c.right_pad_m, 0.5 * kBox.x(), 0.0015);
  ASSERT_EQ(c.left_points.size(), c.left_normals.size());
  for (std::size_t i = 0; i < c.left_points.size(); ++i) {
    EXPECT_LT(c.left_points[i].x(), -0.5 * kBox.x() + 0.004);
    EXPECT_GT(c.left_normals[i].x(), 0.99) << "inward at the left face is +x";
  }
  for (std::size_t i = 0; i < c.right_points.size(); ++i) {
    EXPECT_GT(c.right_points[i].x(), 0.5 * kBox.x() - 0.004);
    EXPECT_LT(c.right_normals[i].x(), -0.99);
  }
  // Pad face 20 x 40 mm at ~3 mm spacing: dozens of contacts per pad.
  EXPECT_GT(c.left_points.size(), 20u);
  EXPECT_GT(c.right_points.size(), 20u);
}

TEST(JawContactsTest, EmptyRegionHasNoContactAndClosesToMinWidth) {
  auto cloud = Prepare(testutil::SampleBox(kBox, Dense(5000)));
  ASSERT_TRUE(cloud);
  GripperSpec spec;
  spec.min_width_m = 0.01;
  const JawContacts c = FindJawContacts(*cloud, MakeGrasp({0.5, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.07), spec);
  EXPECT_FALSE(c.has_contact);
  EXPECT_TRUE(c.left_points.empty() && c.right_points.empty());
  EXPECT_DOUBLE_EQ(c.contact_width_m, 0.01);
}

TEST(ClosingRegionTest, CellAndKdTreeQueriesAgreeWithALinearScan) {
  auto cloud = Prepare(testutil::SampleCylinder(0.03, 0.12, true, Dense(8000)));
  ASSERT_TRUE(cloud);
  const ObjectCells cells = BuildObjectCells(*cloud);
  PreparedCloud no_tree;
  no_tree.cloud = cloud->cloud;
  std::vector<std::uint32_t> a, b, c;
  RegionScratch scratch;
  for (int k = 0; k < 40; ++k) {
    const double t = 0.37 * k;
    const Eigen::Vector3d closing(std::cos(t), std::sin(t), 0.3 * std::sin(2 * t));
    const Eigen::Vector3d helper = Eigen::Vector3d(0, 0, 1).cross(closing).normalized();
    const Grasp g = MakeGrasp({0.01 * std::sin(t), 0.0, 0.003 * k - 0.06}, closing, helper, 0.02 + 0.0015 * k);
    PointsInClosingRegion(*cloud, g, GripperSpec{}, &a, &scratch, &cells);
    PointsInClosingRegion(*cloud, g, GripperSpec{}, &b, &scratch);
    PointsInClosingRegion(no_tree, g, GripperSpec{}, &c, &scratch);
    EXPECT_EQ(a, c) << k;
    EXPECT_EQ(b, c) << k;
  }
}

TEST(QualityMetricsTest, CentredGraspAcrossABoxMatchesClosedForms) {
  auto cloud = Prepare(testutil::SampleBox(kBox, Dense(20000)));
  ASSERT_TRUE(cloud);
  GripperSpec spec;
  const double w = 0.07;
  const Grasp g = MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, w);
  const Eigen::MatrixXd M = Metrics(*cloud, {g});
  ASSERT_EQ(M.rows(), 1);
  ASSERT_EQ(M.cols(), 14);
  const double w_c = kBox.x();  // contact width
  const double tol_w = 0.003;   // a voxel
  EXPECT_NEAR(M(0, kFingerSpread), w_c / spec.max_width_m, tol_w / spec.max_width_m);
  EXPECT_NEAR(M(0, kFingerExtension), (w - w_c) / spec.max_width_m, tol_w / spec.max_width_m);
  EXPECT_NEAR(M(0, kFingerLimit), std::min(w_c, spec.max_width_m - w_c) / (0.5 * spec.max_width_m),
              tol_w / (0.5 * spec.max_width_m));
  // Symmetric about the centre of mass: both symmetries ~ 0.
  EXPECT_LT(M(0, kParallelSymmetry), 0.03);
  EXPECT_LT(M(0, kPerpendicularSymmetry), 0.05);
  // Approach = y = the middle principal axis: skewness 0.
  EXPECT_NEAR(M(0, kSkewness), 0.0, 0.02);
  // Contacts at the same depth: point arrangement 0.
  EXPECT_NEAR(M(0, kPointArrangement), 0.0, 0.05);
  // Triangle (c_l, c_r, palm centre) = base w_c, height l_f/2: area w_c l_f / 4, over w_max l_f / 2.
  EXPECT_NEAR(M(0, kTriangleSize), 0.5 * w_c / spec.max_width_m, 0.02);
  // Flat faces flush with the pads: the energy is the residual distance only (a few mm at most).
  EXPECT_LT(M(0, kGraspEnergy), 3.0);
  // Soft fingers on opposite faces: force closure.
  EXPECT_GT(M(0, kEpsilon), 0.0);
  EXPECT_GT(M(0, kWrenchSpaceVolume), 0.0);
  // Volume enclosed: the points inside the closing box over all points; it equals the area of
  // the two 20 x 40 mm pad patches over the box's surface area (the cloud is a surface).
  const double area = 2 * (kBox.x() * kBox.y() + kBox.y() * kBox.z() + kBox.x() * kBox.z());
  EXPECT_NEAR(M(0, kVolumeEnclosed), 2 * 0.02 * 0.04 / area, 0.3 * 2 * 0.02 * 0.04 / area);
  // Pads flush with the faces (normals along the closing direction), and the faces fill the
  // whole pad length (the box is 80 mm along the approach, the pads 40 mm): cos 1, depth 1.
  EXPECT_GT(M(0, kPadContactCos), 0.95);
  EXPECT_NEAR(M(0, kPadContactDepth), 1.0, 0.003 / spec.finger_length_m);
}

// The same box, the gripper backed off along -approach so that only the last 10 mm of the pads
// (fingertip edge at y = p_y + L/2 = -30 mm) reach past the box's near face at y = -40 mm: the
// deepest contact lies 10 mm past the fingertip edge, depth 10 mm / L.
TEST(QualityMetricsTest, PadContactDepthIsHowFarTheObjectReachesPastTheFingertips) {
  auto cloud = Prepare(testutil::SampleBox(kBox, Dense(20000)));
  ASSERT_TRUE(cloud);
  GripperSpec spec;
  const double p_y = -0.5 * kBox.y() + 0.010 - 0.5 * spec.finger_length_m;
  const Eigen::MatrixXd M = Metrics(*cloud, {MakeGrasp({0, p_y, 0}, {1, 0, 0}, {0, 1, 0}, 0.07),
                                             MakeGrasp({0, p_y - 0.02, 0}, {1, 0, 0}, {0, 1, 0}, 0.07)});
  ASSERT_EQ(M.rows(), 2);
  EXPECT_NEAR(M(0, kPadContactDepth), 0.010 / spec.finger_length_m, 0.003 / spec.finger_length_m);
  EXPECT_GT(M(0, kPadContactCos), 0.0);
  // 20 mm further back the pads miss the box: no contact, both 0.
  EXPECT_EQ(M(1, kPadContactDepth), 0.0);
  EXPECT_EQ(M(1, kPadContactCos), 0.0);
}

TEST(QualityMetricsTest, CentredGraspAcrossACylinder) {
  const double r = 0.03;
  auto cloud = Prepare(testutil::SampleCylinder(r, 0.16, true, Dense(20000)));
  ASSERT_TRUE(cloud);
  GripperSpec spec;
  // Closing along x through the axis, approach along y.
  const Eigen::MatrixXd M = Metrics(*cloud, {MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.08)});
  EXPECT_NEAR(M(0, kFingerSpread), 2 * r / spec.max_width_m, 0.003 / spec.max_width_m);
  EXPECT_LT(M(0, kParallelSymmetry), 0.03);
  EXPECT_LT(M(0, kPerpendicularSymmetry), 0.06);
  EXPECT_GT(M(0, kEpsilon), 0.0);
  // Approach (y) is orthogonal to the axis (z): for a cylinder the minor axes are degenerate,
  // but y lies in their plane, so the angle to the nearest principal axis is within the
  // angular noise of the frame.
  EXPECT_LT(M(0, kSkewness), kPi / 4 + 1e-9);
  // Curved surface under flat pads: more energy than on a flat face.
  auto box = Prepare(testutil::SampleBox(kBox, Dense(20000)));
  const Eigen::MatrixXd B = Metrics(*box, {MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.07)});
  EXPECT_GT(M(0, kGraspEnergy), B(0, kGraspEnergy));
}

TEST(QualityMetricsTest, OffCentreGraspsBreakTheMatchingSymmetry) {
  auto cloud = Prepare(testutil::SampleBox(kBox, Dense(20000)));
  ASSERT_TRUE(cloud);
  const double L1 = kBox.z();
  // Shifted 45 mm along the major axis (z): parallel symmetry = 0.045 / (L1 / 2).
  const Grasp along = MakeGrasp({0, 0, 0.045}, {1, 0, 0}, {0, 1, 0}, 0.07);
  // Shifted 20 mm across it (y): perpendicular symmetry = 0.02 / (sqrt(Lx^2 + Ly^2) / 2).
  const Grasp across = MakeGrasp({0, 0.02, 0}, {1, 0, 0}, {0, 1, 0}, 0.07);
  const Grasp centre = MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.07);
  const Eigen::MatrixXd M = Metrics(*cloud, {along, across, centre});
  EXPECT_NEAR(M(0, kParallelSymmetry), 0.045 / (0.5 * L1), 0.03);
  EXPECT_LT(M(0, kPerpendicularSymmetry), 0.05);
  EXPECT_NEAR(M(1, kPerpendicularSymmetry), 0.02 / (0.5 * std::hypot(kBox.x(), kBox.y())), 0.05);
  EXPECT_LT(M(1, kParallelSymmetry), 0.03);
  // A grasp far from the centre of mass resists disturbances worse.
  EXPECT_LT(M(0, kEpsilon), M(2, kEpsilon));
}

TEST(QualityMetricsTest, HardPointContactsOnTwoJawsHaveZeroEpsilon) {
  // ode-shake-test.md: two point contacts cannot resist a torque about the line through them.
  auto cloud = Prepare(testutil::SampleBox(kBox, Dense(20000)));
  ASSERT_TRUE(cloud);
  const Grasp g = MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.07);
  MetricOptions hard;
  hard.soft_finger = false;
  hard.hull_contacts_per_pad = 1;
  EXPECT_EQ(Metrics(*cloud, {g}, hard)(0, kEpsilon), 0.0);
  // Several hard contacts spread over each pad make it a patch contact again.
  MetricOptions patch = hard;
  patch.hull_contacts_per_pad = 3;
  EXPECT_GT(Metrics(*cloud, {g}, patch)(0, kEpsilon), 0.0);
  // No hull metrics when not asked for.
  MetricOptions off;
  off.compute_hull_metrics = false;
  const Eigen::MatrixXd M = Metrics(*cloud, {g}, off);
  EXPECT_EQ(M(0, kEpsilon), 0.0);
  EXPECT_EQ(M(0, kWrenchSpaceVolume), 0.0);
}

TEST(QualityMetricsTest, GraspOnNothingHasNoWrenchSpace) {
  auto cloud = Prepare(testutil::SampleBox(kBox, Dense(5000)));
  ASSERT_TRUE(cloud);
  const Eigen::MatrixXd M = Metrics(*cloud, {MakeGrasp({0.3, 0.3, 0.3}, {1, 0, 0}, {0, 1, 0}, 0.07)});
  EXPECT_EQ(M(0, kEpsilon), 0.0);
  EXPECT_EQ(M(0, kWrenchSpaceVolume), 0.0);
  EXPECT_EQ(M(0, kVolumeEnclosed), 0.0);
  EXPECT_EQ(M(0, kFingerSpread), 0.0);  // closed to min_width = 0
  EXPECT_EQ(M(0, kFingerLimit), 0.0);   // at the closed limit
  EXPECT_TRUE(M.allFinite());
}

TEST(QualityMetricsTest, DeterministicFiniteAndBoundedOnKrylon) {
  auto pc = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/krylon.pcd");
  ASSERT_TRUE(pc.ok()) << pc.status();
  auto cloud = Prepare(*pc);
  ASSERT_TRUE(cloud);
  const ObjectFrame& f = cloud->frame;
  std::vector<Grasp> grasps;
  for (int k = -3; k <= 3; ++k) {
    grasps.push_back(MakeGrasp(f.centroid + 0.015 * k * f.axes.col(0), f.axes.col(1), f.axes.col(2), 0.08));
  }
  const Eigen::MatrixXd A = Metrics(*cloud, grasps), B = Metrics(*cloud, grasps);
  EXPECT_EQ(A, B);
  ASSERT_TRUE(A.allFinite());
  for (int g = 0; g < A.rows(); ++g) {
    for (int m : {kPointArrangement, kTriangleSize, kFingerExtension, kFingerSpread, kFingerLimit, kVolumeEnclosed,
                  kPadContactCos, kPadContactDepth}) {
      EXPECT_GE(A(g, m), 0.0) << QualityMetricNames()[m];
      EXPECT_LE(A(g, m), 1.0) << QualityMetricNames()[m];
    }
    EXPECT_GE(A(g, kSkewness), 0.0);
    EXPECT_LE(A(g, kSkewness), std::acos(1.0 / std::sqrt(3.0)) + 1e-9);
    EXPECT_GE(A(g, kEpsilon), 0.0);
    EXPECT_GE(A(g, kGraspEnergy), 0.0);
    // Across the can's middle: the jaws close on it (a spray can is ~55 mm wide).
    EXPECT_GT(A(g, kFingerSpread), 0.3) << g;
  }
  // Moving along the major axis increases the parallel asymmetry away from the centre.
  EXPECT_LT(A(3, kParallelSymmetry), A(0, kParallelSymmetry));
  EXPECT_LT(A(3, kParallelSymmetry), A(6, kParallelSymmetry));
}

TEST(QualityMetricsTest, RejectsBadInput) {
  auto cloud = Prepare(testutil::SampleSphere(0.04, Dense(2000)));
  ASSERT_TRUE(cloud);
  const Grasp ok = MakeGrasp({0, 0, 0}, {1, 0, 0}, {0, 0, 1}, 0.05);
  MetricOptions bad;
  bad.friction_coefficient = -1;
  auto r = ComputeQualityMetrics(*cloud, {ok}, GripperSpec{}, bad);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("-1"), std::string::npos) << r.status();
  bad = MetricOptions{};
  bad.friction_cone_edges = 2;
  EXPECT_EQ(ComputeQualityMetrics(*cloud, {ok}, GripperSpec{}, bad).status().code(), absl::StatusCode::kInvalidArgument);
  Grasp skew = ok;
  skew.rotation(0, 1) = 0.5;
  r = ComputeQualityMetrics(*cloud, {skew}, GripperSpec{}, MetricOptions{});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("grasps[0]"), std::string::npos);
}

// ---- Wrench space on exactly known sets.

TEST(WrenchSpaceTest, HypercubeVolumeAndEpsilon) {
  // The 64 vertices of [-1, 1]^6: volume 2^6 = 64, inscribed ball radius 1.
  Eigen::Matrix<double, 6, Eigen::Dynamic> W(6, 64);
  for (int v = 0; v < 64; ++v)
    for (int d = 0; d < 6; ++d) W(d, v) = (v >> d) & 1 ? 1.0 : -1.0;
  const WrenchSpaceQuality q = EvaluateWrenchHull(W);
  ASSERT_TRUE(q.hull_ok);
  EXPECT_EQ(q.rank, 6);
  EXPECT_NEAR(q.volume, 64.0, 1e-9);
  EXPECT_NEAR(q.epsilon, 1.0, 1e-9);
}

TEST(WrenchSpaceTest, CrossPolytopeVolumeAndEpsilon) {
  // +-e_i: the 6-D cross-polytope, volume 2^6 / 6! and facet distance 1 / sqrt(6).
  Eigen::Matrix<double, 6, Eigen::Dynamic> W(6, 12);
  W.setZero();
  for (int i = 0; i < 6; ++i) {
    W(i, 2 * i) = 1.0;
    W(i, 2 * i + 1) = -1.0;
  }
  const WrenchSpaceQuality q = EvaluateWrenchHull(W);
  ASSERT_TRUE(q.hull_ok);
  EXPECT_NEAR(q.volume, 64.0 / 720.0, 1e-12);
  EXPECT_NEAR(q.epsilon, 1.0 / std::sqrt(6.0), 1e-12);
  // Shifted off the origin (all offsets of one sign): the origin is outside, epsilon 0.
  Eigen::Matrix<double, 6, Eigen::Dynamic> shifted = W;
  shifted.row(0).array() += 2.0;
  const WrenchSpaceQuality s = EvaluateWrenchHull(shifted);
  EXPECT_NEAR(s.volume, 64.0 / 720.0, 1e-12);
  EXPECT_EQ(s.epsilon, 0.0);
}

TEST(WrenchSpaceTest, RankDeficientSetsAreZeroWithoutCallingQhull) {
  Eigen::Matrix<double, 6, Eigen::Dynamic> W = Eigen::Matrix<double, 6, Eigen::Dynamic>::Random(6, 30);
  W.row(5).setZero();  // all in a 5-D subspace
  const WrenchSpaceQuality q = EvaluateWrenchHull(W);
  EXPECT_EQ(q.rank, 5);
  EXPECT_FALSE(q.hull_ok);
  EXPECT_EQ(q.epsilon, 0.0);
  EXPECT_EQ(q.volume, 0.0);
}

TEST(WrenchSpaceTest, SoftAntipodalContactsResistEverythingOneSidedContactsDoNot) {
  const Eigen::Vector3d c = Eigen::Vector3d::Zero();
  const double rho = 0.05, gamma = 0.005;
  // Two soft contacts pinching along x.
  std::vector<WrenchContact> antipodal = {{{-0.025, 0, 0}, {1, 0, 0}, gamma}, {{0.025, 0, 0}, {-1, 0, 0}, gamma}};
  const auto W = ContactWrenches(antipodal, 0.5, 8, c, rho);
  EXPECT_EQ(W.cols(), 2 * (8 + 2));
  const WrenchSpaceQuality q = EvaluateWrenchHull(W);
  EXPECT_EQ(q.rank, 6);
  EXPECT_GT(q.epsilon, 0.0);
  // Each wrench's force part is an edge of its cone: n + mu t, |t| = 1.
  for (int j = 0; j < 8; ++j) EXPECT_NEAR((W.col(j).head<3>() - Eigen::Vector3d(1, 0, 0)).norm(), 0.5, 1e-12);
  // Torque part = (p - c) x f / rho.
  EXPECT_NEAR((W.col(0).tail<3>() - Eigen::Vector3d(-0.025, 0, 0).cross(Eigen::Vector3d(W.col(0).head<3>())) / rho).norm(),
              0.0, 1e-12);
  // Both contacts pushing the same way (a pad touching only one side): nothing balances them.
  std::vector<WrenchContact> one_sided = {{{-0.025, 0, 0}, {1, 0, 0}, gamma}, {{-0.025, 0.01, 0}, {1, 0, 0}, gamma}};
  EXPECT_EQ(EvaluateWrenchHull(ContactWrenches(one_sided, 0.5, 8, c, rho)).epsilon, 0.0);
  // Hard point contacts: no torque about x, rank 5.
  std::vector<WrenchContact> hard = antipodal;
  for (auto& h : hard) h.torsion_ratio_m = 0.0;
  const WrenchSpaceQuality qh = EvaluateWrenchHull(ContactWrenches(hard, 0.5, 8, c, rho));
  EXPECT_EQ(qh.rank, 5);
  EXPECT_EQ(qh.epsilon, 0.0);
  // More friction, larger wrench space and epsilon.
  const WrenchSpaceQuality q_more = EvaluateWrenchHull(ContactWrenches(antipodal, 0.8, 8, c, rho));
  EXPECT_GT(q_more.epsilon, q.epsilon);
  EXPECT_GT(q_more.volume, q.volume);
}

}  // namespace
}  // namespace grasp
