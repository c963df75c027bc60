#pragma once
// Options of the shake test (grasp-quality-gp-classification §IV.A: "the object will be lifted
// after grasped by the robot hand, and the robot hand will shake ... If the hand can hold the
// object during shaking, the grasp is success ... From ten times of repeat test for each single
// grasp, a success rate will be calculated"). Defaults follow ../shared/notes/ode-shake-test.md.
//
// Frames: C = world/cloud frame of the request (gravity is given in C), G = grasp (palm) frame,
// columns of R_CG = (closing, axis, approach). Shake axes are expressed in G.
// All types are copyable values; every struct validates itself.

#include <cstdint>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "grasp/types.h"
#include "sim/sim_object.h"

namespace graspd::sim {

/// What the gripper does, phase by phase. Total simulated time =
/// approach + close + lift + shake + settle (4.0 s with the defaults).
struct ShakeProtocol {
  // Approach: the palm moves from the pre-grasp pose (GripperSpec::pre_grasp_distance_m behind the
  // grasp along -approach) to the grasp pose, fingers open. Any gripper-object contact here is
  // kCollidedOnApproach (the object is held in place, no gravity, until closing starts).
  double approach_duration_s = 0.25;
  double open_clearance_m = 0.01;  ///< per side: pre-grasp opening = min(width + 2 clearance, max width)

  // Close: fingers close at close_speed_mps each, force-limited to grip_force_n (dParamFMax).
  double close_duration_s = 0.5;
  double close_speed_mps = 0.1;
  double grip_force_n = 0.0;  ///< per finger; 0 = GripperSpec::max_grip_force_n; must be <= that

  // Lift: gravity is switched on for the object; the palm rises against gravity.
  double lift_height_m = 0.10;
  double lift_duration_s = 1.0;

  // Shake (in G, about the grasp centre): p(t) = A_lin e_lin s(t), theta(t) = A_rot s(t) about e_rot,
  // s(t) = sin(2 pi f t) times a smooth ramp of shake_ramp_s at both ends.
  double shake_duration_s = 2.0;
  double shake_frequency_hz = 2.0;
  double shake_linear_amplitude_m = 0.02;
  Eigen::Vector3d shake_linear_axis_G = Eigen::Vector3d::UnitZ();   ///< along approach
  double shake_angular_amplitude_rad = 0.2;
  Eigen::Vector3d shake_angular_axis_G = Eigen::Vector3d::UnitX();  ///< about closing: the weak axis
  double shake_ramp_s = 0.25;

  double settle_duration_s = 0.25;

  Eigen::Vector3d gravity_C = Eigen::Vector3d(0.0, 0.0, -9.81);  ///< [m/s^2], lift goes against it

  double TotalDuration() const {
    return approach_duration_s + close_duration_s + lift_duration_s + shake_duration_s + settle_duration_s;
  }
  /// @param spec the gripper the protocol runs on (grip force must not exceed its maximum).
  absl::Status Validate(const grasp::GripperSpec& spec) const;
};

/// Success thresholds (object pose in the palm frame, relative to its pose when the lift starts).
struct SuccessCriteria {
  double max_drift_m = 0.015;         ///< final centre-of-mass drift in G
  double max_rotation_rad = 0.1745;   ///< final rotation in G (10 degrees)
  double contact_window_s = 0.02;     ///< a finger "touches" if it touched within this window
  double lost_contact_time_s = 0.1;   ///< no finger touching this long: the object is lost
  double drop_distance_m = 0.05;      ///< drift beyond this: the object is lost
  absl::Status Validate() const;
};

/// Per-trial random perturbations (normal distributions; trial i draws from its own seed).
/// Zero standard deviations make every trial identical.
struct Perturbation {
  double gripper_position_stddev_m = 0.002;
  double gripper_rotation_stddev_rad = 0.02;
  double object_position_stddev_m = 0.002;
  double object_rotation_stddev_rad = 0.02;
  double friction_relative_stddev = 0.1;  ///< mu_trial = mu (1 + s N(0,1)), clamped to >= 0
  double mass_relative_stddev = 0.1;      ///< m_trial = m max(0.2, 1 + s N(0,1)), inertia scaled alike
  absl::Status Validate() const;
};

/// ODE world and contact parameters (ode-shake-test.md "World and gripper").
struct PhysicsParams {
  double time_step_s = 0.001;
  /// QuickStep iterations. The step cost grows linearly with it. With the pad model (the default)
  /// 20 suffice: its slip point is the same from 10 to 50 iterations. With point contacts
  /// (PointPatch(), 50 iterations) where an off-centre grasp starts to slip is set by how far they
  /// converge friction: on a 30 cm bar the last offset that still holds is 2 cm with 20
  /// iterations, 4 cm with 30, 6 cm with 50, 10 cm with 100, 12 cm with 200 (bench/README.md).
  int solver_iterations = 20;
  double sor_relaxation = 1.3;  ///< QuickStep over-relaxation W (ODE default 1.3)
  double erp = 0.2;
  double cfm = 1e-6;
  double contact_surface_layer_m = 5e-4;
  double contact_max_correcting_vel_mps = 0.5;
  double contact_soft_erp = 0.2;
  double contact_soft_cfm = 1e-5;
  int max_contacts_per_pair = 8;   ///< what one dCollide call may return
  int max_contacts_per_finger = 4;  ///< patch kept per gripper geom (farthest-point reduction)
  /// Contacts closer than this to one already kept for the same gripper geom are dropped (the
  /// farthest-point reduction stops there). A trimesh returns near-duplicates along the facets
  /// under a pad (up to 4 contacts within 2 mm on a 2k-triangle cylinder); 4 mm is a fifth of the
  /// pad width, while primitives' patch corners lie >= 2 cm apart and are never merged. It cuts
  /// a 2k-triangle mesh's contacts by ~40 % with the same outcomes (bench/README.md).
  double contact_merge_distance_m = 0.004;
  double finger_mass_kg = 0.05;
  /// Pad model (the default since 2026-12-15; bench/README.md "Pad model"): each finger's contact patch becomes ONE
  /// contact at its pressure centroid (points weighted by depth), with the mean normal and the
  /// deepest depth, and 6 rows instead of 4 per patch point: normal, two Approx1 friction rows
  /// (mu f_n), spin mu f_n r_mean (r_mean = mean distance from the area centroid over the patch,
  /// the twist capacity of a uniformly pressed pad; floored at 2/3 soft_finger_patch_radius_m) and
  /// two tilt rows f_n d (d = distance to the patch edge: a rigid pad pivots on it). Unlike the
  /// point patch (whose twist capacity mu f_n r_corner is ~2x a pressed pad's and is reached
  /// only as far as the solver converges), its slip point does not move with solver_iterations
  /// once the fingers' rotational inertia is raised (finger_inertia_scale = 100): on the 30 cm bar
  /// it holds at 8 cm (9-10/10), is borderline at 10 cm (5-7/10) and slips at 12 cm (0/10) with
  /// 10 to 50 iterations alike, where the peak shake torque crosses 2 mu F r_mean = 0.31 N m
  /// (and at 6-8 cm on the -x side, where the peak is larger). sim_bench "pad_physics" (20
  /// iterations): ~32 trials/s for the primitive, ~27 for the 2k-triangle mesh, against ~13 and
  /// ~10 for the point patch (PointPatch()).
  bool pad_contacts = true;
  /// Multiplies the fingers' rotational inertia (a finger box of finger_mass_kg otherwise). The
  /// slider locks a finger's rotation to the kinematic palm, so the exact solution does not depend
  /// on it; but a 50 g finger (8e-6 kg m^2 about the closing axis, ~250x less than the bar) between
  /// the palm and the object is what keeps QuickStep's SOR from converging friction and spin.
  /// x100 makes the pad model converge in 10-20 iterations. Must be > 0.
  double finger_inertia_scale = 100.0;
  /// Soft-finger model: each contact also resists twist about its normal up to
  /// (2/3) mu a f_n, the torque of a uniform circular patch of radius a (ODE spinning friction,
  /// rhoN with dContactApprox1_N). 0 = point contacts only.
  double soft_finger_patch_radius_m = 0.005;
  /// Reuse a finger's contacts while it has moved less than this relative to the object since
  /// its last narrowphase (depths updated by the motion); 0 = narrowphase every step. 0.1 mm
  /// (a fifth of the contact surface layer) left every tested hold/slip outcome unchanged and
  /// cuts narrowphases from ~0.3 to ~0.03 per step for a 2k-triangle mesh.
  double contact_reuse_tolerance_m = 1e-4;
  double finger_coupling_gain_per_s = 20.0;  ///< v_i += k (s_other - s_i): fingers close together
  /// The pad model preset: the defaults (pad_contacts, finger_inertia_scale 100, 20 iterations).
  static PhysicsParams PadModel();
  /// The point-patch preset, the default before 2026-12-15: up to max_contacts_per_finger point
  /// contacts per pad, a 50 g finger's own inertia, 50 iterations (~2.5x slower; its slip point
  /// follows the solver's convergence).
  static PhysicsParams PointPatch();
  absl::Status Validate() const;
};

struct ShakeOptions {
  int num_trials = 10;
  std::uint64_t seed = 0;
  bool record_trajectory = false;
  double trajectory_period_s = 0.02;  ///< sampling period of the recorded object pose in G

  ShakeProtocol protocol;
  SuccessCriteria success;
  Perturbation perturbation;
  PhysicsParams physics;
  ObjectLimits limits;
  int max_trials = 1000;  ///< cap on num_trials (bounded work per request)

  absl::Status Validate(const grasp::GripperSpec& spec) const;
};

}  // namespace graspd::sim
