#pragma once
// The simulated parallel-jaw gripper, built from grasp::GripperSpec with graspd's conventions
// (grasp/gripper.h): the palm body frame is the grasp frame G (origin at the centre of the
// closing region, columns (closing, axis, approach)); the palm box sits behind the fingers at
// z = -(finger_length/2 + palm_depth/2); finger boxes (thickness x finger_width x finger_length)
// at x = -+(opening/2 + thickness/2). Internal to sim/ (includes ODE). No-copy engine.
//
// Palm: kinematic body driven by velocities (it follows PalmTrajectory exactly).
// Fingers: dynamic boxes on slider joints to the palm; slider axis = the finger's closing
// direction (+x_G for the left finger, -x_G for the right), so slider position s > 0 means
// "closed by s". Motors: dParamVel = commanded speed, dParamFMax = grip force. Software coupling:
//   v_left  = v + k (s_right - s_left),   v_right = v + k (s_left - s_right)
// so the first finger to touch waits for the other instead of shoving the object aside.

#include <array>

#include <Eigen/Geometry>
#include <ode/ode.h>

#include "grasp/types.h"

namespace graspd::sim::internal {

class GripperRig {
 public:
  /// Creates the palm at X_CG, fingers opened to `opening_m`; finger boxes of `finger_mass_kg`
  /// with their rotational inertia times `finger_inertia_scale` (PhysicsParams).
  GripperRig(dWorldID world, dSpaceID space, const grasp::GripperSpec& spec, const Eigen::Isometry3d& X_CG,
             double opening_m, double finger_mass_kg, double finger_inertia_scale = 1.0);
  ~GripperRig();
  GripperRig(const GripperRig&) = delete;
  GripperRig& operator=(const GripperRig&) = delete;

  /// Kinematic palm: velocities that take it from its current pose to X_CG_next in dt.
  void DrivePalmTo(const Eigen::Isometry3d& X_CG_next, double dt);
  /// Fingers hold the initial opening (P control at gain k_hold, speed-limited to v_max).
  void HoldOpen(double k_hold, double v_max, double force_n);
  /// Fingers close at `speed` each, force-limited, coupled with `coupling_gain`.
  void Close(double speed, double force_n, double coupling_gain);

  Eigen::Isometry3d PalmPose() const;
  /// Palm, left finger, right finger geoms.
  std::array<dGeomID, 3> geoms() const { return {palm_geom_, left_geom_, right_geom_}; }
  double LeftPosition() const { return dJointGetSliderPosition(left_slider_); }
  double RightPosition() const { return dJointGetSliderPosition(right_slider_); }
  /// Current distance between the pads.
  double Opening() const { return opening_m_ - LeftPosition() - RightPosition(); }

 private:
  dBodyID palm_ = nullptr, left_ = nullptr, right_ = nullptr;
  dGeomID palm_geom_ = nullptr, left_geom_ = nullptr, right_geom_ = nullptr;
  dJointID left_slider_ = nullptr, right_slider_ = nullptr;
  double opening_m_ = 0.0;
};

}  // namespace graspd::sim::internal
