#pragma once
// Gripper-object contacts of the shake test, with contact reuse. Internal to sim/ (includes ODE).
//
// Contact surface: dContactApprox1 | SoftERP | SoftCFM (mu is a coefficient, not a force, with
// Approx1 — ode-shake-test.md), plus spinning friction (soft finger) when rhoN > 0.
//
// Contact reuse: while the object is held, a finger hardly moves relative to it, yet the
// narrowphase (box vs trimesh/convex/spheres) dominates the step cost. For every gripper geom G
// the manager caches the contacts of its last narrowphase in the object's body frame B together
// with the relative pose T_BG. A later step reuses them while every point of G has moved less than
// `reuse_tolerance_m` relative to B since then:
//   |t_now - t_cache| + theta(R_now R_cache^T) r_G < tolerance,   r_G = bounding radius of G,
// updating each cached contact's depth by the finger's displacement d_B at the contact point:
//   d_B = T_now T_cache^-1 p_B - p_B,   depth = depth_cache -/+ d_B . n_B
// (minus when the finger is body 1: ODE's normal points into body 1). Contacts that would start
// within the tolerance are missed for at most that much penetration. tolerance = 0 disables reuse.
//
// Contact reduction: box-vs-trimesh and box-vs-spheres return many near-duplicate contacts, and
// QuickStep's cost grows with the number of constraint rows. Each gripper geom keeps at most
// `max_contacts_per_geom` contacts: the deepest one, then repeatedly the contact farthest from
// those kept (farthest-point sampling), which keeps the corners of the contact patch and so its
// ability to resist torque, the reason for a patch at all (ode-shake-test.md: two point contacts
// cannot resist twist about the grasp axis). The sampling stops early when the farthest remaining
// contact lies within `merge_distance_m` of a kept one: such near-duplicates (a trimesh returns
// several per facet under a pad) add constraint rows, and QuickStep's cost is proportional to the
// rows, but barely move the patch's extent.
//
// Pad model (opt-in): the whole contact set of a gripper geom becomes ONE contact whose tilt and
// spin limits come from the patch's extent (ComputePadPatch): 5-6 rows per pad instead of 4 per
// kept point, and the twist capacity of a uniformly pressed pad instead of the corners'.

#include <array>
#include <vector>

#include <Eigen/Geometry>
#include <ode/ode.h>

#include "sim/internal/ode_object.h"

namespace graspd::sim::internal {

/// Surface parameters for friction coefficient `mu`; soft-finger spinning friction
/// rhoN = (2/3) mu a for a uniform circular patch of radius a (0 disables it).
dSurfaceParameters MakeSurface(double mu, double soft_erp, double soft_cfm, double patch_radius_m);

/// One pad's contact patch reduced to a single contact (the pad model). Points and normals in any
/// one frame; normals all oriented the same way (into the gripper).
///   p = pressure centroid: contact points weighted by depth (a rigid pad on a linear-elastic
///       layer presses in proportion to penetration); n = normalised weighted mean normal;
///       depth = the deepest contact.
///   u = principal axis of the points in the pad plane, v = n x u.
///   spin_radius = mean distance from the patch's area centroid over the patch (the points'
///       convex hull in the plane, uniform pressure): the twist a pad resists is
///       mu f_n spin_radius (a quarter of the length if the hull is a segment; a point gives 0).
///   tilt_u / tilt_v = distance from p to the patch edge along u / v (the smaller side): the tilt
///       about v / u a rigid pad resists before it lifts off one edge is f_n times that.
struct PadPatch {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d u = Eigen::Vector3d::UnitX();
  double depth = 0.0;
  double spin_radius = 0.0;
  double tilt_u = 0.0;
  double tilt_v = 0.0;
};
/// `points`, `normals`, `depths` of equal, non-zero length; depths >= 0.
PadPatch ComputePadPatch(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                         const std::vector<double>& depths);

struct ContactStats {
  long narrowphase_runs = 0;  ///< gripper-geom vs object narrowphases computed
  long reuses = 0;            ///< gripper-geom vs object contact sets reused
  long contacts_emitted = 0;  ///< contacts reported (joints created or, on approach, counted)
};

class ContactManager {
 public:
  /// `gripper_geoms`: palm, left finger, right finger (roles from dGeomGetData).
  /// `object_top`: the object's geom or nested space; `object_body` its body.
  /// `max_contacts_per_pair` bounds what one dCollide returns; `max_contacts_per_geom` is the
  /// size of the patch kept per gripper geom after reduction (ReduceContacts), which also drops
  /// contacts within `merge_distance_m` of a kept one.
  ContactManager(dWorldID world, dJointGroupID group, std::array<dGeomID, 3> gripper_geoms, dGeomID object_top,
                 dBodyID object_body, int max_contacts_per_pair, int max_contacts_per_geom, double merge_distance_m,
                 double reuse_tolerance_m);

  void set_surface(const dSurfaceParameters& s) { surface_ = s; }
  /// Pad model (PhysicsParams::pad_contacts): each gripper geom's unreduced contact set becomes
  /// one contact (ComputePadPatch; rows normal, 2 friction, 2 tilt, spin) instead of the reduced
  /// patch; `min_spin_radius_m` floors the patch's mean radius (a point or short line contact).
  void set_pad_model(bool enabled, double min_spin_radius_m) {
    pad_model_ = enabled;
    min_spin_radius_ = min_spin_radius_m;
  }

  /// Broadphase over `space`, then narrowphase or reuse per gripper geom. Creates contact
  /// joints in the group when `create_joints`. Afterwards touched_*() tell who touched.
  void Collide(dSpaceID space, bool create_joints);

  bool touched_left() const { return touched_[kRoleLeftFinger]; }
  bool touched_right() const { return touched_[kRoleRightFinger]; }
  bool touched_palm() const { return touched_[kRolePalm]; }
  int num_contacts() const { return num_contacts_; }
  const ContactStats& stats() const { return stats_; }

 private:
  struct CachedContact {
    dContactGeom geom;      // as computed (g1, g2, sides)
    Eigen::Vector3d p_B;    // contact point in the object body frame
    Eigen::Vector3d n_B;    // normal in B
    double depth = 0.0;
    bool gripper_is_g1 = false;
  };
  struct Cache {
    bool valid = false;
    bool seen = false;      // broadphase reported this gripper geom this step
    Eigen::Isometry3d T_BG = Eigen::Isometry3d::Identity();
    std::vector<CachedContact> contacts;
    double radius = 0.0;    // bounding radius of the gripper geom about its own origin
  };

  static void ReduceContacts(std::vector<CachedContact>* contacts, int keep, double merge_distance_m);
  static void TopCallback(void* data, dGeomID o1, dGeomID o2);
  static void NarrowCallback(void* data, dGeomID o1, dGeomID o2);
  void HandlePair(dGeomID gripper_geom, dGeomID object_geom);
  void Emit(int slot, const Eigen::Isometry3d& X_CB, const Eigen::Isometry3d& T_BG_now, bool create_joints);
  void EmitPad(int slot, const std::vector<CachedContact>& live, const std::vector<double>& depths,
               const Eigen::Isometry3d& X_CB);

  dWorldID world_;
  dJointGroupID group_;
  std::array<dGeomID, 3> gripper_geoms_;
  dGeomID object_top_;
  dBodyID object_body_;
  int max_contacts_;
  int max_per_geom_;
  double merge_distance_;
  double tolerance_;
  dSurfaceParameters surface_{};
  bool pad_model_ = false;
  double min_spin_radius_ = 0.0;

  std::array<Cache, 3> caches_;
  std::array<bool, 5> touched_{};
  int num_contacts_ = 0;
  bool create_joints_ = false;
  Eigen::Isometry3d X_CB_ = Eigen::Isometry3d::Identity();
  ContactStats stats_;
  // Narrowphase scratch.
  int collecting_slot_ = -1;
  std::array<dContactGeom, 64> buffer_{};
  // Pad-model scratch.
  std::vector<CachedContact> pad_live_;
  std::vector<double> pad_depths_;
  std::vector<Eigen::Vector3d> pad_points_, pad_normals_;
};

}  // namespace graspd::sim::internal
