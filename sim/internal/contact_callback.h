#pragma once
// Broadphase/narrowphase callback of the shake test. Internal to sim/ (includes ODE).
// Records which gripper part touched the object and, when enabled, creates contact joints:
// surface.mode = dContactApprox1 | SoftERP | SoftCFM (mu is a coefficient, not a force, with
// Approx1 — ode-shake-test.md), plus spinning friction (soft finger) when rhoN > 0.

#include <array>

#include <ode/ode.h>

namespace graspd::sim::internal {

struct CollideContext {
  dWorldID world = nullptr;
  dJointGroupID group = nullptr;
  bool create_joints = false;
  dSurfaceParameters surface{};
  int max_contacts = 8;
  bool touched_left = false;
  bool touched_right = false;
  bool touched_palm = false;
  int num_contacts = 0;
  std::array<dContact, 64> buffer{};

  void ResetTouches() {
    touched_left = touched_right = touched_palm = false;
    num_contacts = 0;
  }
};

/// Surface parameters for friction coefficient `mu`; soft-finger spinning friction
/// rhoN = (2/3) mu a for a uniform circular patch of radius a (0 disables it).
dSurfaceParameters MakeSurface(double mu, double soft_erp, double soft_cfm, double patch_radius_m);

/// dNearCallback: pass a CollideContext* as data to dSpaceCollide.
void NearCallback(void* data, dGeomID o1, dGeomID o2);

}  // namespace graspd::sim::internal
