#pragma once
// The object a shake test grasps: a primitive, a triangle mesh or a point cloud, placed in the
// cloud/world frame C, with a density (or total mass) and a friction coefficient.
//
// Frames: C is the frame the grasp is expressed in (the simulation's world frame). O is the
// object's own frame: the mesh vertices, primitive axes and cloud points are given in O, and
// X_CO = (rotation_CO, position_CO) places it in C. A cloud straight from a sensor already lies in
// C: leave X_CO at identity.
//
// What a partial point cloud can and cannot tell the simulator (see CloudModel):
//  - it shows only the surface the camera saw. kConvexHull closes the unseen side with flat faces
//    (a mug's opening and handle gap disappear; a half-seen cylinder becomes a D-shaped prism);
//    kVoxelSpheres keeps exactly the seen surface, but the unseen back is open, so a finger that
//    reaches behind the object finds nothing to press on there;
//  - mass, centre of mass and inertia are guesses: both models take them from the hull of the seen
//    points times the density, which under-estimates the volume of a half-seen object and shifts
//    the centre of mass toward the camera. Pass `mass_kg` when the real mass is known;
//  - friction is not observable at all: it is `friction`, perturbed per trial.
// All types here are copyable values.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/status.h"

namespace graspd::sim {

enum class PrimitiveType { kBox, kCylinder, kSphere, kCapsule };

/// A primitive centred at the origin of O. Cylinders and capsules run along O's z axis.
struct Primitive {
  PrimitiveType type = PrimitiveType::kBox;
  Eigen::Vector3d box_size = Eigen::Vector3d::Constant(0.05);  ///< full side lengths (box) [m]
  double radius_m = 0.03;  ///< cylinder, sphere, capsule radius [m]
  double length_m = 0.1;   ///< cylinder length; capsule length of the straight part [m]
};

/// A closed, outward-oriented triangle mesh in O. Inward-oriented meshes are flipped when
/// prepared; open meshes are accepted but their mass (from the enclosed volume) is unreliable.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;             ///< p_OV_O [m]
  std::vector<std::array<std::uint32_t, 3>> triangles;  ///< vertex indices
};

/// How a point cloud becomes collision geometry (see the header comment).
enum class CloudModel {
  kConvexHull,    ///< one dCreateConvex of the qhull hull: fast; one contact per finger pad
  kConvexPieces,  ///< hulls of `num_pieces` overlapping slabs along the cloud's major principal
                  ///< axis: keeps changes of cross-section (hammer head vs handle, bottle neck)
  kVoxelSpheres,  ///< one sphere per occupied voxel, in a nested simple space: keeps concavities
};

struct CloudShape {
  std::vector<Eigen::Vector3d> points;  ///< p_OP_O [m]
  CloudModel model = CloudModel::kConvexHull;
  double voxel_size_m = 0.005;  ///< kVoxelSpheres: voxel edge; sphere radius = voxel_size_m / 2
  int num_pieces = 4;           ///< kConvexPieces: slabs (a slab too flat for a hull joins the next)
};

enum class ShapeType { kPrimitive, kMesh, kCloud };

struct SimObject {
  ShapeType type = ShapeType::kPrimitive;
  Primitive primitive;  ///< used when type == kPrimitive
  TriangleMesh mesh;    ///< used when type == kMesh
  CloudShape cloud;     ///< used when type == kCloud

  Eigen::Vector3d position_CO = Eigen::Vector3d::Zero();      ///< p_CO_C [m]
  Eigen::Matrix3d rotation_CO = Eigen::Matrix3d::Identity();  ///< R_CO

  double density_kg_m3 = 500.0;   ///< used for mass and inertia unless mass_kg is set
  std::optional<double> mass_kg;  ///< total mass; inertia keeps the density's distribution
  double friction = 0.8;          ///< Coulomb coefficient of the finger-object pair (0 = frictionless)

  static SimObject Box(const Eigen::Vector3d& size, const Eigen::Vector3d& position_CO = Eigen::Vector3d::Zero());
  static SimObject Cylinder(double radius_m, double length_m,
                            const Eigen::Vector3d& position_CO = Eigen::Vector3d::Zero());
  static SimObject Sphere(double radius_m, const Eigen::Vector3d& position_CO = Eigen::Vector3d::Zero());
  static SimObject Capsule(double radius_m, double length_m,
                           const Eigen::Vector3d& position_CO = Eigen::Vector3d::Zero());
  static SimObject Mesh(TriangleMesh mesh, const Eigen::Vector3d& position_CO = Eigen::Vector3d::Zero());
  static SimObject Cloud(std::vector<Eigen::Vector3d> points, CloudModel model = CloudModel::kConvexHull);
};

/// Size caps on untrusted objects (the service passes client data straight through).
struct ObjectLimits {
  std::size_t max_mesh_vertices = 200000;
  std::size_t max_mesh_triangles = 200000;
  std::size_t max_cloud_points = 500000;
  std::size_t max_voxel_spheres = 5000;
  int max_convex_pieces = 32;
  double max_extent_m = 2.0;    ///< largest side of the object's bounding box
  double min_extent_m = 0.002;  ///< every object must be at least this thick in some direction
};

/// Cheap checks that need no geometry processing: finite pose, R_CO orthonormal, positive
/// density/mass, friction finite and >= 0, sizes within `limits`, finite coordinates, mesh indices
/// in range. Degeneracy that needs geometry (flat mesh, coplanar cloud) is reported when the
/// object is prepared. Messages name the offending value.
absl::Status ValidateSimObject(const SimObject& object, const ObjectLimits& limits);

}  // namespace graspd::sim
