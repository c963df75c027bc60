#pragma once
// Space the sensor did not see: the points that lie behind the observed surface along the ray
// from the cloud's viewpoint (PointCloud::viewpoint). A depth camera sees only the front of an
// object; its back may be anywhere in that shadow, so a gripper part that moves through it may hit
// the object (GPD, ten Pas et al. 2017, treats the occluded voxels as obstacles the same way).
//
// Model: a range image seen from the viewpoint v. Directions are projected on the plane
// orthogonal to f = unit(centroid - v) (tangent coordinates u = d.e1 / d.f, w = d.e2 / d.f with
// d = p - v); one pixel spans pixel_angle (default: half a voxel at the centroid's range). Each
// observed point p_i writes its range |p_i - v| into every pixel within its footprint, a disc of
// radius footprint_m (default: one voxel, which closes the gaps between voxel-grid neighbours)
// seen at its range; a pixel keeps its smallest range (the first surface on those rays).
// A point x with ray range r_x is occluded iff its pixel holds a range r_s and
//   surface_margin_m < r_x - r_s <= max_depth_m   (max_depth_m <= 0: no upper limit).
// Points in front of the surface, on rays that meet no observed point, or behind the camera are
// not occluded. The table plane is removed before this (the scene's table is its own obstacle).
//
// Copyable value, built once per request; queries are const and thread-safe.

#include <vector>

#include <Eigen/Core>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/types.h"

namespace grasp {

struct OcclusionMapOptions {
  double pixel_angle_rad = 0.0;   ///< <= 0: 0.5 x voxel / (range of the cloud's centroid)
  double footprint_m = 0.0;       ///< radius each observed point covers; <= 0: one voxel (3 mm undownsampled)
  double surface_margin_m = 0.0;  ///< depth behind the surface below which a point is not occluded; <= 0: two voxels
  double max_depth_m = 0.0;       ///< deepest occluded point behind the surface; <= 0: unlimited
};

class OcclusionMap {
 public:
  /// An empty map (nothing occluded) for an empty cloud or a viewpoint inside the cloud's
  /// bounding sphere (no single view direction).
  OcclusionMap(const PreparedCloud& cloud, const OcclusionMapOptions& options = {});

  /// r_x - r_s for x (how far behind the first observed surface on x's ray, negative in front);
  /// NaN when x's ray meets no observed point or x is behind the camera.
  double DepthBehindSurface(const Eigen::Vector3d& x) const;
  bool Occluded(const Eigen::Vector3d& x) const;

  /// Occluded share of `box`, sampled on a regular grid of about `step_m` spacing (at least 2
  /// samples per side, sample centres inside the box). Stops counting once more than
  /// `stop_above` of the samples are occluded (returns a value > stop_above then).
  double OccludedFraction(const OrientedBox& box, double step_m, double stop_above = 1.0) const;

  bool empty() const { return ranges_.empty(); }
  const OcclusionMapOptions& options() const { return options_; }  ///< defaults resolved

 private:
  bool Pixel(const Eigen::Vector3d& x, int* col, int* row, double* range) const;

  OcclusionMapOptions options_;
  Eigen::Vector3d viewpoint_ = Eigen::Vector3d::Zero(), f_ = Eigen::Vector3d::UnitZ(), e1_ = Eigen::Vector3d::UnitX(),
                  e2_ = Eigen::Vector3d::UnitY();
  double u0_ = 0.0, w0_ = 0.0;  // tangent coordinates of pixel (0, 0)'s corner
  int cols_ = 0, rows_ = 0;
  std::vector<float> ranges_;  // rows_ x cols_, +inf where no point projects
};

}  // namespace grasp
