// AnalyzeGrip and the grip rule of CollisionChecker (CollisionOptions::require_grip): grasps on a
// generated cylinder whose verdict follows from the geometry, and the real clouds of tests/data
// through PlanGrasps.

#include "grasp/collision/grip_check.h"

#include <cmath>
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "grasp/collision/collision_checker.h"
#include "grasp/io/cloud_io.h"
#include "grasp/pipeline.h"
#include "tests/util/analytic_clouds.h"
#include "tests/util/grasp_checks.h"

namespace grasp {
namespace {

using testutil::MakeGrasp;

std::unique_ptr<PreparedCloud> Prepare(const PointCloud& cloud, bool remove_table = false) {
  PreprocessOptions o;  // 3 mm voxels, normals toward the viewpoint
  o.remove_table_plane = remove_table;
  absl::StatusOr<std::unique_ptr<PreparedCloud>> p = Preprocess(cloud, o);
  EXPECT_TRUE(p.ok()) << p.status();
  return p.ok() ? *std::move(p) : nullptr;
}

// A cylinder (r = 3 cm, h = 15 cm, axis z) seen from +x: only its front half is in the cloud.
std::unique_ptr<PreparedCloud> CylinderSeenFromX() {
  testutil::SurfaceOptions so;
  so.num_points = 20000;
  so.seed = 5;
  so.visible_from = Eigen::Vector3d(0.5, 0.0, 0.0);
  return Prepare(testutil::SampleCylinder(0.03, 0.15, true, so));
}

// Palm from the camera's side (approach -x), closing along y at mid-height. Fingertips at
// x = position.x - L/2 (L = 4 cm).
TEST(GripCheckTest, FingertipChordOnTheNearSideIsRejectedGraspPastTheDiameterIsKept) {
  const auto cylinder = CylinderSeenFromX();
  ASSERT_NE(cylinder, nullptr);
  const GripperSpec spec;
  CollisionOptions on, off;
  off.require_grip = false;
  const CollisionChecker with(*cylinder, Scene{}, spec, on), without(*cylinder, Scene{}, spec, off);

  // Fingertips at x = -7 mm, past the diameter: the pads stop on the silhouette (|y| = 3 cm),
  // whose points lie at x in [0, ~13 mm], i.e. up to 20 mm past the fingertip edge.
  const Grasp deep = MakeGrasp({0.013, 0.0, 0.0}, Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX(), 0.075);
  const GripContacts deep_grip = AnalyzeGrip(*cylinder, deep, spec);
  EXPECT_TRUE(deep_grip.has_contact);
  EXPECT_GT(deep_grip.contact_depth_m, 0.015);
  EXPECT_LE(deep_grip.contact_depth_m, spec.finger_length_m);
  EXPECT_GT(deep_grip.contact_cos, 0.8);  // silhouette normals face the pads
  EXPECT_EQ(with.Check(deep), RejectReason::kOk);

  // Fingertips at x = 27 mm, 3 mm into the front: the pads close on the chord |y| <= 13 mm at the
  // fingertip edge, where the surface is inclined by ~25-65 degrees to the closing direction.
  const Grasp chord = MakeGrasp({0.047, 0.0, 0.0}, Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX(), 0.04);
  const GripContacts chord_grip = AnalyzeGrip(*cylinder, chord, spec);
  EXPECT_TRUE(chord_grip.has_contact);
  EXPECT_LT(chord_grip.contact_depth_m, on.min_contact_depth_m);
  EXPECT_LT(chord_grip.contact_cos, deep_grip.contact_cos);
  EXPECT_EQ(without.Check(chord), RejectReason::kOk);  // free of collisions: only the grip fails
  EXPECT_EQ(with.Check(chord), RejectReason::kEmptyClosingRegion);
  EXPECT_FALSE(GripHolds(*cylinder, chord, spec, on));
  // Check hands back the grip it judged, on a kept and on a rejected grasp; not without the rule.
  GripContacts seen;
  EXPECT_EQ(with.Check(deep, &seen), RejectReason::kOk);
  EXPECT_EQ(seen.contact_depth_m, deep_grip.contact_depth_m);
  EXPECT_EQ(seen.contact_cos, deep_grip.contact_cos);
  EXPECT_EQ(with.Check(chord, &seen), RejectReason::kEmptyClosingRegion);
  EXPECT_EQ(seen.contact_depth_m, chord_grip.contact_depth_m);
  EXPECT_TRUE(GripHolds(deep_grip, on));
  EXPECT_FALSE(GripHolds(chord_grip, on));
  GripContacts untouched;
  untouched.contact_cos = -1.0;
  EXPECT_EQ(without.Check(chord, &untouched), RejectReason::kOk);
  EXPECT_EQ(untouched.contact_cos, -1.0);

  // Fingertips at x = 17 mm, still short of the diameter: the widest part in reach is again at
  // the fingertip edge, and the contacts (within 3 mm of the pads' stop) reach ~4 mm past it.
  const Grasp short_of = MakeGrasp({0.037, 0.0, 0.0}, Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX(), 0.06);
  EXPECT_LT(AnalyzeGrip(*cylinder, short_of, spec).contact_depth_m, on.min_contact_depth_m);
  EXPECT_EQ(with.Check(short_of), RejectReason::kEmptyClosingRegion);
  // Fingertips on the diameter (x = 0): contacts on x in [0, 13 mm], 13 mm past the edge.
  const Grasp at_diameter = MakeGrasp({0.02, 0.0, 0.0}, Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX(), 0.07);
  EXPECT_GT(AnalyzeGrip(*cylinder, at_diameter, spec).contact_depth_m, 0.01);
  EXPECT_EQ(with.Check(at_diameter), RejectReason::kOk);

  // Nothing between the pads: no contact, and the rule rejects it as the empty-region check does.
  const Grasp air = MakeGrasp({0.2, 0.0, 0.0}, Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX(), 0.04);
  EXPECT_FALSE(AnalyzeGrip(*cylinder, air, spec).has_contact);
  EXPECT_FALSE(GripHolds(*cylinder, air, spec, off));
}

TEST(GripCheckTest, ContactCosThresholdIsApplied) {
  const auto cylinder = CylinderSeenFromX();
  ASSERT_NE(cylinder, nullptr);
  const GripperSpec spec;
  const Grasp deep = MakeGrasp({0.013, 0.0, 0.0}, Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX(), 0.075);
  CollisionOptions strict;
  strict.min_contact_cos = AnalyzeGrip(*cylinder, deep, spec).contact_cos + 0.01;
  EXPECT_FALSE(GripHolds(*cylinder, deep, spec, strict));
  strict.min_contact_cos -= 0.02;
  EXPECT_TRUE(GripHolds(*cylinder, deep, spec, strict));
}

PlanOptions Options(std::uint64_t seed, bool grip) {
  PlanOptions o;
  o.synthesis.seed = o.preprocess.seed = o.features.seed = seed;
  o.synthesis.num_candidates = 400;
  o.preprocess.remove_table_plane = true;
  o.max_grasps = 0;
  o.compute_features = o.compute_metrics = false;
  o.collision.require_grip = grip;
  return o;
}

// table_mug.pcd (a Kinect view with its table) and krylon.pcd (a segmented spray can): the rule
// keeps every candidate whose contacts lie at least 12 mm past the fingertips as it was, moves
// the shallower ones further in along their approach where that is free (PlanGrasps' deepening,
// in 4 mm steps), and drops those still under 6 mm.
TEST(GripPlanTest, RealCloudsKeepOnlyGraspsWithContactsPastTheFingertips) {
  int moved_total = 0, deepened_passing = 0;
  for (const char* name : {"table_mug.pcd", "krylon.pcd"}) {
    SCOPED_TRACE(name);
    absl::StatusOr<PointCloud> cloud = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/" + name);
    ASSERT_TRUE(cloud.ok()) << cloud.status();
    const PlanOptions on = Options(11, true), off = Options(11, false);
    const GripperSpec spec;
    absl::StatusOr<PlanResult> with = PlanGrasps(*cloud, Scene{}, spec, on);
    absl::StatusOr<PlanResult> without = PlanGrasps(*cloud, Scene{}, spec, off);
    ASSERT_TRUE(with.ok() && without.ok());
    EXPECT_EQ(with->candidates_synthesized, without->candidates_synthesized);
    absl::StatusOr<std::unique_ptr<PreparedCloud>> prepared = Preprocess(*cloud, on.preprocess);
    ASSERT_TRUE(prepared.ok());
    std::map<std::uint32_t, const Grasp*> before;
    std::map<std::uint32_t, double> depth_before;
    std::set<std::uint32_t> shallow;
    for (const PlannedGrasp& g : without->grasps) {
      before[g.grasp.id] = &g.grasp;
      const GripContacts grip = AnalyzeGrip(**prepared, g.grasp, spec);
      depth_before[g.grasp.id] = grip.contact_depth_m;
      if (!grip.has_contact || grip.contact_depth_m < on.collision.min_contact_depth_m) shallow.insert(g.grasp.id);
    }
    std::size_t kept_shallow = 0;
    for (const PlannedGrasp& g : with->grasps) {
      ASSERT_TRUE(before.count(g.grasp.id)) << "grasp " << g.grasp.id;
      const Grasp& old = *before[g.grasp.id];
      const GripContacts grip = AnalyzeGrip(**prepared, g.grasp, spec);
      EXPECT_TRUE(grip.has_contact);
      EXPECT_GE(grip.contact_depth_m, on.collision.min_contact_depth_m) << "grasp " << g.grasp.id;
      // Unchanged, or moved in along its approach by a multiple of 4 mm up to L/2 and opened no
      // narrower than synthesized.
      const Eigen::Vector3d d = g.grasp.position - old.position;
      EXPECT_TRUE(g.grasp.rotation.isApprox(old.rotation));
      EXPECT_GE(g.grasp.width_m, old.width_m);
      EXPECT_LE(g.grasp.width_m, spec.max_width_m);
      const double s = d.dot(old.approach());
      EXPECT_NEAR((d - s * old.approach()).norm(), 0.0, 1e-9);
      EXPECT_NEAR(s / 0.004, std::round(s / 0.004), 1e-6);
      EXPECT_LE(s, 0.5 * spec.finger_length_m + 1e-9);
      if (shallow.count(g.grasp.id)) {
        ++kept_shallow;
        EXPECT_GT(s, 0.0) << "grasp " << g.grasp.id;
      } else if (s > 0.0) {
        // A grasp the rule keeps moves in only while its contacts lie less than 12 mm past the
        // fingertips, and only to where they lie deeper.
        ++deepened_passing;
        EXPECT_LT(depth_before[g.grasp.id], 0.012) << "grasp " << g.grasp.id;
        EXPECT_GT(grip.contact_depth_m, depth_before[g.grasp.id]) << "grasp " << g.grasp.id;
      } else {
        EXPECT_EQ(s, 0.0) << "grasp " << g.grasp.id;
        EXPECT_EQ(g.grasp.width_m, old.width_m) << "grasp " << g.grasp.id;
      }
    }
    moved_total += static_cast<int>(kept_shallow);
    EXPECT_EQ(with->grasps.size(), without->grasps.size() - shallow.size() + kept_shallow);
    EXPECT_EQ(with->rejected_empty - without->rejected_empty, shallow.size() - kept_shallow);
    EXPECT_GT(with->grasps.size(), 0u);
    if (std::string(name) == "table_mug.pcd") EXPECT_GT(shallow.size(), kept_shallow);  // some are dropped
  }
  EXPECT_GT(moved_total, 0);
  EXPECT_GT(deepened_passing, 0);
}

}  // namespace
}  // namespace grasp
