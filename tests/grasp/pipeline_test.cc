// PlanGrasps / EvaluateGrasps end to end on analytic and real clouds. Collision-freedom is
// checked independently of FCL and the kd-tree: brute force over the prepared points with
// MakeGripperBoxes/BoxContains (tests/util/grasp_checks.h).

#include "grasp/pipeline.h"

#include <algorithm>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "grasp/gripper.h"
#include "grasp/io/cloud_io.h"
#include "tests/util/analytic_clouds.h"
#include "tests/util/grasp_checks.h"

namespace grasp {
namespace {

using testutil::PointsInClosingRegion;
using testutil::PointsInsideGripper;

PlanOptions DefaultOptions(std::uint64_t seed, int candidates = 300) {
  PlanOptions o;
  o.synthesis.seed = seed;
  o.synthesis.num_candidates = candidates;
  o.preprocess.seed = seed;
  o.features.seed = seed;
  o.max_grasps = 0;
  return o;
}

// The prepared points the pipeline collided against (Preprocess is deterministic).
std::vector<Eigen::Vector3f> PreparedPoints(const PointCloud& cloud, const PlanOptions& o) {
  absl::StatusOr<std::unique_ptr<PreparedCloud>> pc = Preprocess(cloud, o.preprocess);
  EXPECT_TRUE(pc.ok()) << pc.status();
  return pc.ok() ? (*pc)->cloud.points : std::vector<Eigen::Vector3f>{};
}

void ExpectCollisionFree(const PlanResult& plan, const std::vector<Eigen::Vector3f>& points, const GripperSpec& spec) {
  for (const PlannedGrasp& g : plan.grasps) {
    EXPECT_EQ(PointsInsideGripper(points, g.grasp, spec), 0u) << "grasp id " << g.grasp.id;
    EXPECT_EQ(testutil::PointsOnApproach(points, g.grasp, spec, CollisionOptions().open_clearance_m), 0u)
        << "grasp id " << g.grasp.id;
    EXPECT_GT(PointsInClosingRegion(points, g.grasp, spec), 0u) << "grasp id " << g.grasp.id;
    EXPECT_LE(g.grasp.width_m, spec.max_width_m + 1e-9);
    EXPECT_TRUE(ValidateGrasp(g.grasp).ok());
  }
}

struct Solid {
  std::string name;
  PointCloud cloud;
};

std::vector<Solid> AnalyticSolids() {
  testutil::SurfaceOptions so;
  so.num_points = 5000;
  so.seed = 3;
  return {{"cylinder", testutil::SampleCylinder(0.03, 0.15, true, so)},
          {"box", testutil::SampleBox(Eigen::Vector3d(0.05, 0.04, 0.12), so)},
          {"sphere", testutil::SampleSphere(0.03, so)}};
}

TEST(PipelineTest, AnalyticSolidsGiveCollisionFreeOrderedDescribedGrasps) {
  const GripperSpec spec;
  for (const Solid& s : AnalyticSolids()) {
    SCOPED_TRACE(s.name);
    const PlanOptions o = DefaultOptions(7);
    absl::StatusOr<PlanResult> plan = PlanGrasps(s.cloud, Scene{}, spec, o);
    ASSERT_TRUE(plan.ok()) << plan.status();
    ASSERT_FALSE(plan->grasps.empty());
    ExpectCollisionFree(*plan, PreparedPoints(s.cloud, o), spec);
    // Every synthesized candidate is either kept or counted under one reason.
    EXPECT_EQ(plan->candidates_synthesized, plan->grasps.size() + plan->rejected_cloud_collision +
                                                plan->rejected_scene_collision + plan->rejected_too_wide +
                                                plan->rejected_empty + plan->rejected_duplicate);
    for (std::size_t i = 1; i < plan->grasps.size(); ++i) {
      EXPECT_GE(plan->grasps[i - 1].geometric_score, plan->grasps[i].geometric_score);
    }
    for (const PlannedGrasp& g : plan->grasps) {
      EXPECT_GE(g.geometric_score, 0.0);
      EXPECT_LE(g.geometric_score, 1.0);
    }
    EXPECT_EQ(plan->features.rows(), static_cast<Eigen::Index>(plan->grasps.size()));
    EXPECT_EQ(plan->features.cols(), static_cast<Eigen::Index>(FeatureNames().size()));
    EXPECT_EQ(plan->metrics.rows(), static_cast<Eigen::Index>(plan->grasps.size()));
    EXPECT_EQ(plan->metrics.cols(), static_cast<Eigen::Index>(QualityMetricNames().size()));
    EXPECT_TRUE(plan->features.allFinite());
    EXPECT_TRUE(plan->metrics.allFinite());
  }
}

TEST(PipelineTest, SameSeedIdenticalDifferentSeedDifferent) {
  const GripperSpec spec;
  const PointCloud cloud = AnalyticSolids()[0].cloud;
  auto run = [&](std::uint64_t seed) {
    absl::StatusOr<PlanResult> r = PlanGrasps(cloud, Scene{}, spec, DefaultOptions(seed));
    EXPECT_TRUE(r.ok());
    return *std::move(r);
  };
  const PlanResult a = run(11), b = run(11), c = run(12);
  ASSERT_EQ(a.grasps.size(), b.grasps.size());
  for (std::size_t i = 0; i < a.grasps.size(); ++i) {
    EXPECT_EQ(a.grasps[i].grasp.id, b.grasps[i].grasp.id);
    EXPECT_EQ(a.grasps[i].grasp.position, b.grasps[i].grasp.position);
    EXPECT_EQ(a.grasps[i].grasp.rotation, b.grasps[i].grasp.rotation);
    EXPECT_EQ(a.grasps[i].geometric_score, b.grasps[i].geometric_score);
  }
  EXPECT_EQ(a.features, b.features);
  EXPECT_EQ(a.metrics, b.metrics);
  bool differs = a.grasps.size() != c.grasps.size();
  for (std::size_t i = 0; !differs && i < a.grasps.size(); ++i) {
    differs = a.grasps[i].grasp.position != c.grasps[i].grasp.position;
  }
  EXPECT_TRUE(differs);
}

TEST(PipelineTest, ThreadsDoNotChangeTheAnswer) {
  const GripperSpec spec;
  const PointCloud cloud = AnalyticSolids()[1].cloud;
  PlanOptions serial = DefaultOptions(5), parallel = DefaultOptions(5);
  parallel.synthesis.num_threads = 2;
  parallel.preprocess.num_threads = 2;
  absl::StatusOr<PlanResult> a = PlanGrasps(cloud, Scene{}, spec, serial);
  absl::StatusOr<PlanResult> b = PlanGrasps(cloud, Scene{}, spec, parallel);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->grasps.size(), b->grasps.size());
  for (std::size_t i = 0; i < a->grasps.size(); ++i) EXPECT_EQ(a->grasps[i].grasp.id, b->grasps[i].grasp.id);
  EXPECT_EQ(a->features, b->features);
}

TEST(PipelineTest, MaxGraspsKeepsTheBestPrefix) {
  const GripperSpec spec;
  const PointCloud cloud = AnalyticSolids()[0].cloud;
  PlanOptions all = DefaultOptions(9), top = DefaultOptions(9);
  top.max_grasps = 5;
  absl::StatusOr<PlanResult> a = PlanGrasps(cloud, Scene{}, spec, all);
  absl::StatusOr<PlanResult> b = PlanGrasps(cloud, Scene{}, spec, top);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_GT(a->grasps.size(), 5u);
  ASSERT_EQ(b->grasps.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(a->grasps[i].grasp.id, b->grasps[i].grasp.id);
    EXPECT_EQ(a->features.row(i), b->features.row(i));
  }
}

TEST(PipelineTest, SceneBoxAndTableAreNeverPenetrated) {
  const GripperSpec spec;
  testutil::SurfaceOptions so;
  so.num_points = 4000;
  // A box standing on the table z = 0, and an obstacle box beside it.
  so.X_CO.translation() = Eigen::Vector3d(0, 0, 0.06);
  const PointCloud cloud = testutil::SampleBox(Eigen::Vector3d(0.05, 0.05, 0.12), so);
  Scene scene;
  scene.table = Plane{Eigen::Vector3d::UnitZ(), 0.0};
  OrientedBox wall;
  wall.center = Eigen::Vector3d(0.08, 0, 0.06);
  wall.size = Eigen::Vector3d(0.02, 0.3, 0.3);
  scene.boxes.push_back(wall);
  const PlanOptions o = DefaultOptions(4, 500);
  absl::StatusOr<PlanResult> plan = PlanGrasps(cloud, scene, spec, o);
  ASSERT_TRUE(plan.ok()) << plan.status();
  ASSERT_FALSE(plan->grasps.empty());
  EXPECT_GT(plan->rejected_scene_collision, 0u);
  for (const PlannedGrasp& g : plan->grasps) {
    // The swept hand, checked through sampled poses, and every corner of the final boxes above
    // the table and outside the wall (boxes are convex, so checking the corners against the
    // half-space is exact; against the wall it is a necessary condition).
    const GripperBoxes boxes = MakeGripperBoxes(g.grasp, spec);
    for (const OrientedBox* part : {&boxes.palm, &boxes.left_finger, &boxes.right_finger}) {
      for (const Eigen::Vector3d& corner : BoxCorners(*part)) {
        EXPECT_GT(corner.z(), -1e-9) << "grasp " << g.grasp.id;
        EXPECT_FALSE(BoxContains(wall, corner)) << "grasp " << g.grasp.id;
      }
    }
  }
}

TEST(PipelineTest, RealCloudsGiveCollisionFreeGrasps) {
  const GripperSpec spec;
  for (const char* name : {"krylon.pcd", "table_mug.pcd"}) {
    SCOPED_TRACE(name);
    absl::StatusOr<PointCloud> cloud = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/" + name);
    ASSERT_TRUE(cloud.ok()) << cloud.status();
    PlanOptions o = DefaultOptions(1, 300);
    o.preprocess.remove_table_plane = std::string(name) == "table_mug.pcd";
    absl::StatusOr<PlanResult> plan = PlanGrasps(*cloud, Scene{}, spec, o);
    ASSERT_TRUE(plan.ok()) << plan.status();
    EXPECT_GE(plan->grasps.size(), 10u);
    ExpectCollisionFree(*plan, PreparedPoints(*cloud, o), spec);
  }
}

// Further synthesis rounds (PlanOptions::min_collision_free): round 1 is the one-round answer,
// later rounds continue the plane sequence, so the answer equals one round of the total count;
// they stop once enough candidates are collision-free or max_synthesis_rounds ran.
TEST(PipelineTest, FurtherSynthesisRoundsContinueThePlaneSequence) {
  absl::StatusOr<PointCloud> cloud = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/krylon.pcd");
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  const GripperSpec spec;
  PlanOptions one = DefaultOptions(4, 40);
  one.compute_features = one.compute_metrics = false;
  absl::StatusOr<PlanResult> first = PlanGrasps(*cloud, Scene{}, spec, one);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(first->synthesis_rounds, 1);
  const std::size_t kept_one_round = first->grasps.size();
  ASSERT_GT(kept_one_round, 0u);

  PlanOptions more = one;
  more.min_collision_free = static_cast<int>(kept_one_round) + 1;  // round 1 is short of it
  more.max_synthesis_rounds = 3;
  absl::StatusOr<PlanResult> rounds = PlanGrasps(*cloud, Scene{}, spec, more);
  ASSERT_TRUE(rounds.ok()) << rounds.status();
  EXPECT_GE(rounds->synthesis_rounds, 2);
  EXPECT_LE(rounds->synthesis_rounds, 3);
  EXPECT_GT(rounds->grasps.size(), kept_one_round);
  // The same as one round of rounds x 40 planes (ids 0 .. 40 rounds - 1, same seeds).
  PlanOptions total = one;
  total.synthesis.num_candidates = 40 * rounds->synthesis_rounds;
  absl::StatusOr<PlanResult> single = PlanGrasps(*cloud, Scene{}, spec, total);
  ASSERT_TRUE(single.ok());
  ASSERT_EQ(rounds->grasps.size(), single->grasps.size());
  for (std::size_t i = 0; i < single->grasps.size(); ++i) {
    EXPECT_EQ(rounds->grasps[i].grasp.id, single->grasps[i].grasp.id) << i;
    EXPECT_EQ(rounds->grasps[i].grasp.position, single->grasps[i].grasp.position) << i;
  }
  EXPECT_EQ(rounds->candidates_synthesized, single->candidates_synthesized);
  EXPECT_EQ(rounds->rejected_cloud_collision + rounds->rejected_empty + rounds->rejected_scene_collision +
                rounds->rejected_too_wide + rounds->rejected_duplicate + rounds->grasps.size(),
            single->rejected_cloud_collision + single->rejected_empty + single->rejected_scene_collision +
                single->rejected_too_wide + single->rejected_duplicate + single->grasps.size());
  // Every id of round 1 that survived is still there, unchanged.
  for (const PlannedGrasp& g : first->grasps) {
    const auto it = std::find_if(rounds->grasps.begin(), rounds->grasps.end(),
                                 [&](const PlannedGrasp& r) { return r.grasp.id == g.grasp.id; });
    ASSERT_NE(it, rounds->grasps.end()) << g.grasp.id;
    EXPECT_EQ(it->grasp.position, g.grasp.position);
  }
  // Enough after round 1: one round, the same answer as without the option.
  PlanOptions enough = one;
  enough.min_collision_free = static_cast<int>(kept_one_round);
  enough.max_synthesis_rounds = 3;
  absl::StatusOr<PlanResult> stopped = PlanGrasps(*cloud, Scene{}, spec, enough);
  ASSERT_TRUE(stopped.ok());
  EXPECT_EQ(stopped->synthesis_rounds, 1);
  EXPECT_EQ(stopped->grasps.size(), kept_one_round);
  // The round cap holds even when the target is out of reach.
  PlanOptions capped = one;
  capped.min_collision_free = 100000;
  capped.max_synthesis_rounds = 2;
  absl::StatusOr<PlanResult> two = PlanGrasps(*cloud, Scene{}, spec, capped);
  ASSERT_TRUE(two.ok());
  EXPECT_EQ(two->synthesis_rounds, 2);
}

TEST(PipelineTest, EvaluateAgreesWithPlanAndReportsCollisions) {
  const GripperSpec spec;
  const PointCloud cloud = AnalyticSolids()[0].cloud;  // cylinder r = 3 cm at the origin
  const PlanOptions o = DefaultOptions(2, 200);
  absl::StatusOr<PlanResult> plan = PlanGrasps(cloud, Scene{}, spec, o);
  ASSERT_TRUE(plan.ok());
  ASSERT_GE(plan->grasps.size(), 3u);
  std::vector<Grasp> grasps;
  for (int i = 0; i < 3; ++i) grasps.push_back(plan->grasps[i].grasp);
  // A grasp whose palm sits in the cylinder's middle, one too wide, one far from the object.
  grasps.push_back(testutil::MakeGrasp(Eigen::Vector3d(0, 0, 0.03), Eigen::Vector3d::UnitX(),
                                       Eigen::Vector3d::UnitZ(), 0.07));
  grasps.push_back(testutil::MakeGrasp(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d::UnitX(),
                                       -Eigen::Vector3d::UnitY(), 0.2));
  grasps.push_back(testutil::MakeGrasp(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d::UnitX(),
                                       -Eigen::Vector3d::UnitY(), 0.07));
  absl::StatusOr<EvaluateResult> ev = EvaluateGrasps(cloud, Scene{}, spec, grasps, o);
  ASSERT_TRUE(ev.ok()) << ev.status();
  ASSERT_EQ(ev->reasons.size(), grasps.size());
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(ev->reasons[i], RejectReason::kOk);
    EXPECT_DOUBLE_EQ(ev->geometric_scores[i], plan->grasps[i].geometric_score);
    EXPECT_TRUE(ev->features.row(i).isApprox(plan->features.row(i), 1e-12));
  }
  EXPECT_EQ(ev->reasons[3], RejectReason::kCollidesWithCloud);
  EXPECT_EQ(ev->reasons[4], RejectReason::kTooWide);
  EXPECT_EQ(ev->reasons[5], RejectReason::kEmptyClosingRegion);
  EXPECT_EQ(ev->features.rows(), 6);
}

// The approach check (CollisionOptions::check_approach): a grasp whose final pose is free but
// whose finger passes through a point on the way in (the point sits 3 cm behind the left
// finger along -approach) is rejected; without the check it is kept. The swept boxes contain
// every sampled pose of the motion.
TEST(PipelineTest, ApproachPathIsCollisionChecked) {
  const GripperSpec spec;
  PointCloud cloud = AnalyticSolids()[1].cloud;  // box 5 x 4 x 12 cm at the origin
  // Top grasp across the 5 cm side: closing x, approach -z, at the top face.
  const Grasp grasp = testutil::MakeGrasp(Eigen::Vector3d(0, 0, 0.055), Eigen::Vector3d::UnitX(),
                                          -Eigen::Vector3d::UnitZ(), 0.06);
  const GripperBoxes final_boxes = MakeGripperBoxes(grasp, spec);
  const Eigen::Vector3d behind_finger =
      final_boxes.left_finger.center - grasp.approach() * (0.5 * spec.finger_length_m + 0.03);
  cloud.points.push_back(behind_finger.cast<float>());
  if (!cloud.normals.empty()) cloud.normals.push_back(Eigen::Vector3f::UnitZ());
  PlanOptions o = DefaultOptions(1, 50);
  o.preprocess.voxel_size_m = 0.0;
  absl::StatusOr<EvaluateResult> with = EvaluateGrasps(cloud, Scene{}, spec, {grasp}, o);
  ASSERT_TRUE(with.ok()) << with.status();
  EXPECT_EQ(with->reasons[0], RejectReason::kCollidesWithCloud);
  o.collision.check_approach = false;
  absl::StatusOr<EvaluateResult> without = EvaluateGrasps(cloud, Scene{}, spec, {grasp}, o);
  ASSERT_TRUE(without.ok()) << without.status();
  EXPECT_EQ(without->reasons[0], RejectReason::kOk);

  const double clearance = CollisionOptions().open_clearance_m;
  const GripperBoxes swept = MakeSweptGripperBoxes(grasp, spec, clearance);
  EXPECT_TRUE(BoxContains(swept.left_finger, behind_finger));
  for (int i = 0; i <= 10; ++i) {
    Grasp g = grasp;
    g.width_m = std::min(grasp.width_m + 2 * clearance, spec.max_width_m);
    g.position = grasp.position - grasp.approach() * (spec.pre_grasp_distance_m * i / 10);
    const GripperBoxes b = MakeGripperBoxes(g, spec);
    for (const auto& [part, hull] : {std::pair{&b.palm, &swept.palm}, std::pair{&b.left_finger, &swept.left_finger},
                                     std::pair{&b.right_finger, &swept.right_finger}}) {
      for (const Eigen::Vector3d& corner : BoxCorners(*part)) EXPECT_TRUE(BoxContains(*hull, corner, 1e-12)) << i;
    }
  }
  for (const Eigen::Vector3d& corner : BoxCorners(final_boxes.left_finger)) {
    EXPECT_TRUE(BoxContains(swept.left_finger, corner, 1e-12));
  }
}

// metric_rows: metrics only for the selected rows, equal to the full computation there, NaN
// elsewhere; features and grasps unchanged; a selector that breaks its contract is INTERNAL.
TEST(PipelineTest, MetricRowSelectorComputesOnlyTheSelectedRows) {
  const PointCloud cloud = AnalyticSolids()[1].cloud;
  const PlanOptions full_options = DefaultOptions(5, 120);
  absl::StatusOr<PlanResult> full = PlanGrasps(cloud, Scene{}, GripperSpec{}, full_options);
  ASSERT_TRUE(full.ok()) << full.status();
  ASSERT_GE(full->grasps.size(), 6u);
  PlanOptions lazy_options = full_options;
  int calls = 0;
  lazy_options.metric_rows = [&](const Eigen::MatrixXd& features) -> absl::StatusOr<std::vector<int>> {
    ++calls;
    EXPECT_EQ(features.rows(), static_cast<Eigen::Index>(full->grasps.size()));
    std::vector<int> rows;
    for (int r = 1; r < features.rows(); r += 3) rows.push_back(r);
    return rows;
  };
  absl::StatusOr<PlanResult> lazy = PlanGrasps(cloud, Scene{}, GripperSpec{}, lazy_options);
  ASSERT_TRUE(lazy.ok()) << lazy.status();
  EXPECT_EQ(calls, 1);
  ASSERT_EQ(lazy->grasps.size(), full->grasps.size());
  EXPECT_EQ(lazy->features, full->features);
  ASSERT_EQ(lazy->metrics.rows(), full->metrics.rows());
  for (Eigen::Index r = 0; r < full->metrics.rows(); ++r) {
    if (r % 3 == 1) {
      EXPECT_EQ(lazy->metrics.row(r), full->metrics.row(r)) << r;
    } else {
      EXPECT_TRUE(lazy->metrics.row(r).array().isNaN().all()) << r;
    }
  }
  // Rows out of range or not ascending.
  for (const std::vector<int>& broken : {std::vector<int>{0, 99999}, std::vector<int>{2, 1}, std::vector<int>{-1}}) {
    PlanOptions bad = full_options;
    bad.metric_rows = [broken](const Eigen::MatrixXd&) -> absl::StatusOr<std::vector<int>> { return broken; };
    absl::StatusOr<PlanResult> r = PlanGrasps(cloud, Scene{}, GripperSpec{}, bad);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInternal);
    EXPECT_THAT(std::string(r.status().message()), testing::HasSubstr("metric row selector returned row"));
  }
  // A selector's error is the request's error.
  PlanOptions failing = full_options;
  failing.metric_rows = [](const Eigen::MatrixXd&) -> absl::StatusOr<std::vector<int>> {
    return absl::FailedPreconditionError("model says no");
  };
  EXPECT_EQ(PlanGrasps(cloud, Scene{}, GripperSpec{}, failing).status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST(PipelineTest, BadInputsAreInvalidArgument) {
  const GripperSpec spec;
  EXPECT_EQ(PlanGrasps(PointCloud{}, Scene{}, spec, DefaultOptions(1)).status().code(),
            absl::StatusCode::kInvalidArgument);
  PlanOptions negative = DefaultOptions(1);
  negative.max_grasps = -1;
  const absl::Status s = PlanGrasps(AnalyticSolids()[2].cloud, Scene{}, spec, negative).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), ::testing::HasSubstr("-1"));
  Grasp bad = testutil::MakeGrasp(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(), 0.05);
  bad.rotation(0, 0) = 2.0;
  const absl::Status e = EvaluateGrasps(AnalyticSolids()[2].cloud, Scene{}, spec, {bad}, DefaultOptions(1)).status();
  EXPECT_EQ(e.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(e.message()), ::testing::HasSubstr("grasps[0]"));
}

}  // namespace
}  // namespace grasp

namespace grasp {
namespace {

// A knife-like bar (20 x 2 x 1 cm) lying on the table z = 0, seen from above: cross-section
// slices all close vertically (through the table); tangent slices + the table retreat give top
// grasps across the bar, and so do the cross-section slices once levelled (synthesizer.cc).
TEST(PipelineTest, FlatBarOnATableGetsTopGraspsAcrossIt) {
  const GripperSpec spec;
  testutil::SurfaceOptions so;
  so.num_points = 6000;
  so.X_CO.translation() = Eigen::Vector3d(0, 0, 0.005);
  so.visible_from = Eigen::Vector3d(0.1, -0.2, 0.5);
  const PointCloud cloud = testutil::SampleBox(Eigen::Vector3d(0.20, 0.02, 0.01), so);
  Scene scene;
  scene.table = Plane{Eigen::Vector3d::UnitZ(), 0.0};
  PlanOptions paper_only = DefaultOptions(3, 400);
  paper_only.synthesis.tangent_fraction = 0.0;
  paper_only.level_to_table = false;
  absl::StatusOr<PlanResult> without = PlanGrasps(cloud, scene, spec, paper_only);
  ASSERT_TRUE(without.ok());
  EXPECT_EQ(without->candidates_levelled, 0u);
  PlanOptions retreat_only = DefaultOptions(3, 400);
  retreat_only.level_to_table = false;
  absl::StatusOr<PlanResult> retreated = PlanGrasps(cloud, scene, spec, retreat_only);
  ASSERT_TRUE(retreated.ok());
  EXPECT_GE(retreated->grasps.size(), 20u);
  EXPECT_GT(retreated->grasps.size(), 4 * without->grasps.size());
  paper_only.level_to_table = true;
  absl::StatusOr<PlanResult> levelled_paper = PlanGrasps(cloud, scene, spec, paper_only);
  ASSERT_TRUE(levelled_paper.ok());
  EXPECT_GT(levelled_paper->grasps.size(), 4 * without->grasps.size());
  EXPECT_GT(levelled_paper->candidates_levelled, levelled_paper->candidates_synthesized / 2);

  PlanOptions o = DefaultOptions(3, 400);
  absl::StatusOr<PlanResult> plan = PlanGrasps(cloud, scene, spec, o);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_GE(plan->grasps.size(), retreated->grasps.size());
  std::size_t across = 0;
  for (const PlannedGrasp& g : plan->grasps) {
    const GripperBoxes boxes = MakeGripperBoxes(g.grasp, spec);
    for (const OrientedBox* part : {&boxes.palm, &boxes.left_finger, &boxes.right_finger}) {
      for (const Eigen::Vector3d& corner : BoxCorners(*part)) EXPECT_GT(corner.z(), 0.0) << "grasp " << g.grasp.id;
    }
    if (g.grasp.approach().z() < -0.95 && std::abs(g.grasp.closing().y()) > 0.95) {
      ++across;
      EXPECT_NEAR(g.grasp.width_m - o.synthesis.width_margin_m, 0.02, 0.004);
    }
  }
  EXPECT_GE(across, plan->grasps.size() / 2);
  ExpectCollisionFree(*plan, PreparedPoints(cloud, o), spec);
}

// A pen-like rod (radius 6 mm, 14 cm, axis x) lying on the table z = 0, seen from the side at
// 45 degrees.
PointCloud RodLyingOnTheTable() {
  testutil::SurfaceOptions so;
  so.num_points = 8000;
  so.X_CO = Eigen::Translation3d(0, 0, 0.006) * Eigen::AngleAxisd(0.5 * 3.14159265358979, Eigen::Vector3d::UnitY());
  so.visible_from = Eigen::Vector3d(0.0, -0.4, 0.4);
  so.noise_stddev_m = 0.0005;
  return testutil::SampleCylinder(0.006, 0.14, /*caps=*/true, so);
}

// A pen-like rod (radius 6 mm, 14 cm) lying on the table, seen from the side at 45 degrees: the
// seen normals tilt away from the vertical, so the tangent candidates approach tilted, and
// retreating them along the approach moves them sideways off the rod. Levelled, they come
// straight down with the fingertips 2 mm above the table.
TEST(PipelineTest, LevellingGivesTopGraspsOnARodSeenFromTheSide) {
  const GripperSpec spec;
  const PointCloud cloud = RodLyingOnTheTable();
  Scene scene;
  scene.table = Plane{Eigen::Vector3d::UnitZ(), 0.0};
  PlanOptions off = DefaultOptions(5, 500);
  off.level_to_table = false;
  absl::StatusOr<PlanResult> before = PlanGrasps(cloud, scene, spec, off);
  ASSERT_TRUE(before.ok()) << before.status();
  PlanOptions on = DefaultOptions(5, 500);
  absl::StatusOr<PlanResult> after = PlanGrasps(cloud, scene, spec, on);
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_GT(after->candidates_levelled, 0u);
  EXPECT_GE(after->grasps.size(), 20u);
  EXPECT_GT(after->grasps.size(), 2 * before->grasps.size());
  std::size_t straight_down = 0;
  for (const PlannedGrasp& g : after->grasps) {
    if (g.grasp.approach().z() > -0.999) continue;
    ++straight_down;
    // Closing across the rod (its axis is x), clear of the table.
    EXPECT_LT(std::abs(g.grasp.closing().x()), 0.3) << "grasp " << g.grasp.id;
    const GripperBoxes boxes = MakeGripperBoxes(g.grasp, spec);
    for (const OrientedBox* part : {&boxes.palm, &boxes.left_finger, &boxes.right_finger}) {
      for (const Eigen::Vector3d& corner : BoxCorners(*part)) {
        EXPECT_GT(corner.z(), 0.0) << "grasp " << g.grasp.id;  // deepening may take it below the clearance
      }
    }
  }
  EXPECT_GE(straight_down, after->grasps.size() / 2);
  ExpectCollisionFree(*after, PreparedPoints(cloud, on), spec);
}

// Levelled candidates of the same horizontal slab on a rod lying on the table come out as the
// same grasp; PlanGrasps keeps the best-scored one of each group of duplicates
// (PlanOptions::duplicates), and with the check off returns exactly the dropped ones on top.
TEST(PipelineTest, DuplicateCandidatesAreDroppedAndCounted) {
  const GripperSpec spec;
  const PointCloud cloud = RodLyingOnTheTable();
  Scene scene;
  scene.table = Plane{Eigen::Vector3d::UnitZ(), 0.0};
  PlanOptions on = DefaultOptions(5, 500);
  on.compute_features = on.compute_metrics = false;
  absl::StatusOr<PlanResult> distinct = PlanGrasps(cloud, scene, spec, on);
  ASSERT_TRUE(distinct.ok()) << distinct.status();
  PlanOptions off = on;
  off.duplicates.position_m = -1.0;
  absl::StatusOr<PlanResult> all = PlanGrasps(cloud, scene, spec, off);
  ASSERT_TRUE(all.ok()) << all.status();

  EXPECT_EQ(all->rejected_duplicate, 0u);
  EXPECT_GT(distinct->rejected_duplicate, 0u);
  EXPECT_EQ(all->grasps.size(), distinct->grasps.size() + distinct->rejected_duplicate);
  for (std::size_t i = 0; i < distinct->grasps.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_FALSE(AreDuplicates(distinct->grasps[i].grasp, distinct->grasps[j].grasp, on.duplicates))
          << "grasps " << distinct->grasps[j].grasp.id << " and " << distinct->grasps[i].grasp.id;
    }
  }
  // Every grasp of the full list is kept, or duplicates a kept one that ranks before it.
  for (std::size_t i = 0; i < all->grasps.size(); ++i) {
    const PlannedGrasp& g = all->grasps[i];
    const auto kept = std::find_if(distinct->grasps.begin(), distinct->grasps.end(),
                                   [&](const PlannedGrasp& d) { return d.grasp.id == g.grasp.id; });
    if (kept != distinct->grasps.end()) continue;
    bool covered = false;
    for (std::size_t j = 0; j < i && !covered; ++j) {
      const PlannedGrasp& better = all->grasps[j];
      covered = AreDuplicates(better.grasp, g.grasp, on.duplicates) &&
                std::any_of(distinct->grasps.begin(), distinct->grasps.end(),
                            [&](const PlannedGrasp& d) { return d.grasp.id == better.grasp.id; });
    }
    EXPECT_TRUE(covered) << "grasp " << g.grasp.id << " was dropped without a better kept duplicate";
  }
}

// Further synthesis rounds count distinct candidates: on the rod, one round leaves far more
// collision-free candidates than distinct ones, and a min_collision_free between the two asks
// for another round.
TEST(PipelineTest, FurtherRoundsCountDistinctCandidates) {
  const GripperSpec spec;
  const PointCloud cloud = RodLyingOnTheTable();
  Scene scene;
  scene.table = Plane{Eigen::Vector3d::UnitZ(), 0.0};
  PlanOptions one = DefaultOptions(5, 100);
  one.compute_features = one.compute_metrics = false;
  absl::StatusOr<PlanResult> first = PlanGrasps(cloud, scene, spec, one);
  ASSERT_TRUE(first.ok()) << first.status();
  const std::size_t distinct = first->grasps.size();
  const std::size_t collision_free = distinct + first->rejected_duplicate;
  ASSERT_GT(collision_free, distinct + 10);
  PlanOptions more = one;
  more.min_collision_free = static_cast<int>(distinct + 5);  // below the collision-free count
  more.max_synthesis_rounds = 4;
  absl::StatusOr<PlanResult> rounds = PlanGrasps(cloud, scene, spec, more);
  ASSERT_TRUE(rounds.ok()) << rounds.status();
  EXPECT_GE(rounds->synthesis_rounds, 2);
  EXPECT_GT(rounds->grasps.size(), distinct);
}

// Closed forms for the default gripper (L = 4 cm fingers, w = 2 cm wide, palm behind them): from
// above, the fingertips (L/2 below the grasp centre) are lowest; from the side, the lower edge of
// the fingers and palm (w/2 below). A plane moved up by 1 cm lowers every distance by 1 cm.
TEST(GripperBoxesTest, LowestCornerDistanceMatchesTheFingertipAndFingerEdgeClosedForms) {
  const GripperSpec spec;
  const Plane table{Eigen::Vector3d::UnitZ(), 0.0}, raised{Eigen::Vector3d::UnitZ(), -0.01};
  const Grasp down = testutil::MakeGrasp({0.1, 0.2, 0.05}, Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ(), 0.04);
  EXPECT_NEAR(LowestCornerDistance(MakeGripperBoxes(down, spec), table), 0.05 - 0.5 * spec.finger_length_m, 1e-12);
  EXPECT_NEAR(LowestCornerDistance(MakeGripperBoxes(down, spec), raised), 0.04 - 0.5 * spec.finger_length_m, 1e-12);
  const Grasp side = testutil::MakeGrasp({0.0, 0.0, 0.03}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), 0.04);
  EXPECT_NEAR(LowestCornerDistance(MakeGripperBoxes(side, spec), table), 0.03 - 0.5 * spec.finger_width_m, 1e-12);
  // Upside down (approach +z), the palm is lowest: L/2 + palm depth below the centre.
  const Grasp up = testutil::MakeGrasp({0.0, 0.0, 0.1}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(), 0.04);
  EXPECT_NEAR(LowestCornerDistance(MakeGripperBoxes(up, spec), table),
              0.1 - 0.5 * spec.finger_length_m - spec.palm_depth_m, 1e-12);
}

}  // namespace
}  // namespace grasp
