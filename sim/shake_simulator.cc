#include "sim/shake_simulator.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "absl/strings/str_cat.h"
#include "grasp/gripper.h"
#include "sim/internal/contact_callback.h"
#include "sim/internal/gripper_rig.h"
#include "sim/internal/ode_object.h"
#include "sim/internal/ode_runtime.h"
#include "sim/palm_trajectory.h"

namespace graspd::sim {
namespace {

using internal::ContactManager;
using internal::GripperRig;
using internal::OdeObjectGeometry;

// SplitMix64 finaliser (Steele et al. 2014): decorrelates consecutive trial indices.
std::uint64_t SplitMix64(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

Eigen::Matrix3d RotationFromAxisAngle(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, r / angle).toRotationMatrix();
}

double RotationAngle(const Eigen::Matrix3d& R) {
  // angle = acos((tr R - 1) / 2), clamped against round-off
  return std::acos(std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0));
}

bool IsFinite(const Eigen::Isometry3d& X) { return X.matrix().allFinite(); }

// Perturbations are drawn in a fixed order from the trial's own generator.
TrialPerturbation DrawPerturbation(std::uint64_t trial_seed, const Perturbation& p, const PreparedObject& object) {
  std::mt19937_64 rng(trial_seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto vec3 = [&] {
    const double x = normal(rng), y = normal(rng), z = normal(rng);
    return Eigen::Vector3d(x, y, z);
  };
  TrialPerturbation t;
  t.gripper_offset_C = p.gripper_position_stddev_m * vec3();
  t.gripper_rotation_C = p.gripper_rotation_stddev_rad * vec3();
  t.object_offset_C = p.object_position_stddev_m * vec3();
  t.object_rotation_C = p.object_rotation_stddev_rad * vec3();
  const double nf = normal(rng), nm = normal(rng);
  t.friction = std::max(0.0, object.friction * (1.0 + p.friction_relative_stddev * nf));
  t.mass_kg = object.mass.mass_kg * std::max(0.2, 1.0 + p.mass_relative_stddev * nm);
  return t;
}

PoseSample MakeSample(double t, const Eigen::Isometry3d& X_GO) {
  PoseSample s;
  s.time_s = t;
  s.p_GO = X_GO.translation();
  s.q_GO = Eigen::Quaterniond(X_GO.linear());
  return s;
}

}  // namespace

struct ShakeSimulator::Impl {
  internal::OdeWorld ode_world;  // first member: created first, destroyed last
  dWorldID world = ode_world.id();
  dSpaceID space = nullptr;
  dJointGroupID contacts = nullptr;

  Impl() {
    space = dSimpleSpaceCreate(nullptr);
    dSpaceSetCleanup(space, 0);  // trials destroy their own geoms
    contacts = dJointGroupCreate(0);
  }
  ~Impl() {
    internal::EnsureOdeReadyOnThisThread();
    dJointGroupDestroy(contacts);
    dSpaceDestroy(space);
  }

  void Configure(const PhysicsParams& ph, const Eigen::Vector3d& gravity_C) {
    dWorldSetGravity(world, gravity_C.x(), gravity_C.y(), gravity_C.z());
    dWorldSetERP(world, ph.erp);
    dWorldSetCFM(world, ph.cfm);
    dWorldSetQuickStepNumIterations(world, ph.solver_iterations);
    dWorldSetQuickStepW(world, ph.sor_relaxation);
    dWorldSetContactSurfaceLayer(world, ph.contact_surface_layer_m);
    dWorldSetContactMaxCorrectingVel(world, ph.contact_max_correcting_vel_mps);
    dWorldSetAutoDisableFlag(world, 0);
  }

  TrialResult Trial(const OdeObjectGeometry& geometry, const grasp::Grasp& grasp, const grasp::GripperSpec& spec,
                    const ShakeOptions& options, int index, const std::function<bool()>& cancelled,
                    bool* was_cancelled);
};

TrialResult ShakeSimulator::Impl::Trial(const OdeObjectGeometry& geometry, const grasp::Grasp& grasp,
                                        const grasp::GripperSpec& spec, const ShakeOptions& options, int index,
                                        const std::function<bool()>& cancelled, bool* was_cancelled) {
  const PreparedObject& object = geometry.object();
  const ShakeProtocol& protocol = options.protocol;
  const SuccessCriteria& success = options.success;
  const PhysicsParams& physics = options.physics;
  const double dt = physics.time_step_s;

  TrialResult result;
  result.seed = TrialSeed(options.seed, index);
  result.perturbation = DrawPerturbation(result.seed, options.perturbation, object);
  const TrialPerturbation& pert = result.perturbation;

  // Perturbed grasp pose X_CG (rotation about the grasp centre) and object pose X_CB (about its
  // centre of mass), both applied in C.
  Eigen::Isometry3d X_CG = Eigen::Isometry3d::Identity();
  X_CG.linear() = RotationFromAxisAngle(pert.gripper_rotation_C) * grasp.rotation;
  X_CG.translation() = grasp.position + pert.gripper_offset_C;
  Eigen::Isometry3d X_CB = object.X_CB;
  X_CB.linear() = RotationFromAxisAngle(pert.object_rotation_C) * object.X_CB.linear();
  X_CB.translation() += pert.object_offset_C;

  const double grip_force = protocol.grip_force_n > 0.0 ? protocol.grip_force_n : spec.max_grip_force_n;
  const double opening = std::min(grasp.width_m + 2.0 * protocol.open_clearance_m, spec.max_width_m);
  const PalmTrajectory trajectory(X_CG, protocol, spec.pre_grasp_distance_m);

  Configure(physics, protocol.gravity_C);
  dBodyID body = internal::CreateObjectBody(world, object, X_CB, pert.mass_kg / object.mass.mass_kg);
  dBodySetGravityMode(body, 0);  // the object floats in place until the lift starts
  dGeomID object_geom = geometry.CreateGeoms(space, body);
  auto rig = std::make_unique<GripperRig>(world, space, spec, trajectory.Pose(0.0), opening, physics.finger_mass_kg,
                                          physics.finger_inertia_scale);

  ContactManager contacts_mgr(world, contacts, rig->geoms(), object_geom, body, physics.max_contacts_per_pair,
                              physics.max_contacts_per_finger, physics.contact_merge_distance_m,
                              physics.contact_reuse_tolerance_m);
  contacts_mgr.set_surface(internal::MakeSurface(pert.friction, physics.contact_soft_erp, physics.contact_soft_cfm,
                                                 physics.soft_finger_patch_radius_m));
  contacts_mgr.set_pad_model(physics.pad_contacts, 2.0 / 3.0 * physics.soft_finger_patch_radius_m);

  // Integer step boundaries (t_k = k dt): no accumulated floating-point time.
  auto steps_until = [dt](double t) { return static_cast<long>(std::llround(t / dt)); };
  const long k_close = steps_until(trajectory.approach_end());
  const long k_lift = steps_until(trajectory.close_end());
  const long k_shake = steps_until(trajectory.lift_end());
  const long k_end = steps_until(trajectory.settle_end());
  const long sample_every = std::max(1L, steps_until(options.trajectory_period_s));
  const long window_steps = std::max(1L, steps_until(success.contact_window_s));
  const long lost_steps = std::max(1L, steps_until(success.lost_contact_time_s));

  std::uint32_t ode_seed = static_cast<std::uint32_t>(result.seed & 0xffffffffu);
  long last_left = -1'000'000, last_right = -1'000'000;  // step index of the last touch
  Eigen::Isometry3d X_GO_ref = Eigen::Isometry3d::Identity();
  bool decided = false;
  enum class Exceeded { kNever, kInLift, kLater } exceeded = Exceeded::kNever;
  long k = 0;

  auto finish = [&](TrialOutcome outcome, long step) {
    result.outcome = outcome;
    result.simulated_time_s = step * dt;
    decided = true;
  };

  for (k = 0; k < k_end && !decided; ++k) {
    if (cancelled && k % 100 == 0 && cancelled()) {
      *was_cancelled = true;
      break;
    }
    const double t_next = (k + 1) * dt;
    const bool approaching = k < k_close;
    const bool lifting_or_later = k >= k_lift;

    // --- commands ---
    rig->DrivePalmTo(trajectory.Pose(t_next), dt);
    if (approaching) {
      rig->HoldOpen(/*k_hold=*/50.0, protocol.close_speed_mps, grip_force);
    } else {
      rig->Close(protocol.close_speed_mps, grip_force, physics.finger_coupling_gain_per_s);
    }
    if (k == k_lift) dBodySetGravityMode(body, 1);

    // --- collide and step ---
    contacts_mgr.Collide(space, /*create_joints=*/!approaching);
    if (approaching && contacts_mgr.num_contacts() > 0) {
      finish(TrialOutcome::kCollidedOnApproach, k);
      break;
    }
    if (contacts_mgr.touched_left()) last_left = k;
    if (contacts_mgr.touched_right()) last_right = k;
    internal::StepWorld(world, dt, &ode_seed);
    ++result.stats.steps;
    dJointGroupEmpty(contacts);

    // --- evaluate the state at t_next ---
    const Eigen::Isometry3d X_CG_now = rig->PalmPose();
    const Eigen::Isometry3d X_CB_now = internal::BodyPose(body);
    if (!IsFinite(X_CG_now) || !IsFinite(X_CB_now)) {
      finish(TrialOutcome::kUnstable, k + 1);
      break;
    }
    const Eigen::Isometry3d X_GO = X_CG_now.inverse() * X_CB_now;
    if (options.record_trajectory && (k + 1) % sample_every == 0) {
      result.trajectory.push_back(MakeSample(t_next, X_GO));
    }
    if (k + 1 == k_lift) {
      // End of closing: both pads must be on the object.
      if (k - last_left >= window_steps || k - last_right >= window_steps) {
        finish(TrialOutcome::kDidNotClose, k + 1);
        break;
      }
      X_GO_ref = X_GO;
      result.closed_width_m = rig->Opening();
    }
    if (!lifting_or_later) continue;

    const double drift = (X_GO.translation() - X_GO_ref.translation()).norm();
    const double rotation = RotationAngle(X_GO_ref.linear().transpose() * X_GO.linear());
    result.max_drift_m = std::max(result.max_drift_m, drift);
    result.max_rotation_rad = std::max(result.max_rotation_rad, rotation);
    result.final_drift_m = drift;
    result.final_rotation_rad = rotation;
    const bool in_lift = k < k_shake;
    if (exceeded == Exceeded::kNever && (drift > success.max_drift_m || rotation > success.max_rotation_rad)) {
      exceeded = in_lift ? Exceeded::kInLift : Exceeded::kLater;
    }
    const bool no_touch = k - std::max(last_left, last_right) >= lost_steps;
    if (no_touch || drift > success.drop_distance_m) {
      result.fall_time_s = t_next;
      finish(in_lift ? TrialOutcome::kSlippedInLift : TrialOutcome::kDroppedInShake, k + 1);
      break;
    }
  }

  if (!decided) {
    result.simulated_time_s = k * dt;
    const long last = k - 1;
    result.left_contact = last - last_left < window_steps;
    result.right_contact = last - last_right < window_steps;
    const bool in_threshold =
        result.final_drift_m <= success.max_drift_m && result.final_rotation_rad <= success.max_rotation_rad;
    if (result.left_contact && result.right_contact && in_threshold) {
      result.outcome = TrialOutcome::kHeld;
    } else if (exceeded == Exceeded::kInLift) {
      result.outcome = TrialOutcome::kSlippedInLift;
    } else {
      result.outcome = TrialOutcome::kSlippedInShake;
    }
  } else {
    const long last = std::max(0L, k - 1);
    result.left_contact = last - last_left < window_steps;
    result.right_contact = last - last_right < window_steps;
  }
  result.success = result.outcome == TrialOutcome::kHeld;

  result.stats.narrowphase_runs = contacts_mgr.stats().narrowphase_runs;
  result.stats.contacts = contacts_mgr.stats().contacts_emitted;
  rig.reset();
  OdeObjectGeometry::DestroyGeoms(object_geom);
  dBodyDestroy(body);
  dJointGroupEmpty(contacts);
  return result;
}

ShakeSimulator::ShakeSimulator() : impl_(std::make_unique<Impl>()) {}
ShakeSimulator::~ShakeSimulator() = default;
ShakeSimulator::ShakeSimulator(ShakeSimulator&&) noexcept = default;
ShakeSimulator& ShakeSimulator::operator=(ShakeSimulator&&) noexcept = default;

std::uint64_t ShakeSimulator::TrialSeed(std::uint64_t seed, int index) {
  return SplitMix64(SplitMix64(seed) + static_cast<std::uint64_t>(index));
}

absl::Status ValidateShakeRequest(const grasp::Grasp& grasp, const grasp::GripperSpec& spec,
                                  const ShakeOptions& options) {
  if (auto s = grasp::ValidateGripperSpec(spec); !s.ok()) return s;
  if (auto s = grasp::ValidateGrasp(grasp, 1e-6); !s.ok()) return s;
  if (grasp.width_m > spec.max_width_m) {
    return absl::InvalidArgumentError(absl::StrCat("grasp ", grasp.id, ": width_m ", grasp.width_m,
                                                   " exceeds the gripper's max_width_m ", spec.max_width_m));
  }
  return options.Validate(spec);
}

absl::StatusOr<ShakeResult> ShakeSimulator::Run(const SimObject& object, const grasp::Grasp& grasp,
                                                const grasp::GripperSpec& spec, const ShakeOptions& options,
                                                const std::function<bool()>& cancelled) {
  if (auto s = ValidateShakeRequest(grasp, spec, options); !s.ok()) return s;
  absl::StatusOr<PreparedObject> prepared = PrepareObject(object, options.limits);
  if (!prepared.ok()) return prepared.status();
  return Run(*prepared, grasp, spec, options, cancelled);
}

absl::StatusOr<ShakeResult> ShakeSimulator::Run(const PreparedObject& object, const grasp::Grasp& grasp,
                                                const grasp::GripperSpec& spec, const ShakeOptions& options,
                                                const std::function<bool()>& cancelled) {
  if (auto s = ValidateShakeRequest(grasp, spec, options); !s.ok()) return s;
  internal::EnsureOdeReadyOnThisThread();
  const OdeObjectGeometry geometry(object);
  ShakeResult result;
  result.trials.reserve(options.num_trials);
  for (int i = 0; i < options.num_trials; ++i) {
    bool was_cancelled = false;
    result.trials.push_back(impl_->Trial(geometry, grasp, spec, options, i, cancelled, &was_cancelled));
    if (was_cancelled) return absl::CancelledError(absl::StrCat("shake test cancelled in trial ", i));
    result.num_held += result.trials.back().success ? 1 : 0;
  }
  result.success_rate = static_cast<double>(result.num_held) / static_cast<double>(result.trials.size());
  return result;
}

absl::StatusOr<ShakeResult> RunShakeTest(const SimObject& object, const grasp::Grasp& grasp,
                                         const grasp::GripperSpec& spec, const ShakeOptions& options,
                                         const std::function<bool()>& cancelled) {
  // Validate before creating an ODE world: bad requests cost nothing.
  if (auto s = ValidateShakeRequest(grasp, spec, options); !s.ok()) return s;
  absl::StatusOr<PreparedObject> prepared = PrepareObject(object, options.limits);
  if (!prepared.ok()) return prepared.status();
  ShakeSimulator sim;
  return sim.Run(*prepared, grasp, spec, options, cancelled);
}

absl::StatusOr<TrialResult> ShakeSimulator::RunTrial(const PreparedObject& object, const grasp::Grasp& grasp,
                                                     const grasp::GripperSpec& spec, const ShakeOptions& options,
                                                     int index, const std::function<bool()>& cancelled) {
  if (auto s = ValidateShakeRequest(grasp, spec, options); !s.ok()) return s;
  if (index < 0 || index >= options.max_trials) {
    return absl::InvalidArgumentError(
        absl::StrCat("trial index must be in [0, ", options.max_trials, "), got ", index));
  }
  internal::EnsureOdeReadyOnThisThread();
  const OdeObjectGeometry geometry(object);
  bool was_cancelled = false;
  TrialResult r = impl_->Trial(geometry, grasp, spec, options, index, cancelled, &was_cancelled);
  if (was_cancelled) return absl::CancelledError(absl::StrCat("shake test cancelled in trial ", index));
  return r;
}

}  // namespace graspd::sim
