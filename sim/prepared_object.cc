#include "sim/prepared_object.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include <Eigen/Eigenvalues>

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

// kConvexPieces: sort the points along the major principal axis e1 of their covariance, cut
// [min, max] of t = (p - mean).e1 into `n` equal slabs, widen each by 10% of a slab length on both
// sides (neighbouring hulls overlap: no cracks), hull each. A slab whose points span no volume
// (too few or coplanar) is carried into the next one.
std::vector<ConvexHull> SlabHulls(const std::vector<Eigen::Vector3d>& points, int n) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d e1 = eig.eigenvectors().col(2);  // largest eigenvalue last
  double t_min = INFINITY, t_max = -INFINITY;
  for (const auto& p : points) {
    const double t = (p - mean).dot(e1);
    t_min = std::min(t_min, t);
    t_max = std::max(t_max, t);
  }
  const double slab = (t_max - t_min) / n, margin = 0.1 * slab;
  std::vector<ConvexHull> hulls;
  std::vector<Eigen::Vector3d> carried;
  for (int i = 0; i < n; ++i) {
    const double lo = t_min + i * slab - margin, hi = t_min + (i + 1) * slab + margin;
    std::vector<Eigen::Vector3d> slab_points = carried;
    for (const auto& p : points) {
      const double t = (p - mean).dot(e1);
      if (t >= lo && t <= hi) slab_points.push_back(p);
    }
    absl::StatusOr<ConvexHull> h = ComputeConvexHull(slab_points);
    if (h.ok() && ClosedMeshMassProperties(h->vertices, h->triangles, 1.0).volume_m3 > 1e-9) {
      hulls.push_back(*std::move(h));
      carried.clear();
    } else {
      carried = std::move(slab_points);
    }
  }
  return hulls;
}

// Composite of solids: m = sum m_i, c = sum m_i c_i / m,
// I = sum [I_i + m_i (|d_i|^2 Id - d_i d_i^T)], d_i = c_i - c (parallel-axis theorem).
MassProperties CombineMassProperties(const std::vector<MassProperties>& parts) {
  MassProperties total;
  for (const auto& p : parts) {
    total.volume_m3 += p.volume_m3;
    total.mass_kg += p.mass_kg;
    total.center_of_mass += p.mass_kg * p.center_of_mass;
  }
  if (total.mass_kg <= 0.0) return total;
  total.center_of_mass /= total.mass_kg;
  for (const auto& p : parts) {
    const Eigen::Vector3d d = p.center_of_mass - total.center_of_mass;
    total.inertia += p.inertia + p.mass_kg * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  }
  return total;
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
      const double extent = Extent(cloud.points);
      absl::StatusOr<ConvexHull> hull = ComputeConvexHull(cloud.points);
      if (!hull.ok()) {
        return absl::InvalidArgumentError(absl::StrCat("object cloud: ", hull.status().message()));
      }
      MassProperties mp = ClosedMeshMassProperties(hull->vertices, hull->triangles, object.density_kg_m3);
      if (auto s = CheckVolume("cloud hull", mp.volume_m3, extent); !s.ok()) return s;
      std::vector<ConvexHull> pieces;
      if (cloud.model == CloudModel::kConvexHull) {
        pieces.push_back(*std::move(hull));
      } else if (cloud.model == CloudModel::kConvexPieces) {
        pieces = SlabHulls(cloud.points, cloud.num_pieces);
        if (pieces.empty()) pieces.push_back(*std::move(hull));
        // Mass of the union of the pieces, approximated by their sum (slab overlaps count twice).
        std::vector<MassProperties> parts;
        for (const ConvexHull& h : pieces) {
          parts.push_back(ClosedMeshMassProperties(h.vertices, h.triangles, object.density_kg_m3));
        }
        mp = CombineMassProperties(parts);
      }
      out.mass = mp;
      p_OB = mp.center_of_mass;
      if (cloud.model == CloudModel::kVoxelSpheres) {
        std::vector<Eigen::Vector3d> centers = VoxelCentroids(cloud.points, cloud.voxel_size_m);
        if (centers.size() > limits.max_voxel_spheres) {
          return absl::InvalidArgumentError(absl::StrCat("object cloud gives ", centers.size(), " voxel spheres at ",
                                                         cloud.voxel_size_m, " m voxels, over the cap of ",
                                                         limits.max_voxel_spheres, "; use a larger voxel_size_m"));
        }
        out.sphere_radius_m = 0.5 * cloud.voxel_size_m;
        for (const auto& c : centers) out.sphere_centers_B.push_back(c - p_OB);
      } else {
        for (const ConvexHull& h : pieces) {
          ConvexPiece piece;
          piece.triangles = h.triangles;
          // p_OP = vertex centroid (inside the hull); p_BP = p_OP - p_OB.
          Eigen::Vector3d p_OP = Eigen::Vector3d::Zero();
          for (const auto& v : h.vertices) p_OP += v;
          p_OP /= static_cast<double>(h.vertices.size());
          piece.p_BP = p_OP - p_OB;
          for (const auto& v : h.vertices) piece.vertices_P.push_back(v - p_OP);
          for (const auto& pl : h.planes) {
            // n.x_O = d  ->  n.(x_P + p_OP) = d  ->  n.x_P = d - n.p_OP
            piece.planes_P.emplace_back(pl.x(), pl.y(), pl.z(), pl.w() - pl.head<3>().dot(p_OP));
          }
          out.convex_pieces.push_back(std::move(piece));
        }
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
