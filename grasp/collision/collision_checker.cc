// Gripper collision with FCL 0.7 (DESIGN.md request path step 4).
//
// Cloud representation: one fcl::Sphere per prepared (voxel-downsampled) point, radius half the
// voxel size (1 mm for an undownsampled cloud), all sharing one geometry, registered in an
// fcl::DynamicAABBTreeCollisionManager built once per request. (fcl::OcTree needs octomap;
// a BVHModel needs triangles and costs tens of ms to build over thousands of voxel cubes; the
// broadphase tree builds in a few ms and prunes to the handful of spheres whose AABBs meet a
// gripper box, each then tested with FCL's analytic sphere-box routine.) A point inside any
// gripper box is therefore always a collision; one within half a voxel of a box is too.
//
// Check order, cheapest first; the first failure is the reason:
//   1. kTooWide            width > spec.max_width_m (or non-finite);
//   2. kCollidesWithScene  palm or a finger meets the table half-space or a scene box (FCL);
//   3. kEmptyClosingRegion no prepared point inside the closing-region box (kd-tree + BoxContains);
//   4. kCollidesWithCloud  palm or a finger meets a point sphere (FCL broadphase, early exit).
// The closing region itself is not an obstacle: the object is meant to be there.
//
// Thread safety: everything built in the constructor is read-only afterwards; Check builds its
// gripper objects on the stack and uses the const broadphase query.

#include "grasp/collision/collision_checker.h"

#include <cmath>
#include <memory>
#include <vector>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/halfspace.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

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

namespace {

fcl::Transform3d ToTransform(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  fcl::Transform3d X = fcl::Transform3d::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

/// Broadphase callback state: stop at the first contact.
struct FirstContact {
  fcl::CollisionRequestd request{1, false};  // one contact, no contact details
  bool hit = false;
};

bool FirstContactCallback(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto* d = static_cast<FirstContact*>(data);
  if (d->hit) return true;
  fcl::CollisionResultd result;
  fcl::collide(a, b, d->request, result);
  d->hit = result.isCollision();
  return d->hit;
}

}  // namespace

struct CollisionChecker::Impl {
  const PreparedCloud* cloud = nullptr;
  GripperSpec spec;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> point_objects;
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> points;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> scene_objects;

  bool HitsScene(fcl::CollisionObjectd* box) const {
    for (const auto& obstacle : scene_objects) {
      fcl::CollisionRequestd request(1, false);
      fcl::CollisionResultd result;
      if (fcl::collide(box, obstacle.get(), request, result) > 0) return true;
    }
    return false;
  }

  bool HitsCloud(fcl::CollisionObjectd* box) const {
    if (!points) return false;
    FirstContact data;
    points->collide(box, &data, FirstContactCallback);
    return data.hit;
  }

  bool ClosingRegionEmpty(const OrientedBox& region) const {
    if (!cloud->tree) return true;
    // Every point of the box lies within its half-diagonal of the centre.
    const float r = static_cast<float>(0.5 * region.size.norm());
    thread_local std::vector<std::uint32_t> idx;
    thread_local std::vector<float> d2;
    cloud->tree->Radius(region.center.cast<float>(), r, &idx, &d2, /*sorted=*/false);
    for (std::uint32_t i : idx) {
      if (BoxContains(region, cloud->cloud.points[i].cast<double>())) return false;
    }
    return true;
  }
};

CollisionChecker::CollisionChecker(const PreparedCloud& cloud, const Scene& scene, const GripperSpec& spec)
    : impl_(std::make_unique<Impl>()) {
  impl_->cloud = &cloud;
  impl_->spec = spec;

  const double radius = cloud.voxel_size_m > 0 ? 0.5 * cloud.voxel_size_m : 0.001;
  auto sphere = std::make_shared<fcl::Sphered>(radius);
  std::vector<fcl::CollisionObjectd*> raw;
  raw.reserve(cloud.cloud.size());
  impl_->point_objects.reserve(cloud.cloud.size());
  for (const auto& p : cloud.cloud.points) {
    fcl::Transform3d X = fcl::Transform3d::Identity();
    X.translation() = p.cast<double>();
    impl_->point_objects.push_back(std::make_unique<fcl::CollisionObjectd>(sphere, X));
    raw.push_back(impl_->point_objects.back().get());
  }
  if (!raw.empty()) {
    impl_->points = std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
    impl_->points->registerObjects(raw);
    impl_->points->setup();
  }

  if (scene.table) {
    // Obstacle = {x : n.x + offset <= 0} = FCL half-space {x : n.x <= d} with d = -offset.
    auto half = std::make_shared<fcl::Halfspaced>(scene.table->normal, -scene.table->offset);
    impl_->scene_objects.push_back(std::make_unique<fcl::CollisionObjectd>(half, fcl::Transform3d::Identity()));
  }
  for (const OrientedBox& b : scene.boxes) {
    auto box = std::make_shared<fcl::Boxd>(b.size);
    impl_->scene_objects.push_back(std::make_unique<fcl::CollisionObjectd>(box, ToTransform(b.rotation, b.center)));
  }
}

CollisionChecker::~CollisionChecker() = default;

RejectReason CollisionChecker::Check(const Grasp& grasp) const {
  const GripperSpec& spec = impl_->spec;
  if (!std::isfinite(grasp.width_m) || grasp.width_m > spec.max_width_m + 1e-9) return RejectReason::kTooWide;

  const GripperBoxes boxes = MakeGripperBoxes(grasp, spec);
  fcl::CollisionObjectd parts[3] = {
      {std::make_shared<fcl::Boxd>(boxes.palm.size), ToTransform(boxes.palm.rotation, boxes.palm.center)},
      {std::make_shared<fcl::Boxd>(boxes.left_finger.size), ToTransform(boxes.left_finger.rotation, boxes.left_finger.center)},
      {std::make_shared<fcl::Boxd>(boxes.right_finger.size),
       ToTransform(boxes.right_finger.rotation, boxes.right_finger.center)},
  };
  for (auto& part : parts) {
    if (impl_->HitsScene(&part)) return RejectReason::kCollidesWithScene;
  }
  if (impl_->ClosingRegionEmpty(boxes.closing_region)) return RejectReason::kEmptyClosingRegion;
  for (auto& part : parts) {
    if (impl_->HitsCloud(&part)) return RejectReason::kCollidesWithCloud;
  }
  return RejectReason::kOk;
}

}  // namespace grasp
