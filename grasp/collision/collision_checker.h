#pragma once
// FCL collision between the gripper (palm + two fingers at the candidate width) and the cloud
// (as an FCL structure over its points/voxels) plus scene obstacles (plane, boxes).

#include <memory>
#include <vector>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/collision/grip_check.h"
#include "grasp/collision/occlusion_map.h"
#include "grasp/types.h"

namespace grasp {

/// Why a candidate was dropped (or kept: kOk).
/// kEmptyClosingRegion: no point between the pads, or (CollisionOptions::require_grip) none they
/// can grip.
enum class RejectReason { kOk = 0, kCollidesWithCloud, kCollidesWithScene, kTooWide, kEmptyClosingRegion };
const char* RejectReasonName(RejectReason r);

struct CollisionOptions {
  /// true: test the space the hand sweeps on its way to the grasp (MakeSweptGripperBoxes: the
  /// straight approach from pre_grasp_distance_m behind the grasp, opened by open_clearance_m
  /// per side, then the fingers closing) — how GripperSim and an arm move; false: only the
  /// palm and fingers at the grasp pose and width.
  bool check_approach = true;
  double open_clearance_m = 0.01;  ///< per side; = sim::ShakeProtocol::open_clearance_m
  /// true: the space hidden from the sensor behind the observed surface (OcclusionMap, seen from
  /// PointCloud::viewpoint) is a possible obstacle. A candidate whose palm or finger (the swept
  /// boxes with check_approach) has more than max_occluded_fraction of its volume there is
  /// rejected as kCollidesWithCloud: the unseen back of the object may be in the way.
  bool occluded_as_obstacle = true;
  double max_occluded_fraction = 0.05;
  OcclusionMapOptions occlusion;
  /// true: the pads, closed on the cloud (AnalyzeGrip, grip_check.h), must grip what the cloud
  /// shows: both pads touch a point, each pad's deepest contact lies at least
  /// min_contact_depth_m past its fingertip edge, and the weaker pad's mean contact |n . closing|
  /// is at least min_contact_cos. Else the candidate is rejected as kEmptyClosingRegion:
  /// nothing the pads can hold lies between them. 6 mm is about two standard deviations of the
  /// shake test's pose noise along the approach (2 mm gripper and 2 mm object offsets); the
  /// measured effect is in grip_check.h. min_contact_cos is off by default: the cloud's PCA
  /// normals at the contacts (silhouettes, edges) separate the grasps that held only weakly, and
  /// every grasp it removes is lost (deepening cannot fix a normal).
  bool require_grip = true;
  double min_contact_depth_m = 0.006;
  double min_contact_cos = 0.0;
};

/// The grip rule of CollisionOptions::require_grip on its own (whatever require_grip says).
bool GripHolds(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec, const CollisionOptions& options);
/// The same rule on a grip already analyzed.
bool GripHolds(const GripContacts& grip, const CollisionOptions& options);

/// Built once per request over the prepared cloud; Check is const and thread-safe.
class CollisionChecker {
 public:
  CollisionChecker(const PreparedCloud& cloud, const Scene& scene, const GripperSpec& spec,
                   const CollisionOptions& options = {});
  ~CollisionChecker();
  CollisionChecker(const CollisionChecker&) = delete;
  CollisionChecker& operator=(const CollisionChecker&) = delete;

  /// `grip` (optional): with require_grip, the AnalyzeGrip result the rule read, filled whenever
  /// the check got that far (kOk, or kEmptyClosingRegion from the rule); untouched otherwise.
  RejectReason Check(const Grasp& grasp, GripContacts* grip = nullptr) const;
  /// The largest occluded share of the palm's and the fingers' volumes (the boxes Check tests),
  /// whether or not options().occluded_as_obstacle; 0 when the map is empty.
  double OccludedFraction(const Grasp& grasp) const;
  /// The room the approach leaves: the smallest distance from a point sphere of the cloud to the
  /// opened palm and fingers on their way in (MakeApproachBoxes with options().open_clearance_m),
  /// capped at `cap_m` (also the answer when no point is that close; 0 when one touches). Robot
  /// and object pose errors larger than this make the fingers meet the object on the approach:
  /// GripperSim's 2 mm + 2 mm pose noise collides in ~35 % of the trials of grasps with less than
  /// 6 mm, and in < 1 % from 10 mm (bench/README "Approach clearance").
  double ApproachClearance(const Grasp& grasp, double cap_m) const;
  const CollisionOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace grasp
