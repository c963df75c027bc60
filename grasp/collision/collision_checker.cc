// Gripper collision with FCL 0.7 (DESIGN.md request path step 4).
//
// FCL decides every contact: palm and fingers are fcl::Box shapes; the cloud is one fcl::Sphere
// per prepared (voxel-downsampled) point, radius half the voxel size (1 mm for an undownsampled
// cloud), all sharing one geometry and placed by a translation; the table is an fcl::Halfspace,
// scene boxes are fcl::Box. Narrowphase: FCL's analytic sphere-box, box-halfspace, box-box.
//
// Broadphase: the request's shared kd-tree (KdTree::InOrientedBox) proposes the points whose
// sphere can touch a gripper box (point inside the box grown by the sphere radius), and FCL tests
// those pairs, stopping at the first contact. We measured FCL's own broadphase
// (DynamicAABBTreeCollisionManager over the point spheres) first: building it costs 1-10 ms per
// request (one CollisionObject and tree node per point) and its AABB queries against rotated
// boxes test many spheres that only meet the box's AABB: 20-40 ms for 500 candidates on a
// 3k-point cloud, against a few ms here. (fcl::OcTree needs octomap; a BVHModel needs triangles.)
// A point inside any gripper box is therefore always a collision; one within half a voxel is too.
//
// Check order, cheapest first; the first failure is the reason:
//   1. kTooWide            width > spec.max_width_m (or non-finite);
//   2. kCollidesWithScene  palm or a finger meets the table half-space or a scene box;
//   3. kEmptyClosingRegion no prepared point inside the closing-region box;
//   4. kCollidesWithCloud  palm or a finger meets a point sphere.
//   5. kCollidesWithCloud  (CollisionOptions::occluded_as_obstacle) more than
//                          max_occluded_fraction of the palm's or a finger's volume lies in
//                          space hidden behind the observed surface (OcclusionMap), sampled on a
//                          1.5-voxel grid.
//   6. kEmptyClosingRegion (CollisionOptions::require_grip) the pads, closed on the cloud, would
//                          not grip it (AnalyzeGrip, grip_check.h: a pad without contact,
//                          contact normals inclined to the closing direction by more than
//                          acos(min_contact_cos), or contacts only at the fingertip edge).
// The closing region itself is not an obstacle: the object is meant to be there.
// Step 5 exists because the cloud shows only the object's front. On the seed-7 held-out set
// (bench/README.md, Evaluation) 36.7 % of the shake trials of the geometric top-1 grasps were
// COLLIDED_ON_APPROACH, concentrated where the hand moves through unseen space: palm from behind
// the object (approach . view ray < -0.5: 98.8 % of trials collided, 10-trial run) or closing
// along the view ray (|closing . ray| > 0.8: 61.5 %; < 0.4: 4.4 %). The geometric score favours
// the latter (the seen front faces the pads). By occluded fraction of the geometric top 5:
// 0: 0.6 % collided, (0, 0.05]: 6.5 %, (0.05, 0.2]: 48.2 %, > 0.5: 95.1 %; hence 0.05.
// With CollisionOptions::check_approach (default) the palm and finger boxes are the volumes the
// hand sweeps on the approach and while closing (MakeSweptGripperBoxes): a grasp whose final pose
// is free can still hit the object on the way in (GripperSim reported 22 % of trials of the top
// grasps on generated mugs and glasses as COLLIDED_ON_APPROACH before this check).
//
// Thread safety: everything built in the constructor is read-only afterwards; Check builds its
// gripper shapes on the stack and uses thread-local scratch buffers.

#include "grasp/collision/collision_checker.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/halfspace.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include "grasp/collision/grip_check.h"
#include "grasp/gripper.h"

namespace grasp {

const char* RejectReasonName(RejectReason r) {
  switch (r) {
    case RejectReason::kOk: return "ok";
    case RejectReason::kCollidesWithCloud: return "collides_with_cloud";
    case RejectReason::kCollidesWithScene: return "collides_with_scene";
    case RejectReason::kTooWide: return "too_wide";
    case RejectReason::kEmptyClosingRegion: return "empty_closing_region";
  }
  return "unknown";
}

bool GripHolds(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec, const CollisionOptions& options) {
  return GripHolds(AnalyzeGrip(cloud, grasp, spec), options);
}

bool GripHolds(const GripContacts& grip, const CollisionOptions& options) {
  return grip.has_contact && grip.contact_cos >= options.min_contact_cos &&
         grip.contact_depth_m >= options.min_contact_depth_m;
}

namespace {

fcl::Transform3d ToTransform(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  fcl::Transform3d X = fcl::Transform3d::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

}  // namespace

struct CollisionChecker::Impl {
  const PreparedCloud* cloud = nullptr;
  GripperSpec spec;
  CollisionOptions options;
  std::shared_ptr<fcl::Sphered> point_sphere;
  double point_radius = 0.0;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> scene_objects;
  std::unique_ptr<OcclusionMap> occlusion;
  double occlusion_step = 0.0;

  bool HitsScene(const fcl::Boxd& box, const fcl::Transform3d& X_CB) const {
    for (const auto& obstacle : scene_objects) {
      fcl::CollisionRequestd request(1, false);
      fcl::CollisionResultd result;
      if (fcl::collide(&box, X_CB, obstacle->collisionGeometry().get(), obstacle->getTransform(), request, result) > 0) {
        return true;
      }
    }
    return false;
  }

  bool HitsCloud(const OrientedBox& part, const fcl::Boxd& box, const fcl::Transform3d& X_CB) const {
    if (!cloud->tree) return false;
    thread_local std::vector<std::uint32_t> near;
    // Broadphase: points within the box grown by the sphere radius (a superset of the spheres
    // that can touch it; exact up to the grown corners).
    const Eigen::Vector3f half = (0.5 * part.size.array() + point_radius).matrix().cast<float>();
    cloud->tree->InOrientedBox(part.center.cast<float>(), part.rotation.cast<float>(), half, &near);
    fcl::CollisionRequestd request(1, false);
    for (std::uint32_t i : near) {
      fcl::Transform3d X_CP = fcl::Transform3d::Identity();
      X_CP.translation() = cloud->cloud.points[i].cast<double>();
      fcl::CollisionResultd result;
      if (fcl::collide(&box, X_CB, point_sphere.get(), X_CP, request, result) > 0) return true;
    }
    return false;
  }

  bool ClosingRegionEmpty(const OrientedBox& region) const {
    if (!cloud->tree) return true;
    thread_local std::vector<std::uint32_t> inside;
    cloud->tree->InOrientedBox(region.center.cast<float>(), region.rotation.cast<float>(),
                               (0.5 * region.size).cast<float>(), &inside, /*max_results=*/1);
    return inside.empty();
  }
};

CollisionChecker::CollisionChecker(const PreparedCloud& cloud, const Scene& scene, const GripperSpec& spec,
                                   const CollisionOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->cloud = &cloud;
  impl_->spec = spec;
  impl_->options = options;
  impl_->point_radius = cloud.voxel_size_m > 0 ? 0.5 * cloud.voxel_size_m : 0.001;
  impl_->point_sphere = std::make_shared<fcl::Sphered>(impl_->point_radius);
  if (scene.table) {
    // Obstacle = {x : n.x + offset <= 0} = FCL half-space {x : n.x <= d} with d = -offset.
    auto half = std::make_shared<fcl::Halfspaced>(scene.table->normal, -scene.table->offset);
    impl_->scene_objects.push_back(std::make_unique<fcl::CollisionObjectd>(half, fcl::Transform3d::Identity()));
  }
  impl_->occlusion = std::make_unique<OcclusionMap>(cloud, options.occlusion);
  impl_->occlusion_step = 1.5 * (cloud.voxel_size_m > 0 ? cloud.voxel_size_m : 0.003);
  for (const OrientedBox& b : scene.boxes) {
    auto box = std::make_shared<fcl::Boxd>(b.size);
    impl_->scene_objects.push_back(std::make_unique<fcl::CollisionObjectd>(box, ToTransform(b.rotation, b.center)));
  }
}

CollisionChecker::~CollisionChecker() = default;

const CollisionOptions& CollisionChecker::options() const { return impl_->options; }

RejectReason CollisionChecker::Check(const Grasp& grasp, GripContacts* grip) const {
  const GripperSpec& spec = impl_->spec;
  if (!std::isfinite(grasp.width_m) || grasp.width_m > spec.max_width_m + 1e-9) return RejectReason::kTooWide;

  const GripperBoxes boxes = impl_->options.check_approach
                                 ? MakeSweptGripperBoxes(grasp, spec, impl_->options.open_clearance_m)
                                 : MakeGripperBoxes(grasp, spec);
  const OrientedBox* parts[3] = {&boxes.palm, &boxes.left_finger, &boxes.right_finger};
  const fcl::Boxd shapes[3] = {fcl::Boxd(boxes.palm.size), fcl::Boxd(boxes.left_finger.size),
                               fcl::Boxd(boxes.right_finger.size)};
  fcl::Transform3d X_CB[3];
  for (int k = 0; k < 3; ++k) X_CB[k] = ToTransform(parts[k]->rotation, parts[k]->center);
  for (int k = 0; k < 3; ++k) {
    if (impl_->HitsScene(shapes[k], X_CB[k])) return RejectReason::kCollidesWithScene;
  }
  if (impl_->ClosingRegionEmpty(boxes.closing_region)) return RejectReason::kEmptyClosingRegion;
  for (int k = 0; k < 3; ++k) {
    if (impl_->HitsCloud(*parts[k], shapes[k], X_CB[k])) return RejectReason::kCollidesWithCloud;
  }
  if (impl_->options.occluded_as_obstacle) {
    const double allowed = impl_->options.max_occluded_fraction;
    for (int k = 0; k < 3; ++k) {
      if (impl_->occlusion->OccludedFraction(*parts[k], impl_->occlusion_step, allowed) > allowed) {
        return RejectReason::kCollidesWithCloud;
      }
    }
  }
  if (impl_->options.require_grip) {
    const GripContacts analyzed = AnalyzeGrip(*impl_->cloud, grasp, spec);
    if (grip != nullptr) *grip = analyzed;
    if (!GripHolds(analyzed, impl_->options)) return RejectReason::kEmptyClosingRegion;
  }
  return RejectReason::kOk;
}

double CollisionChecker::OccludedFraction(const Grasp& grasp) const {
  const GripperBoxes boxes = impl_->options.check_approach
                                 ? MakeSweptGripperBoxes(grasp, impl_->spec, impl_->options.open_clearance_m)
                                 : MakeGripperBoxes(grasp, impl_->spec);
  double worst = 0.0;
  for (const OrientedBox* part : {&boxes.palm, &boxes.left_finger, &boxes.right_finger}) {
    worst = std::max(worst, impl_->occlusion->OccludedFraction(*part, impl_->occlusion_step));
  }
  return worst;
}

double CollisionChecker::ApproachClearance(const Grasp& grasp, double cap_m) const {
  if (!impl_->cloud->tree || !(cap_m > 0.0)) return std::max(0.0, cap_m);
  const GripperBoxes boxes = MakeApproachBoxes(grasp, impl_->spec, impl_->options.open_clearance_m);
  thread_local std::vector<std::uint32_t> near;
  double clearance = cap_m;
  for (const OrientedBox* part : {&boxes.palm, &boxes.left_finger, &boxes.right_finger}) {
    // Candidates: point centres within the box grown by (clearance + radius); exact distance from
    // the centre to the box is |max(|p_B| - half, 0)|.
    const double reach = clearance + impl_->point_radius;
    const Eigen::Vector3f grown = (0.5 * part->size.array() + reach).matrix().cast<float>();
    impl_->cloud->tree->InOrientedBox(part->center.cast<float>(), part->rotation.cast<float>(), grown, &near);
    const Eigen::Vector3d half = 0.5 * part->size;
    for (std::uint32_t i : near) {
      const Eigen::Vector3d p_B = part->rotation.transpose() * (impl_->cloud->cloud.points[i].cast<double>() - part->center);
      const double outside = (p_B.cwiseAbs() - half).cwiseMax(0.0).norm();
      clearance = std::min(clearance, std::max(0.0, outside - impl_->point_radius));
    }
    if (clearance == 0.0) break;
  }
  return clearance;
}

}  // namespace grasp
