// Range image of the observed surface seen from the viewpoint (occlusion_map.h for the model).

#include "grasp/collision/occlusion_map.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace grasp {
namespace {

constexpr int kMaxPixelsPerSide = 2048;  // a wider image coarsens the pixels instead

}  // namespace

OcclusionMap::OcclusionMap(const PreparedCloud& cloud, const OcclusionMapOptions& options) : options_(options) {
  const std::vector<Eigen::Vector3f>& points = cloud.cloud.points;
  const double voxel = cloud.voxel_size_m > 0 ? cloud.voxel_size_m : 0.003;
  if (options_.footprint_m <= 0) options_.footprint_m = voxel;
  if (options_.surface_margin_m <= 0) options_.surface_margin_m = 2.0 * voxel;
  if (points.empty()) return;
  viewpoint_ = cloud.cloud.viewpoint.cast<double>();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : points) centroid += p.cast<double>();
  centroid /= static_cast<double>(points.size());
  double radius = 0.0;
  for (const auto& p : points) radius = std::max(radius, (p.cast<double>() - centroid).norm());
  const double range_c = (centroid - viewpoint_).norm();
  // A viewpoint among the points has no single view direction (or the cloud was not captured
  // from there): nothing is treated as occluded.
  if (!(range_c > radius) || !std::isfinite(range_c)) return;
  f_ = (centroid - viewpoint_) / range_c;
  // e1, e2: any orthonormal pair orthogonal to f (fixed per f, like synthesis' tangent basis).
  Eigen::Index k;
  f_.cwiseAbs().minCoeff(&k);
  e1_ = f_.cross(Eigen::Vector3d::Unit(k)).normalized();
  e2_ = f_.cross(e1_);
  if (options_.pixel_angle_rad <= 0) options_.pixel_angle_rad = 0.5 * voxel / range_c;

  // Tangent coordinates and ranges; every point is in front of the camera since range_c > radius.
  std::vector<Eigen::Vector3d> uwr(points.size());  // (u, w, range)
  std::vector<double> reach(points.size());         // footprint in tangent units
  double u_lo = std::numeric_limits<double>::infinity(), u_hi = -u_lo, w_lo = u_lo, w_hi = -u_lo;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d d = points[i].cast<double>() - viewpoint_;
    const double z = d.dot(f_);
    uwr[i] = {d.dot(e1_) / z, d.dot(e2_) / z, d.norm()};
    reach[i] = options_.footprint_m / z;
    u_lo = std::min(u_lo, uwr[i].x() - reach[i]);
    u_hi = std::max(u_hi, uwr[i].x() + reach[i]);
    w_lo = std::min(w_lo, uwr[i].y() - reach[i]);
    w_hi = std::max(w_hi, uwr[i].y() + reach[i]);
  }
  double pix = options_.pixel_angle_rad;
  pix = std::max({pix, (u_hi - u_lo) / kMaxPixelsPerSide, (w_hi - w_lo) / kMaxPixelsPerSide});
  options_.pixel_angle_rad = pix;
  u0_ = u_lo;
  w0_ = w_lo;
  cols_ = static_cast<int>(std::ceil((u_hi - u_lo) / pix)) + 1;
  rows_ = static_cast<int>(std::ceil((w_hi - w_lo) / pix)) + 1;
  ranges_.assign(static_cast<std::size_t>(cols_) * static_cast<std::size_t>(rows_),
                 std::numeric_limits<float>::infinity());
  // Splat: every pixel whose centre lies within the point's footprint disc.
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double u = uwr[i].x(), w = uwr[i].y(), r = reach[i];
    const int c_lo = std::max(0, static_cast<int>(std::floor((u - r - u0_) / pix)));
    const int c_hi = std::min(cols_ - 1, static_cast<int>(std::floor((u + r - u0_) / pix)));
    const int r_lo = std::max(0, static_cast<int>(std::floor((w - r - w0_) / pix)));
    const int r_hi = std::min(rows_ - 1, static_cast<int>(std::floor((w + r - w0_) / pix)));
    const float range = static_cast<float>(uwr[i].z());
    for (int row = r_lo; row <= r_hi; ++row) {
      const double dw = w0_ + (row + 0.5) * pix - w;
      for (int col = c_lo; col <= c_hi; ++col) {
        const double du = u0_ + (col + 0.5) * pix - u;
        if (du * du + dw * dw > r * r) continue;
        float& cell = ranges_[static_cast<std::size_t>(row) * cols_ + col];
        cell = std::min(cell, range);
      }
    }
  }
}

bool OcclusionMap::Pixel(const Eigen::Vector3d& x, int* col, int* row, double* range) const {
  if (ranges_.empty()) return false;
  const Eigen::Vector3d d = x - viewpoint_;
  const double z = d.dot(f_);
  if (!(z > 1e-9)) return false;
  const double c = std::floor((d.dot(e1_) / z - u0_) / options_.pixel_angle_rad);
  const double r = std::floor((d.dot(e2_) / z - w0_) / options_.pixel_angle_rad);
  if (!(c >= 0 && c < cols_ && r >= 0 && r < rows_)) return false;
  *col = static_cast<int>(c);
  *row = static_cast<int>(r);
  *range = d.norm();
  return true;
}

double OcclusionMap::DepthBehindSurface(const Eigen::Vector3d& x) const {
  int col = 0, row = 0;
  double range = 0.0;
  if (!Pixel(x, &col, &row, &range)) return std::numeric_limits<double>::quiet_NaN();
  const float surface = ranges_[static_cast<std::size_t>(row) * cols_ + col];
  if (!std::isfinite(surface)) return std::numeric_limits<double>::quiet_NaN();
  return range - surface;
}

bool OcclusionMap::Occluded(const Eigen::Vector3d& x) const {
  const double depth = DepthBehindSurface(x);  // NaN compares false
  return depth > options_.surface_margin_m && (options_.max_depth_m <= 0 || depth <= options_.max_depth_m);
}

double OcclusionMap::OccludedFraction(const OrientedBox& box, double step_m, double stop_above) const {
  if (ranges_.empty()) return 0.0;
  int n[3];
  for (int k = 0; k < 3; ++k) {
    n[k] = std::max(2, static_cast<int>(std::ceil(box.size[k] / std::max(step_m, 1e-4))));
  }
  const int total = n[0] * n[1] * n[2];
  const double allowed = stop_above * total;
  // The samples' camera-frame coordinates a = (d.e1, d.e2, d.f), d = x - viewpoint, are affine in
  // the grid indices: a = a0 + i A_0 + j A_1 + l A_2. Stepping them costs three additions per
  // sample instead of a rotation and three dot products; the occlusion test then needs one
  // reciprocal (u = a_x / a_z, w = a_y / a_z) and compares squared ranges, so no square root:
  //   margin < |a| - r_s <= max_depth  <=>  (r_s + margin)^2 < |a|^2 <= (r_s + max_depth)^2.
  // Same verdict as Occluded() up to rounding at the pixel and depth boundaries.
  Eigen::Matrix3d to_camera;
  to_camera.row(0) = e1_.transpose();
  to_camera.row(1) = e2_.transpose();
  to_camera.row(2) = f_.transpose();
  Eigen::Vector3d first_local, step[3];
  for (int k = 0; k < 3; ++k) {
    first_local[k] = (0.5 / n[k] - 0.5) * box.size[k];
    step[k] = to_camera * box.rotation.col(k) * (box.size[k] / n[k]);
  }
  const Eigen::Vector3d a0 = to_camera * (box.center + box.rotation * first_local - viewpoint_);
  const double inv_pix = 1.0 / options_.pixel_angle_rad;
  const double margin = options_.surface_margin_m, max_depth = options_.max_depth_m;
  int occluded = 0;
  for (int i = 0; i < n[0]; ++i) {
    for (int j = 0; j < n[1]; ++j) {
      Eigen::Vector3d a = a0 + i * step[0] + j * step[1];
      for (int l = 0; l < n[2]; ++l, a += step[2]) {
        if (!(a.z() > 1e-9)) continue;
        const double inv_z = 1.0 / a.z();
        const double c = std::floor((a.x() * inv_z - u0_) * inv_pix);
        const double r = std::floor((a.y() * inv_z - w0_) * inv_pix);
        if (!(c >= 0 && c < cols_ && r >= 0 && r < rows_)) continue;
        const double surface = ranges_[static_cast<std::size_t>(r) * cols_ + static_cast<std::size_t>(c)];
        if (!std::isfinite(surface)) continue;
        const double range2 = a.squaredNorm();
        const double near = surface + margin;
        if (!(range2 > near * near)) continue;
        if (max_depth > 0 && range2 > (surface + max_depth) * (surface + max_depth)) continue;
        if (++occluded > allowed) return static_cast<double>(occluded) / total;
      }
    }
  }
  return static_cast<double>(occluded) / total;
}

}  // namespace grasp
