#include "grasp/gripper.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"

namespace grasp {

GripperBoxes MakeGripperBoxes(const Grasp& grasp, const GripperSpec& spec) {
  const Eigen::Matrix3d& R_CG = grasp.rotation;
  const Eigen::Vector3d& p_CG = grasp.position;
  const double w = grasp.width_m;
  const double t = spec.finger_thickness_m;
  GripperBoxes boxes;
  boxes.closing_region.center = p_CG;
  boxes.closing_region.rotation = R_CG;
  boxes.closing_region.size = {w, spec.finger_width_m, spec.finger_length_m};

  const Eigen::Vector3d finger_offset_C = R_CG.col(0) * (0.5 * w + 0.5 * t);
  boxes.left_finger = {p_CG - finger_offset_C, R_CG, {t, spec.finger_width_m, spec.finger_length_m}};
  boxes.right_finger = {p_CG + finger_offset_C, R_CG, {t, spec.finger_width_m, spec.finger_length_m}};

  // The palm spans the fully opened hand so it does not change with the grasp width.
  const Eigen::Vector3d palm_offset_C =
      -R_CG.col(2) * (0.5 * spec.finger_length_m + 0.5 * spec.palm_depth_m);
  boxes.palm = {p_CG + palm_offset_C, R_CG,
                {spec.max_width_m + 2.0 * t, spec.finger_width_m, spec.palm_depth_m}};
  return boxes;
}

namespace {

// GripperSim's opening on the approach: width + 2 open_clearance_m, at most max_width_m (never
// below the width itself).
double OpenedWidth(const Grasp& grasp, const GripperSpec& spec, double open_clearance_m) {
  return std::max(grasp.width_m, std::min(grasp.width_m + 2.0 * open_clearance_m, spec.max_width_m));
}

// Both fingers as boxes spanning |x| in [x_inner, x_outer] and z in [-L/2 - d, L/2] of G (the
// travel from the pre-grasp pose), and the palm extended by d along -z.
void SweepFingersAndPalm(const Grasp& grasp, const GripperSpec& spec, double x_inner, double x_outer,
                         GripperBoxes* boxes) {
  const Eigen::Matrix3d& R_CG = grasp.rotation;
  const double d = spec.pre_grasp_distance_m;
  const double x_mid = 0.5 * (x_inner + x_outer);
  const Eigen::Vector3d finger_size(x_outer - x_inner, spec.finger_width_m, spec.finger_length_m + d);
  const Eigen::Vector3d z_shift_C = -R_CG.col(2) * (0.5 * d);
  boxes->left_finger = {grasp.position - R_CG.col(0) * x_mid + z_shift_C, R_CG, finger_size};
  boxes->right_finger = {grasp.position + R_CG.col(0) * x_mid + z_shift_C, R_CG, finger_size};
  boxes->palm.center += z_shift_C;
  boxes->palm.size.z() += d;
}

}  // namespace

GripperBoxes MakeSweptGripperBoxes(const Grasp& grasp, const GripperSpec& spec, double open_clearance_m) {
  GripperBoxes boxes = MakeGripperBoxes(grasp, spec);
  // Finger: x in [w/2, open/2 + t] (closing sweep + opened finger).
  const double open = OpenedWidth(grasp, spec, open_clearance_m);
  SweepFingersAndPalm(grasp, spec, 0.5 * grasp.width_m, 0.5 * open + spec.finger_thickness_m, &boxes);
  return boxes;
}

GripperBoxes MakeApproachBoxes(const Grasp& grasp, const GripperSpec& spec, double open_clearance_m) {
  GripperBoxes boxes = MakeGripperBoxes(grasp, spec);
  // Finger: x in [open/2, open/2 + t] (the opened finger alone).
  const double open = OpenedWidth(grasp, spec, open_clearance_m);
  SweepFingersAndPalm(grasp, spec, 0.5 * open, 0.5 * open + spec.finger_thickness_m, &boxes);
  return boxes;
}

std::array<Eigen::Vector3d, 8> BoxCorners(const OrientedBox& box) {
  std::array<Eigen::Vector3d, 8> corners;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d local(((k & 1) ? 0.5 : -0.5) * box.size.x(), ((k & 2) ? 0.5 : -0.5) * box.size.y(),
                                ((k & 4) ? 0.5 : -0.5) * box.size.z());
    corners[static_cast<std::size_t>(k)] = box.center + box.rotation * local;
  }
  return corners;
}

double LowestCornerDistance(const GripperBoxes& boxes, const Plane& plane) {
  double lowest = std::numeric_limits<double>::infinity();
  for (const OrientedBox* part : {&boxes.palm, &boxes.left_finger, &boxes.right_finger}) {
    for (const Eigen::Vector3d& corner : BoxCorners(*part)) lowest = std::min(lowest, plane.SignedDistance(corner));
  }
  return lowest;
}

bool BoxContains(const OrientedBox& box, const Eigen::Vector3d& p_C, double margin) {
  // p_B = R_CB^T (p_C - p_CB)
  const Eigen::Vector3d p_B = box.rotation.transpose() * (p_C - box.center);
  const Eigen::Vector3d half = 0.5 * box.size.array() + margin;
  return (p_B.array().abs() <= half.array()).all();
}

namespace {
absl::Status CheckPositive(const char* name, double v) {
  if (!std::isfinite(v) || v <= 0.0) {
    return absl::InvalidArgumentError(absl::StrCat("gripper.", name, " must be finite and > 0, got ", v));
  }
  return absl::OkStatus();
}
}  // namespace

absl::Status ValidateGripperSpec(const GripperSpec& spec) {
  for (auto [name, v] : {std::pair<const char*, double>{"max_width_m", spec.max_width_m},
                         {"finger_width_m", spec.finger_width_m},
                         {"finger_length_m", spec.finger_length_m},
                         {"finger_thickness_m", spec.finger_thickness_m},
                         {"palm_depth_m", spec.palm_depth_m},
                         {"max_grip_force_n", spec.max_grip_force_n}}) {
    if (auto s = CheckPositive(name, v); !s.ok()) return s;
  }
  if (!std::isfinite(spec.min_width_m) || spec.min_width_m < 0.0 || spec.min_width_m > spec.max_width_m) {
    return absl::InvalidArgumentError(absl::StrCat("gripper.min_width_m must be in [0, max_width_m=",
                                                   spec.max_width_m, "], got ", spec.min_width_m));
  }
  if (!std::isfinite(spec.pre_grasp_distance_m) || spec.pre_grasp_distance_m < 0.0) {
    return absl::InvalidArgumentError(
        absl::StrCat("gripper.pre_grasp_distance_m must be finite and >= 0, got ", spec.pre_grasp_distance_m));
  }
  return absl::OkStatus();
}

absl::Status ValidateGrasp(const Grasp& grasp, double tol) {
  if (!grasp.position.allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat("grasp ", grasp.id, ": position (", grasp.position.x(), ", ",
                                                   grasp.position.y(), ", ", grasp.position.z(),
                                                   ") is not finite"));
  }
  if (!grasp.rotation.allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat("grasp ", grasp.id, ": orientation is not finite"));
  }
  const double ortho_err = (grasp.rotation.transpose() * grasp.rotation - Eigen::Matrix3d::Identity()).norm();
  if (ortho_err > tol || grasp.rotation.determinant() < 0.0) {
    return absl::InvalidArgumentError(absl::StrCat("grasp ", grasp.id,
                                                   ": rotation is not orthonormal/right-handed (|R^T R - I| = ",
                                                   ortho_err, ", det = ", grasp.rotation.determinant(), ")"));
  }
  if (!std::isfinite(grasp.width_m) || grasp.width_m < 0.0) {
    return absl::InvalidArgumentError(
        absl::StrCat("grasp ", grasp.id, ": width_m must be finite and >= 0, got ", grasp.width_m));
  }
  return absl::OkStatus();
}

}  // namespace grasp
