#include "sim/internal/contact_callback.h"

#include <algorithm>
#include <cstdint>

#include "sim/internal/ode_object.h"

namespace graspd::sim::internal {

dSurfaceParameters MakeSurface(double mu, double soft_erp, double soft_cfm, double patch_radius_m) {
  dSurfaceParameters s{};
  s.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
  s.mu = mu;
  s.soft_erp = soft_erp;
  s.soft_cfm = soft_cfm;
  if (patch_radius_m > 0.0 && mu > 0.0) {
    // Spinning friction only: rho, rho2 < 0 add no rows (ODE contact getInfo1/getInfo2);
    // with dContactApprox1_N the spin torque limit is rhoN * f_n.
    s.mode |= dContactMu2 | dContactRolling;
    s.mu2 = mu;
    s.rho = -1.0;
    s.rho2 = -1.0;
    s.rhoN = 2.0 / 3.0 * mu * patch_radius_m;
  }
  return s;
}

void NearCallback(void* data, dGeomID o1, dGeomID o2) {
  if (dGeomIsSpace(o1) || dGeomIsSpace(o2)) {
    dSpaceCollide2(o1, o2, data, &NearCallback);  // descend into the voxel-sphere space
    return;
  }
  auto* ctx = static_cast<CollideContext*>(data);
  const auto r1 = reinterpret_cast<std::intptr_t>(dGeomGetData(o1));
  const auto r2 = reinterpret_cast<std::intptr_t>(dGeomGetData(o2));
  if ((r1 == kRoleObject) == (r2 == kRoleObject)) return;  // only gripper-object pairs
  const int max_contacts = std::min<int>(ctx->max_contacts, static_cast<int>(ctx->buffer.size()));
  const int n = dCollide(o1, o2, max_contacts, &ctx->buffer[0].geom, sizeof(dContact));
  if (n <= 0) return;
  switch (r1 == kRoleObject ? r2 : r1) {
    case kRoleLeftFinger: ctx->touched_left = true; break;
    case kRoleRightFinger: ctx->touched_right = true; break;
    case kRolePalm: ctx->touched_palm = true; break;
    default: break;
  }
  ctx->num_contacts += n;
  if (!ctx->create_joints) return;
  dBodyID b1 = dGeomGetBody(o1), b2 = dGeomGetBody(o2);
  for (int i = 0; i < n; ++i) {
    ctx->buffer[i].surface = ctx->surface;
    dJointID j = dJointCreateContact(ctx->world, ctx->group, &ctx->buffer[i]);
    dJointAttach(j, b1, b2);
  }
}

}  // namespace graspd::sim::internal
