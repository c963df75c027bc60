#include "sim/shake_options.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace graspd::sim {
namespace {

absl::Status Positive(const char* name, double v) {
  if (!std::isfinite(v) || v <= 0.0) {
    return absl::InvalidArgumentError(absl::StrCat(name, " must be finite and > 0, got ", v));
  }
  return absl::OkStatus();
}

absl::Status NonNegative(const char* name, double v) {
  if (!std::isfinite(v) || v < 0.0) {
    return absl::InvalidArgumentError(absl::StrCat(name, " must be finite and >= 0, got ", v));
  }
  return absl::OkStatus();
}

absl::Status UnitAxis(const char* name, const Eigen::Vector3d& v) {
  if (!v.allFinite() || v.norm() < 1e-9) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, " must be a finite non-zero vector, got (", v.x(), ", ", v.y(), ", ", v.z(), ")"));
  }
  return absl::OkStatus();
}

#define GRASPD_RETURN_IF_ERROR(expr)       \
  do {                                     \
    if (absl::Status _s = (expr); !_s.ok()) \
      return _s;                           \
  } while (0)

}  // namespace

absl::Status ShakeProtocol::Validate(const grasp::GripperSpec& spec) const {
  GRASPD_RETURN_IF_ERROR(Positive("protocol.approach_duration_s", approach_duration_s));
  GRASPD_RETURN_IF_ERROR(NonNegative("protocol.open_clearance_m", open_clearance_m));
  GRASPD_RETURN_IF_ERROR(Positive("protocol.close_duration_s", close_duration_s));
  GRASPD_RETURN_IF_ERROR(Positive("protocol.close_speed_mps", close_speed_mps));
  GRASPD_RETURN_IF_ERROR(NonNegative("protocol.grip_force_n", grip_force_n));
  if (grip_force_n > spec.max_grip_force_n) {
    return absl::InvalidArgumentError(absl::StrCat("protocol.grip_force_n ", grip_force_n,
                                                   " exceeds the gripper's max_grip_force_n ", spec.max_grip_force_n));
  }
  GRASPD_RETURN_IF_ERROR(NonNegative("protocol.lift_height_m", lift_height_m));
  GRASPD_RETURN_IF_ERROR(Positive("protocol.lift_duration_s", lift_duration_s));
  GRASPD_RETURN_IF_ERROR(NonNegative("protocol.shake_duration_s", shake_duration_s));
  GRASPD_RETURN_IF_ERROR(NonNegative("protocol.shake_frequency_hz", shake_frequency_hz));
  GRASPD_RETURN_IF_ERROR(NonNegative("protocol.shake_linear_amplitude_m", shake_linear_amplitude_m));
  GRASPD_RETURN_IF_ERROR(NonNegative("protocol.shake_angular_amplitude_rad", shake_angular_amplitude_rad));
  GRASPD_RETURN_IF_ERROR(UnitAxis("protocol.shake_linear_axis_G", shake_linear_axis_G));
  GRASPD_RETURN_IF_ERROR(UnitAxis("protocol.shake_angular_axis_G", shake_angular_axis_G));
  GRASPD_RETURN_IF_ERROR(NonNegative("protocol.shake_ramp_s", shake_ramp_s));
  if (2.0 * shake_ramp_s > shake_duration_s + 1e-12) {
    return absl::InvalidArgumentError(absl::StrCat("protocol.shake_ramp_s ", shake_ramp_s,
                                                   " must be at most half of shake_duration_s ", shake_duration_s));
  }
  GRASPD_RETURN_IF_ERROR(NonNegative("protocol.settle_duration_s", settle_duration_s));
  if (!gravity_C.allFinite() || gravity_C.norm() < 1e-6) {
    return absl::InvalidArgumentError(absl::StrCat("protocol.gravity_C must be finite and non-zero, got (",
                                                   gravity_C.x(), ", ", gravity_C.y(), ", ", gravity_C.z(), ")"));
  }
  if (TotalDuration() > 120.0) {
    return absl::InvalidArgumentError(
        absl::StrCat("protocol total duration ", TotalDuration(), " s exceeds the cap of 120 s"));
  }
  return absl::OkStatus();
}

absl::Status SuccessCriteria::Validate() const {
  GRASPD_RETURN_IF_ERROR(Positive("success.max_drift_m", max_drift_m));
  GRASPD_RETURN_IF_ERROR(Positive("success.max_rotation_rad", max_rotation_rad));
  GRASPD_RETURN_IF_ERROR(Positive("success.contact_window_s", contact_window_s));
  GRASPD_RETURN_IF_ERROR(Positive("success.lost_contact_time_s", lost_contact_time_s));
  GRASPD_RETURN_IF_ERROR(Positive("success.drop_distance_m", drop_distance_m));
  return absl::OkStatus();
}

absl::Status Perturbation::Validate() const {
  GRASPD_RETURN_IF_ERROR(NonNegative("perturbation.gripper_position_stddev_m", gripper_position_stddev_m));
  GRASPD_RETURN_IF_ERROR(NonNegative("perturbation.gripper_rotation_stddev_rad", gripper_rotation_stddev_rad));
  GRASPD_RETURN_IF_ERROR(NonNegative("perturbation.object_position_stddev_m", object_position_stddev_m));
  GRASPD_RETURN_IF_ERROR(NonNegative("perturbation.object_rotation_stddev_rad", object_rotation_stddev_rad));
  GRASPD_RETURN_IF_ERROR(NonNegative("perturbation.friction_relative_stddev", friction_relative_stddev));
  GRASPD_RETURN_IF_ERROR(NonNegative("perturbation.mass_relative_stddev", mass_relative_stddev));
  return absl::OkStatus();
}

PhysicsParams PhysicsParams::PadModel() { return PhysicsParams{}; }

PhysicsParams PhysicsParams::PointPatch() {
  PhysicsParams p;
  p.pad_contacts = false;
  p.finger_inertia_scale = 1.0;
  p.solver_iterations = 50;
  return p;
}

absl::Status PhysicsParams::Validate() const {
  GRASPD_RETURN_IF_ERROR(Positive("physics.time_step_s", time_step_s));
  if (time_step_s > 0.01) {
    return absl::InvalidArgumentError(
        absl::StrCat("physics.time_step_s ", time_step_s, " is above 0.01 s: fingers tunnel through objects"));
  }
  if (solver_iterations < 1 || solver_iterations > 1000) {
    return absl::InvalidArgumentError(
        absl::StrCat("physics.solver_iterations must be in [1, 1000], got ", solver_iterations));
  }
  if (!(sor_relaxation > 0.0 && sor_relaxation < 2.0)) {
    return absl::InvalidArgumentError(absl::StrCat("physics.sor_relaxation must be in (0, 2), got ", sor_relaxation));
  }
  GRASPD_RETURN_IF_ERROR(Positive("physics.erp", erp));
  GRASPD_RETURN_IF_ERROR(NonNegative("physics.cfm", cfm));
  GRASPD_RETURN_IF_ERROR(NonNegative("physics.contact_surface_layer_m", contact_surface_layer_m));
  GRASPD_RETURN_IF_ERROR(Positive("physics.contact_max_correcting_vel_mps", contact_max_correcting_vel_mps));
  GRASPD_RETURN_IF_ERROR(Positive("physics.contact_soft_erp", contact_soft_erp));
  GRASPD_RETURN_IF_ERROR(NonNegative("physics.contact_soft_cfm", contact_soft_cfm));
  if (max_contacts_per_pair < 1 || max_contacts_per_pair > 64) {
    return absl::InvalidArgumentError(
        absl::StrCat("physics.max_contacts_per_pair must be in [1, 64], got ", max_contacts_per_pair));
  }
  if (max_contacts_per_finger < 1 || max_contacts_per_finger > 64) {
    return absl::InvalidArgumentError(
        absl::StrCat("physics.max_contacts_per_finger must be in [1, 64], got ", max_contacts_per_finger));
  }
  GRASPD_RETURN_IF_ERROR(NonNegative("physics.contact_merge_distance_m", contact_merge_distance_m));
  GRASPD_RETURN_IF_ERROR(Positive("physics.finger_mass_kg", finger_mass_kg));
  GRASPD_RETURN_IF_ERROR(Positive("physics.finger_inertia_scale", finger_inertia_scale));
  GRASPD_RETURN_IF_ERROR(NonNegative("physics.soft_finger_patch_radius_m", soft_finger_patch_radius_m));
  GRASPD_RETURN_IF_ERROR(NonNegative("physics.finger_coupling_gain_per_s", finger_coupling_gain_per_s));
  GRASPD_RETURN_IF_ERROR(NonNegative("physics.contact_reuse_tolerance_m", contact_reuse_tolerance_m));
  return absl::OkStatus();
}

absl::Status ShakeOptions::Validate(const grasp::GripperSpec& spec) const {
  if (num_trials < 1 || num_trials > max_trials) {
    return absl::InvalidArgumentError(
        absl::StrCat("num_trials must be in [1, ", max_trials, "], got ", num_trials));
  }
  GRASPD_RETURN_IF_ERROR(Positive("trajectory_period_s", trajectory_period_s));
  GRASPD_RETURN_IF_ERROR(protocol.Validate(spec));
  GRASPD_RETURN_IF_ERROR(success.Validate());
  GRASPD_RETURN_IF_ERROR(perturbation.Validate());
  GRASPD_RETURN_IF_ERROR(physics.Validate());
  return absl::OkStatus();
}

}  // namespace graspd::sim
