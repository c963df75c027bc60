#include "sim/internal/gripper_rig.h"

#include <algorithm>

#include "sim/internal/ode_object.h"

namespace graspd::sim::internal {
namespace {

dGeomID MakeBoxGeom(dSpaceID space, dBodyID body, const Eigen::Vector3d& size, GeomRole role) {
  dGeomID g = dCreateBox(space, size.x(), size.y(), size.z());
  dGeomSetBody(g, body);
  dGeomSetData(g, reinterpret_cast<void*>(role));
  dGeomSetCategoryBits(g, kGripperCategory);
  dGeomSetCollideBits(g, kObjectCategory);
  return g;
}

dJointID MakeSlider(dWorldID world, dBodyID finger, dBodyID palm, const Eigen::Vector3d& axis_C, double lo,
                    double hi) {
  dJointID j = dJointCreateSlider(world, nullptr);
  dJointAttach(j, finger, palm);  // body1 = finger: s grows as the finger moves along axis_C
  dJointSetSliderAxis(j, axis_C.x(), axis_C.y(), axis_C.z());
  dJointSetSliderParam(j, dParamHiStop, hi);
  dJointSetSliderParam(j, dParamLoStop, lo);
  dJointSetSliderParam(j, dParamVel, 0.0);
  dJointSetSliderParam(j, dParamFMax, 0.0);
  return j;
}

}  // namespace

GripperRig::GripperRig(dWorldID world, dSpaceID space, const grasp::GripperSpec& spec,
                       const Eigen::Isometry3d& X_CG, double opening_m, double finger_mass_kg,
                       double finger_inertia_scale)
    : opening_m_(opening_m) {
  const double t = spec.finger_thickness_m, fw = spec.finger_width_m, L = spec.finger_length_m;
  palm_ = dBodyCreate(world);
  dBodySetKinematic(palm_);
  SetBodyPose(palm_, X_CG);
  palm_geom_ = MakeBoxGeom(space, palm_, {spec.max_width_m + 2.0 * t, fw, spec.palm_depth_m}, kRolePalm);
  dGeomSetOffsetPosition(palm_geom_, 0.0, 0.0, -(0.5 * L + 0.5 * spec.palm_depth_m));

  const Eigen::Vector3d closing_C = X_CG.linear().col(0);
  dMass m;
  dMassSetBoxTotal(&m, finger_mass_kg, t, fw, L);
  for (int i = 0; i < 12; ++i) m.I[i] *= finger_inertia_scale;
  auto make_finger = [&](double side, GeomRole role, dBodyID* body, dGeomID* geom) {
    *body = dBodyCreate(world);
    dBodySetMass(*body, &m);
    dBodySetGravityMode(*body, 0);  // the gripper's mechanism carries the finger's weight
    Eigen::Isometry3d X_CF = X_CG;
    X_CF.translation() += side * (0.5 * opening_m + 0.5 * t) * closing_C;
    SetBodyPose(*body, X_CF);
    *geom = MakeBoxGeom(space, *body, {t, fw, L}, role);
  };
  make_finger(-1.0, kRoleLeftFinger, &left_, &left_geom_);
  make_finger(+1.0, kRoleRightFinger, &right_, &right_geom_);

  // s in [-(max - opening)/2, (opening - min)/2]: open up to the maximum, close down to the minimum.
  const double lo = -0.5 * std::max(0.0, spec.max_width_m - opening_m);
  const double hi = 0.5 * std::max(0.0, opening_m - spec.min_width_m);
  left_slider_ = MakeSlider(world, left_, palm_, closing_C, lo, hi);
  right_slider_ = MakeSlider(world, right_, palm_, -closing_C, lo, hi);
}

GripperRig::~GripperRig() {
  dJointDestroy(left_slider_);
  dJointDestroy(right_slider_);
  dGeomDestroy(palm_geom_);
  dGeomDestroy(left_geom_);
  dGeomDestroy(right_geom_);
  dBodyDestroy(left_);
  dBodyDestroy(right_);
  dBodyDestroy(palm_);
}

void GripperRig::DrivePalmTo(const Eigen::Isometry3d& X_CG_next, double dt) {
  const Eigen::Isometry3d X = BodyPose(palm_);
  // v = (p_next - p) / dt;  w = log(R_next R^T) / dt  (world-frame angular velocity)
  const Eigen::Vector3d v = (X_CG_next.translation() - X.translation()) / dt;
  const Eigen::AngleAxisd err(X_CG_next.linear() * X.linear().transpose());
  const Eigen::Vector3d w = err.angle() * err.axis() / dt;
  dBodySetLinearVel(palm_, v.x(), v.y(), v.z());
  dBodySetAngularVel(palm_, w.x(), w.y(), w.z());
}

void GripperRig::HoldOpen(double k_hold, double v_max, double force_n) {
  for (dJointID j : {left_slider_, right_slider_}) {
    const double v = std::clamp(-k_hold * dJointGetSliderPosition(j), -v_max, v_max);
    dJointSetSliderParam(j, dParamVel, v);
    dJointSetSliderParam(j, dParamFMax, force_n);
  }
}

void GripperRig::Close(double speed, double force_n, double coupling_gain) {
  const double sl = LeftPosition(), sr = RightPosition();
  dJointSetSliderParam(left_slider_, dParamVel, speed + coupling_gain * (sr - sl));
  dJointSetSliderParam(right_slider_, dParamVel, speed + coupling_gain * (sl - sr));
  dJointSetSliderParam(left_slider_, dParamFMax, force_n);
  dJointSetSliderParam(right_slider_, dParamFMax, force_n);
}

Eigen::Isometry3d GripperRig::PalmPose() const { return BodyPose(palm_); }

}  // namespace graspd::sim::internal
