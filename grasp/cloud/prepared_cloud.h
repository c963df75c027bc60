#pragma once
// The result of preprocessing one request's cloud, shared read-only by every later stage
// (synthesis, collision, features, metrics). Built once per request (DESIGN.md, request path 2).

#include <memory>
#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "grasp/cloud/kdtree.h"
#include "grasp/types.h"

namespace grasp {

/// The table band graspd, gen-data and the shipped models use (PreprocessOptions::
/// plane_weak_quantile): the hysteresis band. Measured on 42 held-out objects with the zoo
/// retrained on it (bench/README "The hysteresis table band, shipped"): top-1 satisfaction
/// +7.6 pp, held and satisfied +9.1 pp over the fixed band.
inline constexpr double kDefaultPlaneWeakQuantile = 0.001;

struct PreprocessOptions {
  Workspace workspace;                    ///< crop box in C (disabled by default)
  bool remove_table_plane = false;        ///< RANSAC plane removal (largest plane)
  double plane_distance_threshold_m = 0.01;  ///< RANSAC inlier distance; points up to it are table
  /// > 0: hysteresis band (grasp/cloud/table_band.h): points in (w, threshold] are kept when they
  /// connect to a point above the threshold through steps of <= plane_grow_radius_m, with w from
  /// this quantile of the points below the plane. 0 = the fixed band (every point within the
  /// threshold is table; models/zoo was trained with it until 2026-12-22).
  double plane_weak_quantile = kDefaultPlaneWeakQuantile;
  double plane_grow_radius_m = 0.006;
  int plane_max_iterations = 200;
  double voxel_size_m = 0.003;            ///< voxel-grid leaf size; <= 0 disables downsampling
  int normal_neighbours = 15;             ///< k for PCA normals
  /// Keep the input's normals (voxel-averaged, renormalized, not re-oriented) instead of
  /// estimating them; only when the input has normals. Points with a non-finite normal are dropped.
  bool use_input_normals = false;
  std::uint64_t seed = 0;                 ///< seeds RANSAC
  int num_threads = 1;                    ///< > 1 splits normal estimation over threads (same output)
};

/// Object frame O from PCA of the prepared points. The axes' signs follow the object, not C
/// (preprocess.cc, OrientAxis): toward where the object is taller above the removed table plane,
/// else toward the long tail of the points, else the largest component in C positive.
struct ObjectFrame {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();       ///< p_CO_C [m]
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();       ///< R_CO: columns major, middle, minor
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();    ///< PCA variances, descending [m^2]
  Eigen::Vector3d extent_min = Eigen::Vector3d::Zero();     ///< min coordinate along each axis in O [m]
  Eigen::Vector3d extent_max = Eigen::Vector3d::Zero();     ///< max coordinate along each axis in O [m]
  Eigen::Vector3d extents() const { return extent_max - extent_min; }
};

/// Counts of what preprocessing removed, for the response and logs.
struct PreprocessStats {
  std::size_t input_points = 0;
  std::size_t non_finite_removed = 0;
  std::size_t outside_workspace_removed = 0;
  std::size_t plane_removed = 0;
  std::size_t after_downsample = 0;
  std::optional<Plane> table_plane;       ///< the removed plane, if any
  double plane_weak_threshold_m = 0.0;    ///< lower edge of the kept band (= threshold for the fixed band)
  std::size_t plane_band_grown = 0;       ///< points inside the band kept by the hysteresis rule
};

/// Not copyable (owns the kd-tree over its own points); pass by const reference.
struct PreparedCloud {
  PointCloud cloud;                       ///< downsampled, finite, with unit normals oriented to the viewpoint
  std::unique_ptr<KdTree> tree;           ///< over cloud.points
  ObjectFrame frame;
  double voxel_size_m = 0.0;
  PreprocessStats stats;
};

/// Drops non-finite points, crops, optionally removes the table plane, voxel-downsamples,
/// estimates normals oriented toward the viewpoint, builds the kd-tree and the object frame.
/// Errors: INVALID_ARGUMENT for an empty cloud or one with nothing left after filtering.
absl::StatusOr<std::unique_ptr<PreparedCloud>> Preprocess(const PointCloud& input,
                                                          const PreprocessOptions& options);

}  // namespace grasp
