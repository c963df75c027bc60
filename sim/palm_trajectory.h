#pragma once
// The commanded palm pose X_CG(t) of the shake protocol, phase by phase (pure kinematics,
// no ODE). Copyable value.
//
//   approach [0, t1):   p = p_G - d_pre (1 - s(u)) a,           u = t / T_approach
//   close    [t1, t2):  p = p_G
//   lift     [t2, t3):  p = p_G + h s(u) up,                   up = -gravity / |gravity|
//   shake    [t3, t4):  X = X_lift * [AngleAxis(A_rot w(t) e_rot) | A_lin w(t) e_lin]   (in G)
//   settle   [t4, t5]:  X = X_lift
// with s(u) = 3u^2 - 2u^3 (zero velocity at both ends), w(t) = sin(2 pi f tau) r(tau), tau = t - t3,
// r a sin^2 ramp over shake_ramp_s at both ends of the shake (so the shake starts and ends at rest).

#include <Eigen/Geometry>

#include "sim/shake_options.h"

namespace graspd::sim {

enum class Phase { kApproach, kClose, kLift, kShake, kSettle, kDone };

class PalmTrajectory {
 public:
  /// @param X_CG the grasp pose (palm frame at the grasp); @param pre_grasp_distance_m stand-off.
  PalmTrajectory(const Eigen::Isometry3d& X_CG, const ShakeProtocol& protocol, double pre_grasp_distance_m);

  Eigen::Isometry3d Pose(double t) const;
  Phase PhaseAt(double t) const;

  double approach_end() const { return t_approach_end_; }
  double close_end() const { return t_close_end_; }
  double lift_end() const { return t_lift_end_; }
  double shake_end() const { return t_shake_end_; }
  double settle_end() const { return t_settle_end_; }
  const Eigen::Isometry3d& lifted_pose() const { return X_lift_; }

 private:
  double ShakeWeight(double tau) const;  // w(tau)

  Eigen::Isometry3d X_CG_;
  Eigen::Isometry3d X_lift_;
  ShakeProtocol protocol_;
  Eigen::Vector3d approach_C_;
  Eigen::Vector3d up_C_;
  Eigen::Vector3d shake_lin_G_;
  Eigen::Vector3d shake_rot_G_;
  double pre_grasp_distance_m_;
  double t_approach_end_, t_close_end_, t_lift_end_, t_shake_end_, t_settle_end_;
};

}  // namespace graspd::sim
