#pragma once
// FCL collision between the gripper (palm + two fingers at the candidate width) and the cloud
// (as an FCL structure over its points/voxels) plus scene obstacles (plane, boxes).

#include <memory>
#include <vector>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/types.h"

namespace grasp {

/// Why a candidate was dropped (or kept: kOk).
enum class RejectReason { kOk = 0, kCollidesWithCloud, kCollidesWithScene, kTooWide, kEmptyClosingRegion };
const char* RejectReasonName(RejectReason r);

/// Built once per request over the prepared cloud; Check is const and thread-safe.
class CollisionChecker {
 public:
  CollisionChecker(const PreparedCloud& cloud, const Scene& scene, const GripperSpec& spec);
  ~CollisionChecker();
  CollisionChecker(const CollisionChecker&) = delete;
  CollisionChecker& operator=(const CollisionChecker&) = delete;

  RejectReason Check(const Grasp& grasp) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace grasp
