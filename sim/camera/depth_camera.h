#pragma once
// A virtual depth camera: renders a LabelledMesh (optionally standing on a table) by ray casting
// into an organized, coloured, partial point cloud -- the kind of cloud a Kinect-style sensor
// gives the service (DESIGN.md "Training data").
//
// Frames: W world = the mesh's frame O (z up, table = plane z = 0 of W). C camera optical frame:
// x right, y down, z forward (ROS/OpenCV). X_WC = CameraPose places C in W.
// Pixel (u, v) (u column, v row, centres at integer coordinates, OpenCV convention) looks along
// d_C = ((u - cx) / fx, (v - cy) / fy, 1); a hit at depth z_C gives p_C = z_C d_C.
// Noise (Kinect-like axial noise): z_C' = z_C + N(0, sigma^2), the point stays on its pixel's ray:
//   p_C' = z_C' d_C, so |z_C' - z_C| has mean sigma sqrt(2 / pi).
// Output cloud: `width * height` points, row-major (index = v * width + u); a pixel that hits
// nothing (or lies outside [min_depth, max_depth]) holds NaN coordinates, rgb (0, 0, 0), label
// kNone, triangle -1. Points, normals and viewpoint are in C (CloudFrame::kCamera, viewpoint 0)
// or in W (kWorld, viewpoint = camera origin p_WC). Only surfaces facing the camera are seen for
// a closed mesh viewed from outside (the nearest hit of a ray from outside a closed solid enters it).
// Determinism: same inputs and seed -> identical cloud (noise drawn in pixel order, std::mt19937_64).
// Cost: one BVH query per pixel; 320 x 240 on a 2-5k-triangle object ~ 10 ms (Release, one core).

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "grasp/types.h"
#include "sim/camera/ray_caster.h"
#include "sim/objects/labelled_mesh.h"

namespace graspd::sim {

struct CameraIntrinsics {
  int width = 320;
  int height = 240;
  double fx = 262.5, fy = 262.5;  ///< [pixels]; default = a 640x480 Kinect (f 525) halved
  double cx = 159.5, cy = 119.5;
  /// A Kinect-like camera (640x480, f 525, centre 319.5/239.5) scaled to width x height.
  static CameraIntrinsics KinectLike(int width, int height);
  /// width/height in [1, 4096], focal lengths finite > 0, principal point finite.
  absl::Status Validate() const;
};

/// X_WC: the camera optical frame C in W.
struct CameraPose {
  Eigen::Matrix3d R_WC = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_WC = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_WC() const;
  /// Camera at `eye` looking at `target`, image "up" toward `up_W` (z_C = forward, x_C = z_C x up,
  /// y_C = z_C x x_C: down in the image). Falls back to up = x_W when forward is parallel to up.
  static CameraPose LookAt(const Eigen::Vector3d& eye_W, const Eigen::Vector3d& target_W,
                           const Eigen::Vector3d& up_W = Eigen::Vector3d::UnitZ());
};

/// Random viewpoints on a sphere (shell) around a target, above the table.
struct ViewSphere {
  Eigen::Vector3d target_W = Eigen::Vector3d::Zero();
  double min_distance_m = 0.45, max_distance_m = 0.75;
  double min_elevation_rad = 0.35, max_elevation_rad = 1.2;  ///< above the xy plane (20..69 deg)
  double target_jitter_m = 0.0;  ///< uniform jitter of the look-at point per axis
};

/// Camera at distance d ~ U[min, max], azimuth ~ U[0, 2 pi), elevation ~ U[min, max] from the
/// target, looking at the (jittered) target. Seeded (std::mt19937_64).
CameraPose RandomViewpoint(const ViewSphere& sphere, std::uint64_t seed);

enum class CloudFrame { kCamera, kWorld };

struct RenderOptions {
  double depth_noise_stddev_m = 0.0;  ///< sigma of the axial noise
  std::uint64_t seed = 0;             ///< noise seed
  bool render_table = true;           ///< the plane z = 0 of W, a square of half side table_half_extent_m
  double table_half_extent_m = 0.6;
  Rgb table_rgb = {120, 100, 80};
  CloudFrame frame = CloudFrame::kCamera;
  bool with_normals = false;          ///< true face normals (facing the camera), in the cloud's frame
  bool shade = false;                 ///< rgb *= 0.35 + 0.65 |n . view| (a head light), else flat part colours
  double min_depth_m = 0.05, max_depth_m = 4.0;
  std::string frame_id = "camera";
  absl::Status Validate() const;
};

struct RenderedCloud {
  grasp::PointCloud cloud;           ///< organized: width * height points (NaN = no return)
  int width = 0, height = 0;
  std::vector<PartLabel> labels;     ///< per point: the part hit, kTable, or kNone
  std::vector<std::int32_t> triangle;  ///< per point: mesh triangle index, -1 none/table
  CameraPose camera;                 ///< X_WC used
  CloudFrame frame = CloudFrame::kCamera;
  std::size_t num_object_points = 0;  ///< points on the mesh
  std::size_t num_table_points = 0;
};

/// A mesh with its BVH, built once and rendered from many viewpoints (const, thread-safe).
class MeshRenderer {
 public:
  /// INVALID_ARGUMENT if the mesh fails ValidateLabelledMesh.
  static absl::StatusOr<MeshRenderer> Create(LabelledMesh mesh_W);

  /// INVALID_ARGUMENT for bad intrinsics/options or a non-finite/non-orthonormal pose.
  absl::StatusOr<RenderedCloud> Render(const CameraPose& camera, const CameraIntrinsics& intrinsics,
                                       const RenderOptions& options) const;

  const LabelledMesh& mesh() const { return mesh_; }

 private:
  MeshRenderer() = default;
  LabelledMesh mesh_;
  TriangleBvh bvh_;
  std::vector<Eigen::Vector3d> face_normals_;
};

/// One-shot form: MeshRenderer::Create(mesh) then Render.
absl::StatusOr<RenderedCloud> RenderDepthCloud(const LabelledMesh& mesh_W, const CameraPose& camera,
                                               const CameraIntrinsics& intrinsics, const RenderOptions& options);

/// The finite points only (in pixel order), with their labels in `labels` if not null; table
/// points are kept unless `drop_table`.
grasp::PointCloud DenseCloud(const RenderedCloud& rendered, bool drop_table = false,
                             std::vector<PartLabel>* labels = nullptr);

}  // namespace graspd::sim
