#pragma once
// ODE geometry of a PreparedObject. Internal to sim/ (includes ODE).
//
// OdeObjectGeometry is built once per Run (trimesh data with its OPCODE tree, packed convex
// arrays) and must outlive every geom created from it: ODE does not copy the arrays.
// CreateObjectBody makes one trial's body and geoms. No-copy engine types.

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>
#include <ode/ode.h>

#include "sim/prepared_object.h"

namespace graspd::sim::internal {

/// Geom roles, stored in dGeomSetData as an integer: who touched whom.
enum GeomRole : std::intptr_t { kRoleObject = 1, kRolePalm = 2, kRoleLeftFinger = 3, kRoleRightFinger = 4 };

/// Category bits: gripper geoms collide only with object geoms (never with each other).
constexpr unsigned long kGripperCategory = 1ul;
constexpr unsigned long kObjectCategory = 2ul;

class OdeObjectGeometry {
 public:
  explicit OdeObjectGeometry(const PreparedObject& object);
  ~OdeObjectGeometry();
  OdeObjectGeometry(const OdeObjectGeometry&) = delete;
  OdeObjectGeometry& operator=(const OdeObjectGeometry&) = delete;

  const PreparedObject& object() const { return object_; }

  /// Creates the geoms of one trial in `space`, attached to `body` (body frame = B).
  /// Returns the top-level geom (a nested space for voxel spheres); destroy it with DestroyGeoms.
  dGeomID CreateGeoms(dSpaceID space, dBodyID body) const;
  static void DestroyGeoms(dGeomID top);

 private:
  struct ConvexArrays {
    std::vector<double> points;          // packed xyz
    std::vector<double> planes;          // nx ny nz d per face
    std::vector<unsigned int> polygons;  // 3 i0 i1 i2 per face
    Eigen::Vector3d p_BP;                // geom offset in the body frame
  };
  dGeomID CreateConvex(dSpaceID space, const ConvexArrays& c) const;

  const PreparedObject& object_;
  std::vector<double> vertices_;         // trimesh: packed xyz
  std::vector<dTriIndex> indices_;       // trimesh
  std::vector<ConvexArrays> convex_;     // one per convex piece
  dTriMeshDataID trimesh_data_ = nullptr;
};

/// One trial's object body: pose X_CB, mass properties scaled by `mass_scale` (mass and inertia).
dBodyID CreateObjectBody(dWorldID world, const PreparedObject& object, const Eigen::Isometry3d& X_CB,
                         double mass_scale);

/// Pose helpers between ODE and Eigen.
Eigen::Isometry3d BodyPose(dBodyID body);
void SetBodyPose(dBodyID body, const Eigen::Isometry3d& X);

}  // namespace graspd::sim::internal
