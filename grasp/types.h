#pragma once
// Core value types of graspd. No transport (protobuf/gRPC) appears in grasp/.
//
// Frames (Drake-style notation, stated once here):
//   C  the cloud frame: the frame the request's points are expressed in (camera/sensor frame,
//      named by PointCloud::frame_id). Every pose the core returns is expressed in C.
//   G  a grasp frame: origin at the centre of the closing region between the finger pads;
//      axes x = closing (from one finger to the other), y = axis (along the finger width),
//      z = approach (from the palm toward the object). R_CG has columns (closing, axis, approach).
//   O  the object frame of a prepared cloud: origin at the centroid, axes = principal axes
//      (major first), right-handed.
// Units: metres, radians, newtons, kilograms.
//
// All types here are copyable values.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace grasp {

/// A point cloud in frame C. `normals` and `rgb` are either empty or the same size as `points`.
struct PointCloud {
  std::vector<Eigen::Vector3f> points;            ///< p_CP_C [m]
  std::vector<Eigen::Vector3f> normals;           ///< unit normals in C (optional)
  std::vector<std::array<std::uint8_t, 3>> rgb;   ///< 8-bit sRGB colour (optional)
  Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();  ///< sensor origin in C [m]
  std::string frame_id;

  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool has_normals() const { return !normals.empty() && normals.size() == points.size(); }
  bool has_rgb() const { return !rgb.empty() && rgb.size() == points.size(); }
};

/// Parallel-jaw gripper dimensions. Geometry (in grasp frame G):
///  - closing region: box width x finger_width x finger_length centred at the origin;
///  - fingers: boxes finger_thickness x finger_width x finger_length centred at
///    x = +-(width/2 + finger_thickness/2);
///  - palm: box (width_max + 2 finger_thickness) x finger_width x palm_depth centred at
///    z = -(finger_length/2 + palm_depth/2).
struct GripperSpec {
  std::string name = "parallel_jaw_85";
  double max_width_m = 0.085;          ///< widest opening between the pads
  double min_width_m = 0.0;            ///< narrowest opening (fully closed)
  double finger_width_m = 0.02;        ///< pad extent along `axis` (y)
  double finger_length_m = 0.04;       ///< pad extent along `approach` (z)
  double finger_thickness_m = 0.01;    ///< finger extent along `closing` (x)
  double palm_depth_m = 0.02;          ///< palm extent along `approach`, behind the fingers
  double pre_grasp_distance_m = 0.05;  ///< stand-off along -approach before closing
  double max_grip_force_n = 20.0;      ///< force limit of each finger
};

/// An oriented box: centre and rotation in C, full side lengths along its own axes.
struct OrientedBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();          ///< p_CB_C [m]
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();    ///< R_CB
  Eigen::Vector3d size = Eigen::Vector3d::Zero();            ///< full extents [m]
};

/// A plane n.x + d = 0 in C, with n unit; the free half-space is n.x + d > 0.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
  double SignedDistance(const Eigen::Vector3d& p) const { return normal.dot(p) + offset; }
};

/// Scene obstacles the gripper must not touch, in C.
struct Scene {
  std::optional<Plane> table;
  std::vector<OrientedBox> boxes;
};

/// Axis-aligned crop box in C. Disabled when `enabled` is false.
struct Workspace {
  bool enabled = false;
  Eigen::Vector3d min = Eigen::Vector3d::Constant(-1e9);
  Eigen::Vector3d max = Eigen::Vector3d::Constant(1e9);
  bool Contains(const Eigen::Vector3f& p) const {
    return !enabled || ((p.cast<double>().array() >= min.array()).all() &&
                        (p.cast<double>().array() <= max.array()).all());
  }
};

/// One parallel-jaw grasp, X_CG plus the opening width.
struct Grasp {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();        ///< p_CG_C: closing-region centre [m]
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();    ///< R_CG, columns (closing, axis, approach)
  double width_m = 0.0;                                      ///< opening between the pads [m]
  std::uint32_t id = 0;

  Eigen::Vector3d closing() const { return rotation.col(0); }
  Eigen::Vector3d axis() const { return rotation.col(1); }
  Eigen::Vector3d approach() const { return rotation.col(2); }
};

}  // namespace grasp
