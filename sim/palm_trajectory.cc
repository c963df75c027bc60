#include "sim/palm_trajectory.h"

#include <algorithm>
#include <cmath>

namespace graspd::sim {
namespace {

// s(u) = 3u^2 - 2u^3 on [0, 1], clamped outside.
double SmoothStep(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

}  // namespace

PalmTrajectory::PalmTrajectory(const Eigen::Isometry3d& X_CG, const ShakeProtocol& protocol,
                               double pre_grasp_distance_m)
    : X_CG_(X_CG), protocol_(protocol), pre_grasp_distance_m_(pre_grasp_distance_m) {
  approach_C_ = X_CG.linear().col(2);
  up_C_ = -protocol.gravity_C.normalized();
  shake_lin_G_ = protocol.shake_linear_axis_G.normalized();
  shake_rot_G_ = protocol.shake_angular_axis_G.normalized();
  t_approach_end_ = protocol.approach_duration_s;
  t_close_end_ = t_approach_end_ + protocol.close_duration_s;
  t_lift_end_ = t_close_end_ + protocol.lift_duration_s;
  t_shake_end_ = t_lift_end_ + protocol.shake_duration_s;
  t_settle_end_ = t_shake_end_ + protocol.settle_duration_s;
  X_lift_ = X_CG_;
  X_lift_.translation() += protocol.lift_height_m * up_C_;
}

Phase PalmTrajectory::PhaseAt(double t) const {
  if (t < t_approach_end_) return Phase::kApproach;
  if (t < t_close_end_) return Phase::kClose;
  if (t < t_lift_end_) return Phase::kLift;
  if (t < t_shake_end_) return Phase::kShake;
  if (t < t_settle_end_) return Phase::kSettle;
  return Phase::kDone;
}

double PalmTrajectory::ShakeWeight(double tau) const {
  const double T = protocol_.shake_duration_s;
  if (tau <= 0.0 || tau >= T) return 0.0;
  const double ramp = protocol_.shake_ramp_s;
  double r = 1.0;
  if (ramp > 0.0) {
    // r = sin^2(pi/2 * tau / ramp) rising, mirrored at the end.
    const double edge = std::min(tau, T - tau);
    if (edge < ramp) {
      const double s = std::sin(0.5 * M_PI * edge / ramp);
      r = s * s;
    }
  }
  return std::sin(2.0 * M_PI * protocol_.shake_frequency_hz * tau) * r;
}

Eigen::Isometry3d PalmTrajectory::Pose(double t) const {
  switch (PhaseAt(t)) {
    case Phase::kApproach: {
      Eigen::Isometry3d X = X_CG_;
      X.translation() -= pre_grasp_distance_m_ * (1.0 - SmoothStep(t / t_approach_end_)) * approach_C_;
      return X;
    }
    case Phase::kClose:
      return X_CG_;
    case Phase::kLift: {
      Eigen::Isometry3d X = X_CG_;
      X.translation() += protocol_.lift_height_m *
                         SmoothStep((t - t_close_end_) / protocol_.lift_duration_s) * up_C_;
      return X;
    }
    case Phase::kShake: {
      const double w = ShakeWeight(t - t_lift_end_);
      Eigen::Isometry3d X_GS = Eigen::Isometry3d::Identity();  // shake offset in G
      X_GS.linear() = Eigen::AngleAxisd(protocol_.shake_angular_amplitude_rad * w, shake_rot_G_).toRotationMatrix();
      X_GS.translation() = protocol_.shake_linear_amplitude_m * w * shake_lin_G_;
      return X_lift_ * X_GS;
    }
    case Phase::kSettle:
    case Phase::kDone:
      return X_lift_;
  }
  return X_lift_;
}

}  // namespace graspd::sim
