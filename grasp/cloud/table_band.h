#pragma once
// Which points above a fitted table plane preprocessing keeps (Preprocess step 3).
//
// Fixed band (PreprocessOptions::plane_weak_quantile = 0): keep d > threshold, with
// d the signed distance to the plane (positive on the viewpoint's side) and threshold the RANSAC
// inlier distance (plane_distance_threshold_m, 10 mm). A flat object lying on the table (a pen
// 11 mm tall, a knife 11-16 mm) lies mostly inside that band: on rendered clouds with 1 mm depth
// noise it kept 9-70 % of such objects' points (bench/README.md "Not done: the table-plane band").
//
// Hysteresis band (plane_weak_quantile = q > 0; the default, kDefaultPlaneWeakQuantile = 0.001),
// as in Canny's edge thresholds:
//   seeds  = points with d > threshold                                (surely not table)
//   weak   = points with w < d <= threshold,  w = clamp(-Q_q(d | -threshold <= d < 0), floor, threshold)
//            (Q_q = the q-quantile: only the table lies below its own plane, so the spread of
//            those points is the table's noise, mirrored to the side above it)
//   kept   = seeds + the weak points connected to a seed by a chain of weak points, each step
//            at most grow_radius_m (table remnants in the band, not touching the object, go).
// A mirrored noise estimate, not a Gaussian one: real tables are heavy-tailed above the plane
// only (table_mug.pcd: 0.1 % quantile -2.9 mm, 99.9 % +9.0 mm), so a band from the sd of all
// inliers (2.5 mm there) left remnants; the connectivity removes what the band lets through.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace grasp {

struct TableBandOptions {
  double threshold_m = 0.01;      ///< strong threshold (the RANSAC inlier distance)
  double weak_quantile = 0.0;     ///< q of the below-plane points; 0 = the fixed band
  double weak_floor_m = 0.001;    ///< lower bound of the weak threshold w
  double grow_radius_m = 0.006;   ///< step of a chain from a seed through weak points
};

struct TableBand {
  std::vector<char> keep;          ///< per point
  double weak_threshold_m = 0.0;   ///< w (= threshold_m for the fixed band)
  std::size_t grown = 0;           ///< weak points kept (connected to a seed)
  std::size_t weak_dropped = 0;    ///< weak points not connected to any seed
};

/// The range every entry point checks for a band quantile (request, server default, gen-data,
/// Preprocess): OK for q in [0, 0.5); else INVALID_ARGUMENT "<field> must be in [0, 0.5), got q"
/// (NaN included). At q >= 0.5 the weak threshold would be the median of the table's noise.
absl::Status ValidatePlaneWeakQuantile(double q, absl::string_view field);

/// `points` and `distance` (signed, to the plane) have one entry per point. Deterministic.
TableBand SelectAboveTable(const std::vector<Eigen::Vector3f>& points, const std::vector<double>& distance,
                           const TableBandOptions& options);

}  // namespace grasp
