#pragma once
// Analytic point clouds for tests: points sampled uniformly by area on the surfaces of simple
// solids, with exact outward normals, optional colour, seeded noise and an optional
// visible-from-viewpoint filter. Shared by every test binary (tests/util/).
//
// Every solid is built in its own object frame O (axis of revolution = z, centred at the
// origin) and placed in the cloud frame C by SurfaceOptions::X_CO.

#include <array>
#include <cstdint>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "grasp/types.h"

namespace grasp::testutil {

struct SurfaceOptions {
  int num_points = 4000;            ///< samples drawn on the whole surface (before visibility culling)
  std::uint64_t seed = 1;           ///< seeds sampling and noise
  double noise_stddev_m = 0.0;      ///< isotropic Gaussian noise added to each coordinate [m]
  std::optional<std::array<std::uint8_t, 3>> color;  ///< fills PointCloud::rgb when set
  /// When set: keep only points whose outward normal faces this point in C (back-face culling,
  /// exact visibility for convex solids, approximate for the cup), and store it as the viewpoint.
  std::optional<Eigen::Vector3d> visible_from;
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();  ///< pose of the object in C
};

/// Cylinder of `radius`, `height` along z, centred at O; caps at z = +-height/2 when `caps`.
PointCloud SampleCylinder(double radius, double height, bool caps, const SurfaceOptions& options);

/// Box with full side lengths `size` along x, y, z, centred at O.
PointCloud SampleBox(const Eigen::Vector3d& size, const SurfaceOptions& options);

/// Sphere of `radius` centred at O.
PointCloud SampleSphere(double radius, const SurfaceOptions& options);

/// An open cup/mug standing on z = -height/2: outer and inner walls, a rim annulus, the bottom
/// (outside and inside faces) and an optional handle (a half torus on the +x side).
struct CupShape {
  double outer_radius = 0.04;
  double height = 0.10;
  double wall_thickness = 0.005;
  bool handle = false;
  double handle_major_radius = 0.03;   ///< torus centre-line radius, centred on the outer wall
  double handle_tube_radius = 0.006;
};
PointCloud SampleCup(const CupShape& shape, const SurfaceOptions& options);

/// Square patch of the plane z = 0 in O with side `side`, normals +z.
PointCloud SamplePlanePatch(double side, const SurfaceOptions& options);

/// Appends `b` to `a` (both must agree on having normals/rgb); keeps a's viewpoint.
void AppendCloud(const PointCloud& b, PointCloud* a);

}  // namespace grasp::testutil
