#include "grasp/synthesis/synthesizer.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "grasp/gripper.h"
#include "tests/util/analytic_clouds.h"
#include "tests/util/grasp_checks.h"

namespace grasp {
namespace {

using testutil::SurfaceOptions;

std::unique_ptr<PreparedCloud> Prepare(const PointCloud& c) {
  auto r = Preprocess(c, PreprocessOptions{});
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? std::move(r).value() : nullptr;
}

SurfaceOptions Dense(std::uint64_t seed = 4) {
  SurfaceOptions o;
  o.num_points = 12000;
  o.seed = seed;
  return o;
}

/// Properties every synthesized grasp has, whatever the object.
void ExpectWellFormed(const PreparedCloud& cloud, const std::vector<Grasp>& grasps, const GripperSpec& spec,
                      const SynthesisOptions& so) {
  const double L = spec.finger_length_m;
  std::uint32_t last_id = 0;
  for (std::size_t k = 0; k < grasps.size(); ++k) {
    const Grasp& g = grasps[k];
    ASSERT_TRUE(ValidateGrasp(g, 1e-9).ok()) << ValidateGrasp(g, 1e-9);
    EXPECT_LE(g.width_m, spec.max_width_m);
    EXPECT_GE(g.width_m, so.width_margin_m);
    if (k > 0) EXPECT_GT(g.id, last_id);
    last_id = g.id;
    // The candidate's slicing plane: through the sample, normal m = +-approach, containing the
    // sample's normal; the fingertips reach h in [0, L] past it.
    SliceInfo info;
    const auto again = SynthesizeCandidate(cloud, spec, so, g.id, &info);
    ASSERT_TRUE(again.has_value());
    EXPECT_EQ(again->position, g.position);
    EXPECT_NEAR(std::abs(info.plane_normal.dot(g.approach())), 1.0, 1e-9) << "approach not orthogonal to the plane";
    EXPECT_NEAR(info.plane_normal.dot(cloud.cloud.normals[info.sample].cast<double>()), 0.0, 1e-6);
    const Eigen::Vector3d sample = cloud.cloud.points[info.sample].cast<double>();
    EXPECT_NEAR(g.approach().dot(sample - g.position), 0.5 * L - info.height_m, 1e-6);
    EXPECT_GE(info.height_m, 0.0);
    EXPECT_LE(info.height_m, L);
    EXPECT_NEAR(g.width_m, info.spread_m + so.width_margin_m, 1e-9);
    // The palm sits behind the object's centroid along the approach (approach points into it).
    const GripperBoxes boxes = MakeGripperBoxes(g, spec);
    EXPECT_GT(g.approach().dot(cloud.frame.centroid - boxes.palm.center), 0.0);
  }
}

TEST(SynthesisTest, SphereWidthsEqualTheDiameter) {
  const double r = 0.03;
  const auto cloud = Prepare(testutil::SampleSphere(r, Dense()));
  ASSERT_TRUE(cloud);
  const GripperSpec spec;
  SynthesisOptions so;
  so.tangent_fraction = 0;  // paper §2.3 cross-section slices only (tangent slices: pipeline_test)
  so.num_candidates = 300;
  const auto grasps = SynthesizeGrasps(*cloud, spec, so);
  ASSERT_GT(grasps.size(), 250u);
  ExpectWellFormed(*cloud, grasps, spec, so);
  // Every plane containing a sphere normal is a great circle: minimum spread = 2r.
  for (const Grasp& g : grasps) EXPECT_NEAR(g.width_m - so.width_margin_m, 2 * r, cloud->voxel_size_m);
}

TEST(SynthesisTest, CylinderWidthsEqualTheDiameterAcrossTheAxis) {
  const double r = 0.025, h = 0.15;
  SurfaceOptions o = Dense();
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.2, 1).normalized();
  o.X_CO.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
  o.X_CO.translation() = Eigen::Vector3d(0.05, 0.02, 0.6);
  const auto cloud = Prepare(testutil::SampleCylinder(r, h, /*caps=*/false, o));
  ASSERT_TRUE(cloud);
  const GripperSpec spec;
  SynthesisOptions so;
  so.tangent_fraction = 0;  // paper §2.3 cross-section slices only (tangent slices: pipeline_test)
  so.num_candidates = 400;
  const auto grasps = SynthesizeGrasps(*cloud, spec, so);
  ASSERT_GT(grasps.size(), 300u);
  ExpectWellFormed(*cloud, grasps, spec, so);
  std::size_t across = 0;
  const double voxel = cloud->voxel_size_m;
  for (const Grasp& g : grasps) {
    const double spread = g.width_m - so.width_margin_m;
    // A slab of a convex body is never wider than the body along the same direction.
    EXPECT_LE(spread, testutil::CylinderWidthAlong(r, h, axis, g.closing()) + voxel);
    // Closing across the axis: every slicing plane holds the axis (it contains a radial normal),
    // so the spread is the diameter.
    if (std::abs(g.closing().dot(axis)) < 0.1) {
      ++across;
      EXPECT_NEAR(spread, 2 * r, voxel) << "grasp " << g.id;
    }
  }
  EXPECT_GT(across, grasps.size() / 2);
}

TEST(SynthesisTest, BoxWidthsEqualTheSideBetweenParallelFaces) {
  const Eigen::Vector3d size(0.05, 0.04, 0.12);
  SurfaceOptions o = Dense();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  o.X_CO.linear() = R;
  const auto cloud = Prepare(testutil::SampleBox(size, o));
  ASSERT_TRUE(cloud);
  const GripperSpec spec;
  SynthesisOptions so;
  so.tangent_fraction = 0;  // paper §2.3 cross-section slices only (tangent slices: pipeline_test)
  so.num_candidates = 400;
  const auto grasps = SynthesizeGrasps(*cloud, spec, so);
  ASSERT_GT(grasps.size(), 200u);
  ExpectWellFormed(*cloud, grasps, spec, so);
  std::size_t aligned = 0;
  const double voxel = cloud->voxel_size_m;
  for (const Grasp& g : grasps) {
    const double spread = g.width_m - so.width_margin_m;
    EXPECT_LE(spread, testutil::BoxWidthAlong(size, R, g.closing()) + voxel);
    for (int k = 0; k < 3; ++k) {
      if (std::abs(g.closing().dot(R.col(k))) > 0.999) {
        ++aligned;
        EXPECT_NEAR(spread, size[k], voxel) << "grasp " << g.id << " closing along box axis " << k;
      }
    }
  }
  EXPECT_GT(aligned, grasps.size() / 5);
}

TEST(SynthesisTest, ObjectsWiderThanTheGripperGiveNoCandidates) {
  const auto cloud = Prepare(testutil::SampleSphere(0.05, Dense()));  // 10 cm > 8.5 cm opening
  ASSERT_TRUE(cloud);
  SynthesisOptions so;
  so.tangent_fraction = 0;  // paper §2.3 cross-section slices only (tangent slices: pipeline_test)
  so.num_candidates = 200;
  SynthesisStats stats;
  const auto grasps = SynthesizeGrasps(*cloud, GripperSpec{}, so, &stats);
  EXPECT_TRUE(grasps.empty());
  EXPECT_EQ(stats.sampled, 200u);
  EXPECT_EQ(stats.too_wide, 200u);

  // A wider gripper takes them, with width = diameter + margin.
  GripperSpec wide;
  wide.max_width_m = 0.15;
  const auto ok = SynthesizeGrasps(*cloud, wide, so, &stats);
  EXPECT_EQ(ok.size(), 200u);
  EXPECT_EQ(stats.too_wide, 0u);
  for (const Grasp& g : ok) EXPECT_NEAR(g.width_m, 0.1 + so.width_margin_m, cloud->voxel_size_m);
}

TEST(SynthesisTest, SameSeedSameGraspsDifferentSeedDifferentGrasps) {
  const auto cloud = Prepare(testutil::SampleCylinder(0.03, 0.12, true, Dense()));
  ASSERT_TRUE(cloud);
  SynthesisOptions so;
  so.tangent_fraction = 0;  // paper §2.3 cross-section slices only (tangent slices: pipeline_test)
  so.num_candidates = 200;
  so.seed = 42;
  const auto a = SynthesizeGrasps(*cloud, GripperSpec{}, so);
  const auto b = SynthesizeGrasps(*cloud, GripperSpec{}, so);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, b[i].id);
    EXPECT_EQ(a[i].position, b[i].position);
    EXPECT_EQ(a[i].rotation, b[i].rotation);
    EXPECT_EQ(a[i].width_m, b[i].width_m);
  }
  // Threads do not change the answer.
  so.num_threads = 2;
  const auto threaded = SynthesizeGrasps(*cloud, GripperSpec{}, so);
  ASSERT_EQ(threaded.size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(threaded[i].position, a[i].position);
  // Candidate i does not depend on how many were asked for.
  so.num_candidates = 50;
  const auto prefix = SynthesizeGrasps(*cloud, GripperSpec{}, so);
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    EXPECT_EQ(prefix[i].id, a[i].id);
    EXPECT_EQ(prefix[i].position, a[i].position);
  }
  so.num_candidates = 200;
  so.num_threads = 1;
  so.seed = 43;
  const auto c = SynthesizeGrasps(*cloud, GripperSpec{}, so);
  std::size_t same = 0;
  for (const Grasp& x : c) {
    for (const Grasp& y : a) same += x.position.isApprox(y.position, 1e-12);
  }
  EXPECT_LT(same, 5u);
}

TEST(SynthesisTest, PlanesVaryWithTheSeed) {
  // The random tangent gives both side grasps (closing across the axis) and grasps along the
  // axis of an upright cylinder.
  const auto cloud = Prepare(testutil::SampleCylinder(0.03, 0.06, true, Dense()));
  ASSERT_TRUE(cloud);
  SynthesisOptions so;
  so.tangent_fraction = 0;  // paper §2.3 cross-section slices only (tangent slices: pipeline_test)
  so.num_candidates = 300;
  const auto grasps = SynthesizeGrasps(*cloud, GripperSpec{}, so);
  std::size_t vertical_approach = 0, horizontal_approach = 0;
  for (const Grasp& g : grasps) {
    vertical_approach += std::abs(g.approach().z()) > 0.99;
    horizontal_approach += std::abs(g.approach().z()) < 0.01;
  }
  EXPECT_GT(vertical_approach, 10u);
  EXPECT_GT(horizontal_approach, 10u);
}

TEST(SynthesisTest, PartialViewAndEmptyInputs) {
  SurfaceOptions o = Dense();
  o.X_CO.translation() = Eigen::Vector3d(0, 0, 0.5);
  o.visible_from = Eigen::Vector3d::Zero();
  const auto cloud = Prepare(testutil::SampleCup(testutil::CupShape{0.03, 0.09, 0.004, true}, o));
  ASSERT_TRUE(cloud);
  SynthesisOptions so;
  so.tangent_fraction = 0;  // paper §2.3 cross-section slices only (tangent slices: pipeline_test)
  so.num_candidates = 100;
  const auto grasps = SynthesizeGrasps(*cloud, GripperSpec{}, so);
  EXPECT_GT(grasps.size(), 20u);
  ExpectWellFormed(*cloud, grasps, GripperSpec{}, so);

  so.num_candidates = 0;
  EXPECT_TRUE(SynthesizeGrasps(*cloud, GripperSpec{}, so).empty());
  PreparedCloud empty;
  so.num_candidates = 10;
  EXPECT_TRUE(SynthesizeGrasps(empty, GripperSpec{}, so).empty());
}

}  // namespace
}  // namespace grasp

namespace grasp {
namespace {

// Levelling (synthesizer.cc): a plane no candidate comes near changes nothing; on a rod lying on
// the plane, a levelled candidate approaches straight down, closes parallel to the plane, and
// stops its fingertips at the clearance (or at the paper's random height, if that is higher).
TEST(SynthesisLevellingTest, FarPlaneChangesNothingAndNearPlaneLevelsTopDown) {
  const GripperSpec spec;
  SurfaceOptions o = Dense(7);
  o.X_CO = Eigen::Translation3d(0, 0, 0.008) * Eigen::AngleAxisd(0.5 * 3.14159265358979, Eigen::Vector3d::UnitY());
  o.visible_from = Eigen::Vector3d(0.0, -0.3, 0.5);
  const auto cloud = Prepare(testutil::SampleCylinder(0.008, 0.12, /*caps=*/false, o));
  ASSERT_TRUE(cloud);
  SynthesisOptions so;
  so.num_candidates = 300;
  so.seed = 11;
  const std::vector<Grasp> plain = SynthesizeGrasps(*cloud, spec, so);

  SynthesisOptions far = so;
  far.support_plane = Plane{Eigen::Vector3d::UnitZ(), 1.0};  // z = -1 m
  SynthesisStats far_stats;
  const std::vector<Grasp> same = SynthesizeGrasps(*cloud, spec, far, &far_stats);
  EXPECT_EQ(far_stats.levelled, 0u);
  ASSERT_EQ(same.size(), plain.size());
  for (std::size_t k = 0; k < plain.size(); ++k) {
    EXPECT_EQ(same[k].id, plain[k].id);
    EXPECT_EQ(same[k].position, plain[k].position);
    EXPECT_EQ(same[k].rotation, plain[k].rotation);
  }

  SynthesisOptions near = so;
  near.support_plane = Plane{Eigen::Vector3d(0, 0, 2.0), 0.0};  // z = 0, normal not unit on purpose
  SynthesisStats near_stats;
  const std::vector<Grasp> levelled = SynthesizeGrasps(*cloud, spec, near, &near_stats);
  EXPECT_GT(near_stats.levelled, plain.size() / 4);
  std::size_t seen = 0;
  double x_min = 1.0, x_max = -1.0;
  for (const Grasp& g : levelled) {
    SliceInfo info;
    ASSERT_TRUE(SynthesizeCandidate(*cloud, spec, near, g.id, &info).has_value());
    if (!info.levelled) continue;
    ++seen;
    ASSERT_TRUE(ValidateGrasp(g, 1e-9).ok());
    EXPECT_NEAR(g.approach().z(), -1.0, 1e-9);
    EXPECT_NEAR(g.closing().z(), 0.0, 1e-9);
    // Across the rod (axis x): the spread is the diameter seen from above, at most 16 mm.
    EXPECT_LT(std::abs(g.closing().x()), 0.3);
    EXPECT_LE(info.spread_m, 0.016 + 0.002);
    const double tip_z = (g.position + 0.5 * spec.finger_length_m * g.approach()).z();
    const double sample_z = cloud->cloud.points[info.sample].z();
    EXPECT_NEAR(tip_z, sample_z - info.height_m, 1e-6);
    EXPECT_GE(tip_z, near.support_clearance_m - 1e-9);
    // The pads stay at the sample along the rod (the finger-width window, synthesizer.cc).
    const Eigen::Vector3d sample = cloud->cloud.points[info.sample].cast<double>();
    EXPECT_LE(std::abs(g.axis().dot(g.position - sample)), 0.5 * spec.finger_width_m + 1e-6) << "grasp " << g.id;
    x_min = std::min(x_min, g.position.x());
    x_max = std::max(x_max, g.position.x());
  }
  EXPECT_EQ(seen, near_stats.levelled);
  // Spread along the whole rod (12 cm), not centred on the middle of what lies within reach.
  EXPECT_GT(x_max - x_min, 0.6 * 0.12);
}

}  // namespace
}  // namespace grasp
