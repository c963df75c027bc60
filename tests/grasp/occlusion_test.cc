// OcclusionMap (space hidden behind the observed surface) and its use as an obstacle in
// CollisionChecker / PlanGrasps: hand-built walls and grasps whose expected verdict is known,
// and the real sensor clouds of tests/data.

#include "grasp/collision/occlusion_map.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "grasp/collision/collision_checker.h"
#include "grasp/gripper.h"
#include "grasp/io/cloud_io.h"
#include "grasp/pipeline.h"
#include "tests/util/analytic_clouds.h"
#include "tests/util/grasp_checks.h"

namespace grasp {
namespace {

using testutil::MakeGrasp;

// A 10 x 10 cm wall of points at z = 0.5 m in front of a camera at the origin (1 mm spacing).
PointCloud Wall() {
  PointCloud c;
  for (int i = -50; i <= 50; ++i) {
    for (int j = -50; j <= 50; ++j) c.points.emplace_back(0.001f * i, 0.001f * j, 0.5f);
  }
  c.viewpoint = Eigen::Vector3f::Zero();
  return c;
}

std::unique_ptr<PreparedCloud> Prepare(const PointCloud& cloud) {
  PreprocessOptions o;  // 3 mm voxels, normals toward the viewpoint
  absl::StatusOr<std::unique_ptr<PreparedCloud>> p = Preprocess(cloud, o);
  EXPECT_TRUE(p.ok()) << p.status();
  return p.ok() ? *std::move(p) : nullptr;
}

TEST(OcclusionMapTest, PointsBehindTheWallAreOccludedOthersAreNot) {
  const auto wall = Prepare(Wall());
  ASSERT_NE(wall, nullptr);
  const OcclusionMap map(*wall);
  ASSERT_FALSE(map.empty());
  EXPECT_NEAR(map.options().surface_margin_m, 0.006, 1e-12);  // two voxels
  EXPECT_TRUE(map.Occluded({0.0, 0.0, 0.55}));                // 5 cm behind the wall
  EXPECT_TRUE(map.Occluded({0.04, -0.04, 0.60}));             // near a corner, on a ray through the wall
  EXPECT_NEAR(map.DepthBehindSurface({0.0, 0.0, 0.55}), 0.05, 0.002);
  EXPECT_FALSE(map.Occluded({0.0, 0.0, 0.45}));   // in front of it
  EXPECT_FALSE(map.Occluded({0.0, 0.0, 0.503}));  // within the surface margin
  EXPECT_FALSE(map.Occluded({0.12, 0.0, 0.55}));  // beside it: the ray misses the wall
  EXPECT_FALSE(map.Occluded({0.0, 0.0, -0.55}));  // behind the camera
  EXPECT_TRUE(std::isnan(map.DepthBehindSurface({0.3, 0.0, 0.5})));
}

TEST(OcclusionMapTest, MaxDepthLimitsTheShadow) {
  const auto wall = Prepare(Wall());
  ASSERT_NE(wall, nullptr);
  OcclusionMapOptions o;
  o.max_depth_m = 0.02;
  const OcclusionMap map(*wall, o);
  EXPECT_TRUE(map.Occluded({0.0, 0.0, 0.515}));
  EXPECT_FALSE(map.Occluded({0.0, 0.0, 0.55}));
}

TEST(OcclusionMapTest, ViewpointAmongThePointsGivesAnEmptyMap) {
  PointCloud c = Wall();
  c.viewpoint = Eigen::Vector3f(0.0f, 0.0f, 0.5f);
  const auto wall = Prepare(c);
  ASSERT_NE(wall, nullptr);
  const OcclusionMap map(*wall);
  EXPECT_TRUE(map.empty());
  EXPECT_FALSE(map.Occluded({0.0, 0.0, 0.55}));
  EXPECT_EQ(map.OccludedFraction({{0.0, 0.0, 0.55}, Eigen::Matrix3d::Identity(), {0.02, 0.02, 0.02}}, 0.004), 0.0);
}

TEST(OcclusionMapTest, FractionOfABoxHalfBehindTheWallEdge) {
  const auto wall = Prepare(Wall());
  ASSERT_NE(wall, nullptr);
  const OcclusionMap map(*wall);
  // x in [0.03, 0.07] at z = 0.6: the wall's edge x = 0.05 at z = 0.5 shadows x < 0.06 at z = 0.6.
  const OrientedBox box{{0.05, 0.0, 0.6}, Eigen::Matrix3d::Identity(), {0.04, 0.02, 0.01}};
  const double f = map.OccludedFraction(box, 0.002);
  EXPECT_GT(f, 0.6);
  EXPECT_LT(f, 0.85);  // 0.75 at 1.5 mm dilation of the edge
  // Early stop: more than the allowed share, counting stops (result still above it).
  EXPECT_GT(map.OccludedFraction(box, 0.002, 0.1), 0.1);
  EXPECT_EQ(map.OccludedFraction({{0.0, 0.0, 0.4}, Eigen::Matrix3d::Identity(), {0.02, 0.02, 0.02}}, 0.002), 0.0);
}

// The box's fraction steps the samples' camera coordinates and compares squared ranges; it must
// agree with counting Occluded() at the same sample centres (up to a sample or two that sit on a
// pixel or depth boundary), on a real view and random boxes around the object.
int BruteForceOccluded(const OcclusionMap& map, const OrientedBox& box, double step_m, int* total) {
  int n[3];
  for (int k = 0; k < 3; ++k) n[k] = std::max(2, static_cast<int>(std::ceil(box.size[k] / step_m)));
  *total = n[0] * n[1] * n[2];
  int occluded = 0;
  for (int i = 0; i < n[0]; ++i) {
    for (int j = 0; j < n[1]; ++j) {
      for (int l = 0; l < n[2]; ++l) {
        const Eigen::Vector3d local(((i + 0.5) / n[0] - 0.5) * box.size.x(), ((j + 0.5) / n[1] - 0.5) * box.size.y(),
                                    ((l + 0.5) / n[2] - 0.5) * box.size.z());
        occluded += map.Occluded(box.center + box.rotation * local);
      }
    }
  }
  return occluded;
}

TEST(OcclusionMapTest, BoxFractionMatchesPerSampleCountOnARealView) {
  absl::StatusOr<PointCloud> cloud = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/table_mug.pcd");
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  PreprocessOptions po;
  po.remove_table_plane = true;
  absl::StatusOr<std::unique_ptr<PreparedCloud>> prepared = Preprocess(*cloud, po);
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  const std::vector<Eigen::Vector3f>& pts = (*prepared)->cloud.points;
  ASSERT_GT(pts.size(), 100u);
  for (const double max_depth : {0.0, 0.03}) {
    OcclusionMapOptions o;
    o.max_depth_m = max_depth;
    const OcclusionMap map(**prepared, o);
    ASSERT_FALSE(map.empty());
    std::mt19937 rng(3);
    std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
    std::uniform_real_distribution<double> offset(-0.05, 0.05), extent(0.005, 0.08);
    int boxes_with_shadow = 0, boxes_in_the_clear = 0, mismatched_samples = 0, samples = 0;
    for (int b = 0; b < 300; ++b) {
      OrientedBox box;
      box.center = pts[pick(rng)].cast<double>() + Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
      box.rotation = Eigen::Quaterniond(Eigen::Vector4d(offset(rng), offset(rng), offset(rng), offset(rng)).normalized())
                         .toRotationMatrix();
      box.size = {extent(rng), extent(rng), extent(rng)};
      int total = 0;
      const int expected = BruteForceOccluded(map, box, 0.0045, &total);
      const double fraction = map.OccludedFraction(box, 0.0045);
      const int got = static_cast<int>(std::lround(fraction * total));
      EXPECT_LE(std::abs(got - expected), 2) << "box " << b << ": " << got << " vs " << expected << " of " << total;
      mismatched_samples += std::abs(got - expected);
      samples += total;
      boxes_with_shadow += expected > 0;
      boxes_in_the_clear += expected == 0;
      // The early stop reports more than the allowed share exactly when the full count does.
      EXPECT_EQ(map.OccludedFraction(box, 0.0045, 0.05) > 0.05, fraction > 0.05) << "box " << b;
    }
    EXPECT_GT(boxes_with_shadow, 30) << "max_depth " << max_depth;  // the test sees both verdicts
    EXPECT_GT(boxes_in_the_clear, 30) << "max_depth " << max_depth;
    EXPECT_LE(mismatched_samples, samples / 10000) << "max_depth " << max_depth;
  }
}

// A cylinder (r = 3 cm, h = 15 cm, axis z) seen from +x: only its front half is in the cloud.
struct SeenCylinder {
  std::unique_ptr<PreparedCloud> cloud;
  GripperSpec spec;
};
SeenCylinder CylinderSeenFromX() {
  testutil::SurfaceOptions so;
  so.num_points = 20000;
  so.seed = 5;
  so.visible_from = Eigen::Vector3d(0.5, 0.0, 0.0);
  return {Prepare(testutil::SampleCylinder(0.03, 0.15, true, so)), GripperSpec{}};
}

TEST(OcclusionCollisionTest, FingerBehindTheSeenShellIsRejectedSideGraspIsKept) {
  SeenCylinder c = CylinderSeenFromX();
  ASSERT_NE(c.cloud, nullptr);
  CollisionOptions on, off;
  on.occluded_as_obstacle = true;
  off.occluded_as_obstacle = false;
  on.require_grip = off.require_grip = false;  // the occlusion rule alone
  const CollisionChecker with(*c.cloud, Scene{}, c.spec, on), without(*c.cloud, Scene{}, c.spec, off);
  // Pinches the seen front wall (x = 0.03) near the top (z = 0.075) from above, closing along the
  // view ray: the far finger (x in [0, 0.02], down to z = 0.038) is inside the real cylinder,
  // where the cloud has no points; the palm stays above the top.
  const Grasp pinch = MakeGrasp({0.03, 0.0, 0.058}, Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ(), 0.02);
  EXPECT_EQ(without.Check(pinch), RejectReason::kOk);
  EXPECT_EQ(with.Check(pinch), RejectReason::kCollidesWithCloud);
  EXPECT_GT(with.OccludedFraction(pinch), 0.3);  // z in [0.038, 0.075] of [0.038, 0.128]
  // From the camera's side, closing across the diameter: the fingers pass beside the silhouette.
  // (Position x = 13 mm: the palm, behind the 4 cm fingers, starts at x = 33 mm, clear of the front.)
  const Grasp side = MakeGrasp({0.013, 0.0, 0.0}, Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX(), 0.075);
  EXPECT_EQ(without.Check(side), RejectReason::kOk);
  EXPECT_EQ(with.Check(side), RejectReason::kOk);
  EXPECT_LE(with.OccludedFraction(side), on.max_occluded_fraction);
  // The same grasp from behind: the palm sweeps through the unseen back half.
  const Grasp behind = MakeGrasp({-0.013, 0.0, 0.0}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), 0.075);
  EXPECT_EQ(without.Check(behind), RejectReason::kOk);
  EXPECT_EQ(with.Check(behind), RejectReason::kCollidesWithCloud);
}

PlanOptions Options(std::uint64_t seed, bool occlusion) {
  PlanOptions o;
  o.synthesis.seed = o.preprocess.seed = o.features.seed = seed;
  o.synthesis.num_candidates = 400;
  o.max_grasps = 0;
  o.compute_features = o.compute_metrics = false;
  o.collision.occluded_as_obstacle = occlusion;
  o.collision.require_grip = false;  // the occlusion rule alone (grip_check_test.cc tests the other)
  return o;
}

// Share of grasps whose palm comes from behind the object (approach . view ray < -0.5).
double FromBehind(const PlanResult& plan, const Eigen::Vector3d& viewpoint) {
  int n = 0;
  for (const PlannedGrasp& g : plan.grasps) n += g.grasp.approach().dot((g.grasp.position - viewpoint).normalized()) < -0.5;
  return plan.grasps.empty() ? 0.0 : static_cast<double>(n) / plan.grasps.size();
}

// table_mug.pcd: a Kinect view in the sensor frame, viewpoint at the origin.
TEST(OcclusionPlanTest, RealMugKeepsASubsetWithNoGraspFromBehind) {
  absl::StatusOr<PointCloud> cloud = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/table_mug.pcd");
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  PlanOptions on = Options(11, true), off = Options(11, false);
  on.preprocess.remove_table_plane = off.preprocess.remove_table_plane = true;
  const GripperSpec spec;
  absl::StatusOr<PlanResult> with = PlanGrasps(*cloud, Scene{}, spec, on);
  absl::StatusOr<PlanResult> without = PlanGrasps(*cloud, Scene{}, spec, off);
  ASSERT_TRUE(with.ok() && without.ok());
  EXPECT_EQ(with->candidates_synthesized, without->candidates_synthesized);
  std::set<std::uint32_t> kept;
  for (const PlannedGrasp& g : without->grasps) kept.insert(g.grasp.id);
  for (const PlannedGrasp& g : with->grasps) EXPECT_TRUE(kept.count(g.grasp.id)) << "grasp " << g.grasp.id;
  EXPECT_LT(with->grasps.size(), without->grasps.size());
  EXPECT_GT(with->grasps.size(), 0u);
  // Rejections are reported as cloud collisions; the counts still add up. A grasp the rule
  // rejects can leave a candidate that repeated it (grasp/synthesis/duplicates.h) in the answer.
  EXPECT_EQ(with->rejected_cloud_collision + with->rejected_duplicate + with->grasps.size(),
            without->rejected_cloud_collision + without->rejected_duplicate + without->grasps.size());
  EXPECT_GT(with->rejected_cloud_collision, without->rejected_cloud_collision);
  const Eigen::Vector3d viewpoint = cloud->viewpoint.cast<double>();
  EXPECT_GT(FromBehind(*without, viewpoint), 0.0);
  EXPECT_EQ(FromBehind(*with, viewpoint), 0.0);
  absl::StatusOr<std::unique_ptr<PreparedCloud>> prepared = Preprocess(*cloud, on.preprocess);
  ASSERT_TRUE(prepared.ok());
  const CollisionChecker checker(**prepared, Scene{}, spec, on.collision);
  // Each kept grasp carries its occluded share (PlannedGrasp::occluded_fraction) and approach
  // clearance; on this view
  // some approaches pass through hidden space under the rule's bound and some through none.
  int seen = 0, partly_hidden = 0;
  for (const PlannedGrasp& g : with->grasps) {
    EXPECT_LE(checker.OccludedFraction(g.grasp), on.collision.max_occluded_fraction);
    EXPECT_EQ(g.occluded_fraction, checker.OccludedFraction(g.grasp)) << "grasp " << g.grasp.id;
    EXPECT_EQ(g.approach_clearance_m, checker.ApproachClearance(g.grasp, kApproachClearanceCapM)) << "grasp " << g.grasp.id;
    ++(g.occluded_fraction == 0.0 ? seen : partly_hidden);
  }
  EXPECT_GT(seen, 0);
  EXPECT_GT(partly_hidden, 0);
}

// krylon.pcd is segmented and centred on the origin, with no VIEWPOINT: the default viewpoint
// (0, 0, 0) lies among its points, so nothing is occluded and the answer does not change.
TEST(OcclusionPlanTest, CloudWithoutAUsableViewpointIsUnchanged) {
  absl::StatusOr<PointCloud> cloud = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/krylon.pcd");
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  absl::StatusOr<PlanResult> with = PlanGrasps(*cloud, Scene{}, GripperSpec{}, Options(11, true));
  absl::StatusOr<PlanResult> without = PlanGrasps(*cloud, Scene{}, GripperSpec{}, Options(11, false));
  ASSERT_TRUE(with.ok() && without.ok());
  ASSERT_EQ(with->grasps.size(), without->grasps.size());
  ASSERT_GT(with->grasps.size(), 0u);
  for (std::size_t i = 0; i < with->grasps.size(); ++i) EXPECT_EQ(with->grasps[i].grasp.id, without->grasps[i].grasp.id);
}

}  // namespace
}  // namespace grasp
