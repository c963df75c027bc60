#include "sim/prepared_object.h"

#include <cmath>
#include <map>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "sim/convex_hull.h"

namespace graspd::sim {
namespace {

double Extent(const std::vector<Eigen::Vector3d>& pts) {
  Eigen::Vector3d lo = pts.front(), hi = pts.front();
  for (const auto& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).maxCoeff();
}

// A solid is degenerate when its volume is tiny relative to its bounding extent:
// V < 1e-6 L^3 (e.g. a 1 m sheet thinner than 1 um) or below 1 mm^3 in absolute terms.
absl::Status CheckVolume(const char* what, double volume, double extent) {
  if (!(volume > 1e-9) || volume < 1e-6 * extent * extent * extent) {
    return absl::InvalidArgumentError(absl::StrCat("object ", what, " is degenerate: enclosed volume ", volume,
                                                   " m^3 for an extent of ", extent, " m"));
  }
  return absl::OkStatus();
}

// Voxel spheres: one sphere per occupied voxel at the centroid of the voxel's points.
std::vector<Eigen::Vector3d> VoxelCentroids(const std::vector<Eigen::Vector3d>& points, double voxel) {
  // std::map keeps the voxel order (and so the geom order, and so ODE's results) deterministic.
  std::map<std::tuple<long long, long long, long long>, std::pair<Eigen::Vector3d, int>> cells;
  for (const auto& p : points) {
    const auto key = std::make_tuple(static_cast<long long>(std::floor(p.x() / voxel)),
                                     static_cast<long long>(std::floor(p.y() / voxel)),
                                     static_cast<long long>(std::floor(p.z() / voxel)));
    auto& cell = cells[key];
    if (cell.second == 0) cell.first.setZero();
    cell.first += p;
    ++cell.second;
  }
  std::vector<Eigen::Vector3d> centroids;
  centroids.reserve(cells.size());
  for (const auto& [key, cell] : cells) centroids.push_back(cell.first / cell.second);
  return centroids;
}

}  // namespace

absl::StatusOr<PreparedObject> PrepareObject(const SimObject& object, const ObjectLimits& limits) {
  if (auto s = ValidateSimObject(object, limits); !s.ok()) return s;
  PreparedObject out;
  out.type = object.type;
  out.friction = object.friction;
  Eigen::Vector3d p_OB = Eigen::Vector3d::Zero();

  switch (object.type) {
    case ShapeType::kPrimitive:
      out.primitive = object.primitive;
      out.mass = PrimitiveMassProperties(object.primitive, object.density_kg_m3);
      break;

    case ShapeType::kMesh: {
      const TriangleMesh& mesh = object.mesh;
      out.triangles = mesh.triangles;
      MassProperties mp = ClosedMeshMassProperties(mesh.vertices, out.triangles, object.density_kg_m3);
      if (mp.volume_m3 < 0.0) {  // inward-oriented: flip every triangle
        for (auto& t : out.triangles) std::swap(t[1], t[2]);
        mp = ClosedMeshMassProperties(mesh.vertices, out.triangles, object.density_kg_m3);
        out.mesh_was_flipped = true;
      }
      if (auto s = CheckVolume("mesh", mp.volume_m3, Extent(mesh.vertices)); !s.ok()) return s;
      out.mass = mp;
      p_OB = mp.center_of_mass;
      out.vertices_B.reserve(mesh.vertices.size());
      for (const auto& v : mesh.vertices) out.vertices_B.push_back(v - p_OB);
      break;
    }

    case ShapeType::kCloud: {
      const CloudShape& cloud = object.cloud;
      out.cloud_model = cloud.model;
      absl::StatusOr<ConvexHull> hull = ComputeConvexHull(cloud.points);
      if (!hull.ok()) {
        return absl::InvalidArgumentError(absl::StrCat("object cloud: ", hull.status().message()));
      }
      MassProperties mp = ClosedMeshMassProperties(hull->vertices, hull->triangles, object.density_kg_m3);
      if (auto s = CheckVolume("cloud hull", mp.volume_m3, Extent(cloud.points)); !s.ok()) return s;
      out.mass = mp;
      p_OB = mp.center_of_mass;
      if (cloud.model == CloudModel::kConvexHull) {
        out.triangles = hull->triangles;
        for (const auto& v : hull->vertices) out.vertices_B.push_back(v - p_OB);
        for (const auto& pl : hull->planes) {
          // n.x = d in O  ->  n.(x_B + p_OB) = d  ->  n.x_B = d - n.p_OB
          out.planes_B.emplace_back(pl.x(), pl.y(), pl.z(), pl.w() - pl.head<3>().dot(p_OB));
        }
      } else {
        std::vector<Eigen::Vector3d> centers = VoxelCentroids(cloud.points, cloud.voxel_size_m);
        if (centers.size() > limits.max_voxel_spheres) {
          return absl::InvalidArgumentError(absl::StrCat("object cloud gives ", centers.size(), " voxel spheres at ",
                                                         cloud.voxel_size_m, " m voxels, over the cap of ",
                                                         limits.max_voxel_spheres, "; use a larger voxel_size_m"));
        }
        out.sphere_radius_m = 0.5 * cloud.voxel_size_m;
        for (const auto& c : centers) out.sphere_centers_B.push_back(c - p_OB);
      }
      break;
    }
  }

  if (object.mass_kg.has_value()) {
    // Keep the density's distribution, rescale to the given total: I scales with m.
    const double scale = *object.mass_kg / out.mass.mass_kg;
    out.mass.inertia *= scale;
    out.mass.mass_kg = *object.mass_kg;
  }
  out.mass.center_of_mass = p_OB;
  // X_CB = X_CO * translate(p_OB)
  out.X_CB.linear() = object.rotation_CO;
  out.X_CB.translation() = object.position_CO + object.rotation_CO * p_OB;
  return out;
}

}  // namespace graspd::sim
