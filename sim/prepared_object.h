#pragma once
// A SimObject turned into what the simulator needs: collision geometry expressed in the body
// frame B (origin at the centre of mass, axes of O) and mass properties about B. Preparing is the
// expensive, validating step (hull, voxels, mesh orientation); a prepared object is reused for
// every grasp and trial. Copyable value, ODE-free.
//
// Frames: O object frame (SimObject), B body frame = O shifted to the centre of mass,
// X_CB = X_CO * [I | p_OB].

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "sim/mass_properties.h"
#include "sim/sim_object.h"

namespace graspd::sim {

/// One convex piece in its own frame P = B shifted to the piece's vertex centroid p_BP (ODE's
/// convex collider needs the geom origin inside the hull): outward triangles, vertices in P,
/// planes (n, d) with n.x = d per triangle, in P.
struct ConvexPiece {
  Eigen::Vector3d p_BP = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> vertices_P;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<Eigen::Vector4d> planes_P;
};

struct PreparedObject {
  ShapeType type = ShapeType::kPrimitive;
  Primitive primitive;  ///< kPrimitive (already centred: B = O)
  CloudModel cloud_model = CloudModel::kConvexHull;

  /// kMesh: outward triangles, vertices in B.
  std::vector<Eigen::Vector3d> vertices_B;
  std::vector<std::array<std::uint32_t, 3>> triangles;

  /// kCloud with kConvexHull (one piece) or kConvexPieces.
  std::vector<ConvexPiece> convex_pieces;

  /// kCloud/kVoxelSpheres: sphere centres in B and their common radius.
  std::vector<Eigen::Vector3d> sphere_centers_B;
  double sphere_radius_m = 0.0;

  MassProperties mass;  ///< mass and inertia about B (centre_of_mass = p_OB in O)
  Eigen::Isometry3d X_CB = Eigen::Isometry3d::Identity();
  double friction = 0.8;
  bool mesh_was_flipped = false;  ///< the input mesh was inward-oriented
};

/// Validates `object` (ValidateSimObject) and builds its collision geometry and mass.
/// INVALID_ARGUMENT for degenerate geometry (zero volume mesh, coplanar cloud, too many voxels),
/// with the offending values.
absl::StatusOr<PreparedObject> PrepareObject(const SimObject& object, const ObjectLimits& limits);

}  // namespace graspd::sim
