#include "sim/camera/depth_camera.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

#include "absl/strings/str_cat.h"

namespace graspd::sim {

CameraIntrinsics CameraIntrinsics::KinectLike(int width, int height) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  // Scale the 640 x 480 Kinect model; pixel centres at integers: c' = (c + 0.5) s - 0.5.
  const double sx = width / 640.0, sy = height / 480.0;
  k.fx = 525.0 * sx;
  k.fy = 525.0 * sy;
  k.cx = (319.5 + 0.5) * sx - 0.5;
  k.cy = (239.5 + 0.5) * sy - 0.5;
  return k;
}

absl::Status CameraIntrinsics::Validate() const {
  if (width < 1 || width > 4096 || height < 1 || height > 4096) {
    return absl::InvalidArgumentError(absl::StrCat("camera size must be in [1, 4096]^2, got ", width, "x", height));
  }
  if (!std::isfinite(fx) || !std::isfinite(fy) || fx <= 0.0 || fy <= 0.0) {
    return absl::InvalidArgumentError(absl::StrCat("camera focal lengths must be finite and > 0, got fx=", fx, " fy=", fy));
  }
  if (!std::isfinite(cx) || !std::isfinite(cy)) {
    return absl::InvalidArgumentError(absl::StrCat("camera principal point must be finite, got ", cx, ", ", cy));
  }
  return absl::OkStatus();
}

Eigen::Isometry3d CameraPose::X_WC() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R_WC;
  X.translation() = p_WC;
  return X;
}

CameraPose CameraPose::LookAt(const Eigen::Vector3d& eye_W, const Eigen::Vector3d& target_W,
                              const Eigen::Vector3d& up_W) {
  CameraPose pose;
  pose.p_WC = eye_W;
  const Eigen::Vector3d z = (target_W - eye_W).normalized();  // forward
  Eigen::Vector3d x = z.cross(up_W);                            // right
  if (x.norm() < 1e-9) x = z.cross(Eigen::Vector3d::UnitX());
  if (x.norm() < 1e-9) x = z.cross(Eigen::Vector3d::UnitY());
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // down in the image
  pose.R_WC.col(0) = x;
  pose.R_WC.col(1) = y;
  pose.R_WC.col(2) = z;
  return pose;
}

CameraPose RandomViewpoint(const ViewSphere& s, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double d = s.min_distance_m + (s.max_distance_m - s.min_distance_m) * uni(rng);
  const double azimuth = 2.0 * M_PI * uni(rng);
  const double elevation = s.min_elevation_rad + (s.max_elevation_rad - s.min_elevation_rad) * uni(rng);
  Eigen::Vector3d target = s.target_W;
  for (int k = 0; k < 3; ++k) target[k] += s.target_jitter_m * (2.0 * uni(rng) - 1.0);
  // eye = target + d (cos(el) cos(az), cos(el) sin(az), sin(el))
  const Eigen::Vector3d eye = target + d * Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                                           std::cos(elevation) * std::sin(azimuth),
                                                           std::sin(elevation));
  return CameraPose::LookAt(eye, target);
}

absl::Status RenderOptions::Validate() const {
  if (!std::isfinite(depth_noise_stddev_m) || depth_noise_stddev_m < 0.0 || depth_noise_stddev_m > 0.1) {
    return absl::InvalidArgumentError(
        absl::StrCat("depth_noise_stddev_m must be in [0, 0.1], got ", depth_noise_stddev_m));
  }
  if (!std::isfinite(min_depth_m) || !std::isfinite(max_depth_m) || min_depth_m < 0.0 || max_depth_m <= min_depth_m) {
    return absl::InvalidArgumentError(
        absl::StrCat("need 0 <= min_depth_m < max_depth_m, got ", min_depth_m, ", ", max_depth_m));
  }
  if (!std::isfinite(table_half_extent_m) || table_half_extent_m <= 0.0) {
    return absl::InvalidArgumentError(absl::StrCat("table_half_extent_m must be > 0, got ", table_half_extent_m));
  }
  return absl::OkStatus();
}

absl::StatusOr<MeshRenderer> MeshRenderer::Create(LabelledMesh mesh_W) {
  if (auto s = ValidateLabelledMesh(mesh_W); !s.ok()) return s;
  MeshRenderer r;
  r.mesh_ = std::move(mesh_W);
  r.bvh_ = TriangleBvh(r.mesh_.mesh);
  r.face_normals_.reserve(r.mesh_.mesh.triangles.size());
  for (const auto& t : r.mesh_.mesh.triangles) {
    const auto& v = r.mesh_.mesh.vertices;
    const Eigen::Vector3d n = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]);
    r.face_normals_.push_back(n.norm() > 0.0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ());
  }
  return r;
}

absl::StatusOr<RenderedCloud> MeshRenderer::Render(const CameraPose& camera, const CameraIntrinsics& k,
                                                   const RenderOptions& o) const {
  if (auto s = k.Validate(); !s.ok()) return s;
  if (auto s = o.Validate(); !s.ok()) return s;
  if (!camera.R_WC.allFinite() || !camera.p_WC.allFinite() ||
      (camera.R_WC.transpose() * camera.R_WC - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      camera.R_WC.determinant() < 0.0) {
    return absl::InvalidArgumentError("camera pose must be finite with R_WC orthonormal and right-handed");
  }
  const std::size_t n = static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height);
  RenderedCloud out;
  out.width = k.width;
  out.height = k.height;
  out.camera = camera;
  out.frame = o.frame;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  out.cloud.points.assign(n, Eigen::Vector3f::Constant(nan));
  out.cloud.rgb.assign(n, {0, 0, 0});
  if (o.with_normals) out.cloud.normals.assign(n, Eigen::Vector3f::Constant(nan));
  out.cloud.frame_id = o.frame_id;
  out.cloud.viewpoint = o.frame == CloudFrame::kWorld ? Eigen::Vector3f(camera.p_WC.cast<float>()) : Eigen::Vector3f::Zero();
  out.labels.assign(n, PartLabel::kNone);
  out.triangle.assign(n, -1);

  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Eigen::Vector3d& o_W = camera.p_WC;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * k.width + u;
      // d_C = ((u - cx) / fx, (v - cy) / fy, 1): the ray parameter t is the depth z_C.
      const Eigen::Vector3d d_C((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d d_W = camera.R_WC * d_C;
      double t = o.max_depth_m;
      bool hit = false, table = false;
      std::int32_t tri = -1;
      if (auto h = bvh_.Intersect(o_W, d_W, o.min_depth_m, o.max_depth_m)) {
        t = h->t;
        tri = static_cast<std::int32_t>(h->triangle);
        hit = true;
      }
      if (o.render_table && o_W.z() > 0.0 && d_W.z() < 0.0) {
        // Table z = 0: o_z + t d_z = 0 -> t = -o_z / d_z.
        const double t_table = -o_W.z() / d_W.z();
        const Eigen::Vector3d p = o_W + t_table * d_W;
        if (t_table > o.min_depth_m && t_table < t && std::abs(p.x()) <= o.table_half_extent_m &&
            std::abs(p.y()) <= o.table_half_extent_m) {
          t = t_table;
          hit = true;
          table = true;
          tri = -1;
        }
      }
      if (!hit) continue;
      const Eigen::Vector3d n_W = table ? Eigen::Vector3d::UnitZ() : face_normals_[tri];
      // Noise: z_C' = z_C + sigma N(0, 1); the point stays on the ray, p_C' = z_C' d_C.
      double z = t;
      if (o.depth_noise_stddev_m > 0.0) z = std::max(1e-6, t + o.depth_noise_stddev_m * noise(rng));
      const Eigen::Vector3d p_C = z * d_C;
      const Eigen::Vector3d p_out = o.frame == CloudFrame::kWorld ? Eigen::Vector3d(o_W + camera.R_WC * p_C) : p_C;
      out.cloud.points[i] = p_out.cast<float>();
      const PartLabel label = table ? PartLabel::kTable : mesh_.labels[tri];
      out.labels[i] = label;
      out.triangle[i] = tri;
      Rgb rgb = table ? o.table_rgb : mesh_.ColorOf(label);
      // The normal that faces the camera: n . d <= 0.
      const Eigen::Vector3d n_facing_W = n_W.dot(d_W) > 0.0 ? Eigen::Vector3d(-n_W) : n_W;
      if (o.shade) {
        const double lambert = std::abs(n_W.dot(d_W.normalized()));
        for (auto& c : rgb) c = static_cast<std::uint8_t>(std::clamp(c * (0.35 + 0.65 * lambert), 0.0, 255.0));
      }
      out.cloud.rgb[i] = rgb;
      if (o.with_normals) {
        const Eigen::Vector3d n_out =
            o.frame == CloudFrame::kWorld ? n_facing_W : Eigen::Vector3d(camera.R_WC.transpose() * n_facing_W);
        out.cloud.normals[i] = n_out.cast<float>();
      }
      if (table) {
        ++out.num_table_points;
      } else {
        ++out.num_object_points;
      }
    }
  }
  return out;
}

absl::StatusOr<RenderedCloud> RenderDepthCloud(const LabelledMesh& mesh_W, const CameraPose& camera,
                                               const CameraIntrinsics& intrinsics, const RenderOptions& options) {
  auto renderer = MeshRenderer::Create(mesh_W);
  if (!renderer.ok()) return renderer.status();
  return renderer->Render(camera, intrinsics, options);
}

grasp::PointCloud DenseCloud(const RenderedCloud& r, bool drop_table, std::vector<PartLabel>* labels) {
  grasp::PointCloud out;
  out.viewpoint = r.cloud.viewpoint;
  out.frame_id = r.cloud.frame_id;
  if (labels) labels->clear();
  const bool normals = r.cloud.has_normals();
  for (std::size_t i = 0; i < r.cloud.points.size(); ++i) {
    if (!r.cloud.points[i].allFinite()) continue;
    if (drop_table && r.labels[i] == PartLabel::kTable) continue;
    out.points.push_back(r.cloud.points[i]);
    out.rgb.push_back(r.cloud.rgb[i]);
    if (normals) out.normals.push_back(r.cloud.normals[i]);
    if (labels) labels->push_back(r.labels[i]);
  }
  return out;
}

}  // namespace graspd::sim
