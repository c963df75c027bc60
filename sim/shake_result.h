#pragma once
// Results of a shake test: one TrialResult per perturbed trial and their summary.
// All types are copyable values. Same inputs and seed -> bit-identical values.

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace graspd::sim {

enum class TrialOutcome {
  kHeld,                ///< both fingers touch at the end, drift and rotation under the thresholds
  kSlippedInLift,       ///< lost, or moved past a threshold, while lifting
  kDroppedInShake,      ///< lost during the shake or the settle
  kSlippedInShake,      ///< still between the fingers at the end, but drift/rotation over a threshold
  kCollidedOnApproach,  ///< the gripper touched the object before reaching the grasp pose
  kDidNotClose,         ///< after closing, a finger touches nothing (closed on air or one side only)
  kUnstable,            ///< the simulation produced a non-finite state
};

std::string_view TrialOutcomeName(TrialOutcome outcome);  ///< "held", "slipped_in_lift", ...

/// The object's pose in the palm frame G at time t (trajectory sample).
struct PoseSample {
  double time_s = 0.0;
  Eigen::Vector3d p_GO = Eigen::Vector3d::Zero();          ///< object centre of mass in G [m]
  Eigen::Quaterniond q_GO = Eigen::Quaterniond::Identity();  ///< object orientation in G
};

/// What trial i drew (so a trial can be replayed and understood).
struct TrialPerturbation {
  Eigen::Vector3d gripper_offset_C = Eigen::Vector3d::Zero();    ///< added to the grasp position [m]
  Eigen::Vector3d gripper_rotation_C = Eigen::Vector3d::Zero();  ///< axis-angle applied to R_CG [rad]
  Eigen::Vector3d object_offset_C = Eigen::Vector3d::Zero();
  Eigen::Vector3d object_rotation_C = Eigen::Vector3d::Zero();
  double friction = 0.0;  ///< the trial's coefficient
  double mass_kg = 0.0;   ///< the trial's object mass
};

/// Work done by one trial (for cost accounting; deterministic like the rest).
struct TrialStats {
  long steps = 0;             ///< physics steps taken
  long narrowphase_runs = 0;  ///< gripper-geom vs object narrowphases (the rest reused contacts)
  long contacts = 0;          ///< contact joints summed over all steps
};

struct TrialResult {
  TrialOutcome outcome = TrialOutcome::kDidNotClose;
  bool success = false;                ///< outcome == kHeld
  std::uint64_t seed = 0;              ///< the trial's own seed (ODE dRandSetSeed and perturbations)
  TrialPerturbation perturbation;
  double closed_width_m = 0.0;         ///< finger opening when the lift starts
  double final_drift_m = 0.0;          ///< |p_GO(end) - p_GO(lift start)|
  double final_rotation_rad = 0.0;     ///< angle of R_GO(lift start)^T R_GO(end)
  double max_drift_m = 0.0;            ///< over lift, shake and settle
  double max_rotation_rad = 0.0;
  std::optional<double> fall_time_s;   ///< when the object was lost (from trial start)
  bool left_contact = false;           ///< at the end of the trial
  bool right_contact = false;
  double simulated_time_s = 0.0;       ///< trials stop early once the outcome is decided
  TrialStats stats;
  std::vector<PoseSample> trajectory;  ///< only with ShakeOptions::record_trajectory
};

struct ShakeResult {
  std::vector<TrialResult> trials;
  int num_held = 0;
  double success_rate = 0.0;  ///< num_held / trials.size()
  int CountOutcome(TrialOutcome outcome) const;
};

}  // namespace graspd::sim
