#include "sim/sim_object.h"

#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"

namespace graspd::sim {

SimObject SimObject::Box(const Eigen::Vector3d& size, const Eigen::Vector3d& position_CO) {
  SimObject o;
  o.primitive.type = PrimitiveType::kBox;
  o.primitive.box_size = size;
  o.position_CO = position_CO;
  return o;
}

SimObject SimObject::Cylinder(double radius_m, double length_m, const Eigen::Vector3d& position_CO) {
  SimObject o;
  o.primitive.type = PrimitiveType::kCylinder;
  o.primitive.radius_m = radius_m;
  o.primitive.length_m = length_m;
  o.position_CO = position_CO;
  return o;
}

SimObject SimObject::Sphere(double radius_m, const Eigen::Vector3d& position_CO) {
  SimObject o;
  o.primitive.type = PrimitiveType::kSphere;
  o.primitive.radius_m = radius_m;
  o.position_CO = position_CO;
  return o;
}

SimObject SimObject::Capsule(double radius_m, double length_m, const Eigen::Vector3d& position_CO) {
  SimObject o;
  o.primitive.type = PrimitiveType::kCapsule;
  o.primitive.radius_m = radius_m;
  o.primitive.length_m = length_m;
  o.position_CO = position_CO;
  return o;
}

SimObject SimObject::Mesh(TriangleMesh mesh, const Eigen::Vector3d& position_CO) {
  SimObject o;
  o.type = ShapeType::kMesh;
  o.mesh = std::move(mesh);
  o.position_CO = position_CO;
  return o;
}

SimObject SimObject::Cloud(std::vector<Eigen::Vector3d> points, CloudModel model) {
  SimObject o;
  o.type = ShapeType::kCloud;
  o.cloud.points = std::move(points);
  o.cloud.model = model;
  return o;
}

namespace {

absl::Status CheckPositive(const char* what, double v) {
  if (!std::isfinite(v) || v <= 0.0) {
    return absl::InvalidArgumentError(absl::StrCat("object.", what, " must be finite and > 0, got ", v));
  }
  return absl::OkStatus();
}

absl::Status CheckExtent(const char* what, double extent, const ObjectLimits& limits) {
  if (extent > limits.max_extent_m) {
    return absl::InvalidArgumentError(absl::StrCat("object ", what, " extent ", extent,
                                                   " m exceeds the cap of ", limits.max_extent_m, " m"));
  }
  return absl::OkStatus();
}

absl::Status ValidatePrimitive(const Primitive& p, const ObjectLimits& limits) {
  switch (p.type) {
    case PrimitiveType::kBox:
      for (int i = 0; i < 3; ++i) {
        if (auto s = CheckPositive("primitive.box_size", p.box_size[i]); !s.ok()) return s;
      }
      if (p.box_size.maxCoeff() > limits.max_extent_m) return CheckExtent("box", p.box_size.maxCoeff(), limits);
      if (p.box_size.minCoeff() < limits.min_extent_m) {
        return absl::InvalidArgumentError(absl::StrCat("object box side ", p.box_size.minCoeff(),
                                                       " m is below the minimum thickness ", limits.min_extent_m));
      }
      return absl::OkStatus();
    case PrimitiveType::kSphere:
      if (auto s = CheckPositive("primitive.radius_m", p.radius_m); !s.ok()) return s;
      return CheckExtent("sphere", 2.0 * p.radius_m, limits);
    case PrimitiveType::kCylinder:
    case PrimitiveType::kCapsule: {
      if (auto s = CheckPositive("primitive.radius_m", p.radius_m); !s.ok()) return s;
      if (auto s = CheckPositive("primitive.length_m", p.length_m); !s.ok()) return s;
      const double ext = std::max(2.0 * p.radius_m, p.length_m + (p.type == PrimitiveType::kCapsule ? 2.0 * p.radius_m : 0.0));
      return CheckExtent("cylinder/capsule", ext, limits);
    }
  }
  return absl::InvalidArgumentError("object.primitive.type is not a known primitive");
}

absl::Status ValidatePoints(const std::vector<Eigen::Vector3d>& pts, const char* what, const ObjectLimits& limits) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = Eigen::Vector3d::Constant(-INFINITY);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!pts[i].allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("object ", what, " ", i, " = (", pts[i].x(), ", ", pts[i].y(),
                                                     ", ", pts[i].z(), ") is not finite"));
    }
    lo = lo.cwiseMin(pts[i]);
    hi = hi.cwiseMax(pts[i]);
  }
  return CheckExtent(what, (hi - lo).maxCoeff(), limits);
}

}  // namespace

absl::Status ValidateSimObject(const SimObject& object, const ObjectLimits& limits) {
  if (!object.position_CO.allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat("object position (", object.position_CO.x(), ", ",
                                                   object.position_CO.y(), ", ", object.position_CO.z(),
                                                   ") is not finite"));
  }
  if (!object.rotation_CO.allFinite()) return absl::InvalidArgumentError("object rotation is not finite");
  const double ortho_err = (object.rotation_CO.transpose() * object.rotation_CO - Eigen::Matrix3d::Identity()).norm();
  if (ortho_err > 1e-6 || object.rotation_CO.determinant() < 0.0) {
    return absl::InvalidArgumentError(absl::StrCat("object rotation is not orthonormal/right-handed (|R^T R - I| = ",
                                                   ortho_err, ", det = ", object.rotation_CO.determinant(), ")"));
  }
  if (auto s = CheckPositive("density_kg_m3", object.density_kg_m3); !s.ok()) return s;
  if (object.mass_kg.has_value()) {
    if (auto s = CheckPositive("mass_kg", *object.mass_kg); !s.ok()) return s;
  }
  // Zero friction is a legitimate (frictionless) experiment; negative or NaN is not.
  if (!std::isfinite(object.friction) || object.friction < 0.0) {
    return absl::InvalidArgumentError(absl::StrCat("object.friction must be finite and >= 0, got ", object.friction));
  }

  switch (object.type) {
    case ShapeType::kPrimitive:
      return ValidatePrimitive(object.primitive, limits);
    case ShapeType::kMesh: {
      const TriangleMesh& m = object.mesh;
      if (m.vertices.size() < 4 || m.triangles.size() < 4) {
        return absl::InvalidArgumentError(absl::StrCat("object mesh is empty or degenerate: ", m.vertices.size(),
                                                       " vertices, ", m.triangles.size(),
                                                       " triangles (a closed mesh needs >= 4 of each)"));
      }
      if (m.vertices.size() > limits.max_mesh_vertices) {
        return absl::InvalidArgumentError(absl::StrCat("object mesh has ", m.vertices.size(),
                                                       " vertices, over the cap of ", limits.max_mesh_vertices));
      }
      if (m.triangles.size() > limits.max_mesh_triangles) {
        return absl::InvalidArgumentError(absl::StrCat("object mesh has ", m.triangles.size(),
                                                       " triangles, over the cap of ", limits.max_mesh_triangles));
      }
      for (std::size_t t = 0; t < m.triangles.size(); ++t) {
        for (std::uint32_t idx : m.triangles[t]) {
          if (idx >= m.vertices.size()) {
            return absl::InvalidArgumentError(absl::StrCat("object mesh triangle ", t, " references vertex ", idx,
                                                           " but the mesh has ", m.vertices.size(), " vertices"));
          }
        }
      }
      return ValidatePoints(m.vertices, "mesh vertex", limits);
    }
    case ShapeType::kCloud: {
      const CloudShape& c = object.cloud;
      if (c.points.size() < 4) {
        return absl::InvalidArgumentError(
            absl::StrCat("object cloud has ", c.points.size(), " points; a solid needs >= 4"));
      }
      if (c.points.size() > limits.max_cloud_points) {
        return absl::InvalidArgumentError(absl::StrCat("object cloud has ", c.points.size(),
                                                       " points, over the cap of ", limits.max_cloud_points));
      }
      if (c.model == CloudModel::kVoxelSpheres) {
        if (auto s = CheckPositive("cloud.voxel_size_m", c.voxel_size_m); !s.ok()) return s;
      }
      if (c.model == CloudModel::kConvexPieces && (c.num_pieces < 1 || c.num_pieces > limits.max_convex_pieces)) {
        return absl::InvalidArgumentError(absl::StrCat("object cloud.num_pieces must be in [1, ",
                                                       limits.max_convex_pieces, "], got ", c.num_pieces));
      }
      return ValidatePoints(c.points, "cloud point", limits);
    }
  }
  return absl::InvalidArgumentError("object.type is not a known shape type");
}

}  // namespace graspd::sim
