#include "sim/internal/contact_callback.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <mutex>

#include "sim/internal/ode_object.h"

namespace graspd::sim::internal {
namespace {

Eigen::Isometry3d GeomPose(dGeomID g) {
  const dReal* p = dGeomGetPosition(g);
  const dReal* R = dGeomGetRotation(g);  // row-major 3x4
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) X.linear()(i, j) = R[4 * i + j];
    X.translation()[i] = p[i];
  }
  return X;
}

double BoundingRadius(dGeomID g) {
  if (dGeomGetClass(g) == dBoxClass) {
    dVector3 L;
    dGeomBoxGetLengths(g, L);
    return 0.5 * Eigen::Vector3d(L[0], L[1], L[2]).norm();
  }
  dReal aabb[6];
  dGeomGetAABB(g, aabb);
  return 0.5 * Eigen::Vector3d(aabb[1] - aabb[0], aabb[3] - aabb[2], aabb[5] - aabb[4]).norm();
}

bool IsObject(dGeomID g) { return reinterpret_cast<std::intptr_t>(dGeomGetData(g)) == kRoleObject; }

}  // namespace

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

namespace {

// Integral of sqrt(1 + x^2) (the polar integral of r over a triangle, below).
double SecCubedIntegral(double x) { return 0.5 * (x * std::sqrt(1.0 + x * x) + std::asinh(x)); }

double Cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Convex hull (Andrew's monotone chain), counter-clockwise, collinear points dropped.
std::vector<Eigen::Vector2d> ConvexHull2(std::vector<Eigen::Vector2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (pts.size() < 3) return pts;
  std::vector<Eigen::Vector2d> hull(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && Cross2(hull[k - 1] - hull[k - 2], pts[i] - hull[k - 2]) <= 0.0) --k;
    hull[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross2(hull[k - 1] - hull[k - 2], pts[i - 1] - hull[k - 2]) <= 0.0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

}  // namespace

PadPatch ComputePadPatch(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                         const std::vector<double>& depths) {
  PadPatch pad;
  const std::size_t n = points.size();
  double wsum = 0.0;
  for (double d : depths) wsum += d;
  const bool equal = !(wsum > 1e-12);
  Eigen::Vector3d nsum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const double w = equal ? 1.0 / static_cast<double>(n) : depths[i] / wsum;
    pad.p += w * points[i];
    nsum += w * normals[i];
    pad.depth = std::max(pad.depth, depths[i]);
  }
  pad.n = nsum.norm() > 1e-12 ? Eigen::Vector3d(nsum.normalized()) : normals[0];
  // Plane basis e1, e2 (deterministic), then the principal axis u of the points in it.
  int k = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::abs(pad.n[i]) < std::abs(pad.n[k])) k = i;
  }
  const Eigen::Vector3d e1 = pad.n.cross(Eigen::Vector3d::Unit(k)).normalized();
  const Eigen::Vector3d e2 = pad.n.cross(e1);
  double cxx = 0.0, cyy = 0.0, cxy = 0.0;
  for (const Eigen::Vector3d& x : points) {
    const double a = (x - pad.p).dot(e1), b = (x - pad.p).dot(e2);
    cxx += a * a, cyy += b * b, cxy += a * b;
  }
  const double angle = 0.5 * std::atan2(2.0 * cxy, cxx - cyy);
  pad.u = std::cos(angle) * e1 + std::sin(angle) * e2;
  const Eigen::Vector3d v = pad.n.cross(pad.u);
  std::vector<Eigen::Vector2d> q(n);
  double umin = 0.0, umax = 0.0, vmin = 0.0, vmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    q[i] = Eigen::Vector2d((points[i] - pad.p).dot(pad.u), (points[i] - pad.p).dot(v));
    umin = std::min(umin, q[i].x()), umax = std::max(umax, q[i].x());
    vmin = std::min(vmin, q[i].y()), vmax = std::max(vmax, q[i].y());
  }
  pad.tilt_u = std::min(umax, -umin);
  pad.tilt_v = std::min(vmax, -vmin);
  // Spin rows are pure torques about n: the pad twists about whichever centre resists least,
  // for uniform pressure about the patch's area centroid g (not the pressure centroid p).
  // r_mean = mean distance from g over the hull: sum over edges A->B of the triangle (g, A, B),
  // in polar coordinates about g: area h (t_B - t_A) / 2, integral of r = h^3 / 3 [S(t/h)]
  // from t_A to t_B, h = distance of g from the edge's line, t = position along it from the foot
  // of the normal, S(x) = integral of sqrt(1 + x^2).
  std::vector<Eigen::Vector2d> hull = ConvexHull2(q);
  double area = 0.0;
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; hull.size() >= 3 && i < hull.size(); ++i) {
    const Eigen::Vector2d& A = hull[i];
    const Eigen::Vector2d& B = hull[(i + 1) % hull.size()];
    const double a2 = Cross2(A, B);  // twice the signed area of (0, A, B)
    area += 0.5 * a2;
    g += a2 / 6.0 * (A + B);
  }
  const double extent = std::max(umax - umin, vmax - vmin);
  if (area > 1e-3 * extent * extent && area > 0.0) {
    g /= area;
    double moment = 0.0;
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const Eigen::Vector2d A = hull[i] - g;
      const Eigen::Vector2d B = hull[(i + 1) % hull.size()] - g;
      const double L = (B - A).norm();
      if (L < 1e-12) continue;
      const Eigen::Vector2d e = (B - A) / L;
      const double h = Cross2(A, e);
      if (h < 1e-12) continue;  // g on this edge's line: a triangle of no area
      moment += h * h * h / 3.0 * (SecCubedIntegral(B.dot(e) / h) - SecCubedIntegral(A.dot(e) / h));
    }
    pad.spin_radius = moment / area;
  } else if (umax - umin > 1e-9) {
    // A segment along u (a line contact): mean distance from its midpoint, a quarter of its length.
    pad.spin_radius = 0.25 * (umax - umin);
  }
  return pad;
}

ContactManager::ContactManager(dWorldID world, dJointGroupID group, std::array<dGeomID, 3> gripper_geoms,
                               dGeomID object_top, dBodyID object_body, int max_contacts_per_pair,
                               int max_contacts_per_geom, double merge_distance_m, double reuse_tolerance_m)
    : world_(world),
      group_(group),
      gripper_geoms_(gripper_geoms),
      object_top_(object_top),
      object_body_(object_body),
      max_contacts_(std::clamp(max_contacts_per_pair, 1, 64)),
      max_per_geom_(std::max(1, max_contacts_per_geom)),
      merge_distance_(std::max(0.0, merge_distance_m)),
      tolerance_(reuse_tolerance_m) {
  for (int i = 0; i < 3; ++i) caches_[i].radius = BoundingRadius(gripper_geoms_[i]);
}

void ContactManager::Collide(dSpaceID space, bool create_joints) {
  X_CB_ = BodyPose(object_body_);
  create_joints_ = create_joints;
  touched_.fill(false);
  num_contacts_ = 0;
  for (auto& c : caches_) c.seen = false;
  dSpaceCollide(space, this, &ContactManager::TopCallback);
  // No AABB overlap this step: nothing touches; the next overlap runs a fresh narrowphase.
  for (auto& c : caches_) {
    if (!c.seen) c.valid = false;
  }
}

void ContactManager::TopCallback(void* data, dGeomID o1, dGeomID o2) {
  auto* self = static_cast<ContactManager*>(data);
  // Top level: gripper geoms and the object's top geom (a geom or the voxel-sphere space).
  const bool o1_gripper = o1 == self->gripper_geoms_[0] || o1 == self->gripper_geoms_[1] || o1 == self->gripper_geoms_[2];
  const bool o2_gripper = o2 == self->gripper_geoms_[0] || o2 == self->gripper_geoms_[1] || o2 == self->gripper_geoms_[2];
  if (o1_gripper == o2_gripper) return;
  if (o1_gripper && o2 == self->object_top_) self->HandlePair(o1, o2);
  if (o2_gripper && o1 == self->object_top_) self->HandlePair(o2, o1);
}

void ContactManager::HandlePair(dGeomID gripper_geom, dGeomID object_geom) {
  const int slot = static_cast<int>(std::find(gripper_geoms_.begin(), gripper_geoms_.end(), gripper_geom) -
                                    gripper_geoms_.begin());
  Cache& cache = caches_[slot];
  cache.seen = true;
  const Eigen::Isometry3d T_BG_now = X_CB_.inverse() * GeomPose(gripper_geom);
  if (cache.valid && tolerance_ > 0.0) {
    // Motion bound of any point of G relative to B since the cache: |dt| + theta r_G.
    const Eigen::Isometry3d delta = T_BG_now * cache.T_BG.inverse();
    const double theta = Eigen::AngleAxisd(delta.linear()).angle();
    const double moved = (T_BG_now.translation() - cache.T_BG.translation()).norm() + theta * cache.radius;
    if (moved < tolerance_) {
      ++stats_.reuses;
      Emit(slot, X_CB_, T_BG_now, create_joints_);
      return;
    }
  }
  ++stats_.narrowphase_runs;
  cache.contacts.clear();
  collecting_slot_ = slot;
  if (dGeomIsSpace(object_geom)) {
    dSpaceCollide2(gripper_geom, object_geom, this, &ContactManager::NarrowCallback);
  } else {
    NarrowCallback(this, gripper_geom, object_geom);
  }
  collecting_slot_ = -1;
  if (!pad_model_) ReduceContacts(&cache.contacts, max_per_geom_, merge_distance_);
  cache.T_BG = T_BG_now;
  cache.valid = true;
  Emit(slot, X_CB_, T_BG_now, create_joints_);
}

namespace {

// Debian's ODE 0.16 is built without ODE_EXT_mt_collisions: its trimesh (OPCODE) colliders keep
// caches that are not safe to use from two threads at once (we saw "dIN_RANGE(index, 0,
// getMeshTriangleCount())" assertions with two simulators on two threads). Trimesh narrowphases
// are therefore serialised process-wide unless ODE says its collisions are thread-safe; the other
// colliders (box, capsule, cylinder, convex, sphere) keep no shared state and run in parallel.
// Serialising changes no result: each call still sees only its own geoms.
bool TrimeshNeedsLock() {
  static const bool needs = dCheckConfiguration("ODE_EXT_mt_collisions") == 0;
  return needs;
}
std::mutex& TrimeshMutex() {
  static std::mutex mu;
  return mu;
}

}  // namespace

void ContactManager::NarrowCallback(void* data, dGeomID o1, dGeomID o2) {
  auto* self = static_cast<ContactManager*>(data);
  if (IsObject(o1) == IsObject(o2)) return;
  std::unique_lock<std::mutex> trimesh_lock(TrimeshMutex(), std::defer_lock);
  if ((dGeomGetClass(o1) == dTriMeshClass || dGeomGetClass(o2) == dTriMeshClass) && TrimeshNeedsLock()) {
    trimesh_lock.lock();
  }
  const int n = dCollide(o1, o2, self->max_contacts_, self->buffer_.data(), sizeof(dContactGeom));
  if (trimesh_lock.owns_lock()) trimesh_lock.unlock();
  Cache& cache = self->caches_[self->collecting_slot_];
  const Eigen::Isometry3d X_BC = self->X_CB_.inverse();
  for (int i = 0; i < n; ++i) {
    const dContactGeom& g = self->buffer_[i];
    CachedContact c;
    c.geom = g;
    c.p_B = X_BC * Eigen::Vector3d(g.pos[0], g.pos[1], g.pos[2]);
    c.n_B = X_BC.linear() * Eigen::Vector3d(g.normal[0], g.normal[1], g.normal[2]);
    c.depth = g.depth;
    c.gripper_is_g1 = !IsObject(g.g1);
    cache.contacts.push_back(c);
  }
}

void ContactManager::ReduceContacts(std::vector<CachedContact>* contacts, int keep, double merge_distance_m) {
  std::vector<CachedContact>& all = *contacts;
  if (all.empty() || (static_cast<int>(all.size()) <= keep && merge_distance_m <= 0.0)) return;
  // Farthest-point sampling from the deepest contact; ties go to the lower index (deterministic).
  std::size_t first = 0;
  for (std::size_t i = 1; i < all.size(); ++i) {
    if (all[i].depth > all[first].depth) first = i;
  }
  std::vector<CachedContact> kept{all[first]};
  // d2[i] = squared distance of contact i to the nearest kept contact
  std::vector<double> d2(all.size());
  for (std::size_t i = 0; i < all.size(); ++i) d2[i] = (all[i].p_B - all[first].p_B).squaredNorm();
  const double merge2 = merge_distance_m * merge_distance_m;
  while (static_cast<int>(kept.size()) < keep) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < all.size(); ++i) {
      if (d2[i] > d2[best]) best = i;
    }
    // The rest coincide with (d2 = 0) or lie within the merge distance of kept contacts.
    if (d2[best] <= 0.0 || d2[best] <= merge2) break;
    kept.push_back(all[best]);
    for (std::size_t i = 0; i < all.size(); ++i) {
      d2[i] = std::min(d2[i], (all[i].p_B - all[best].p_B).squaredNorm());
    }
  }
  // Nothing dropped: keep the collider's order (the order of the contact joints, hence of
  // QuickStep's rows, so results without near-duplicates do not depend on merge_distance_m).
  if (kept.size() == all.size()) return;
  all = std::move(kept);
}

void ContactManager::Emit(int slot, const Eigen::Isometry3d& X_CB, const Eigen::Isometry3d& T_BG_now,
                          bool create_joints) {
  const Cache& cache = caches_[slot];
  const std::intptr_t role = reinterpret_cast<std::intptr_t>(dGeomGetData(gripper_geoms_[slot]));
  // Finger points move by delta = T_now T_cache^-1 (in B) since the narrowphase.
  const Eigen::Isometry3d delta = T_BG_now * cache.T_BG.inverse();
  pad_live_.clear();
  pad_depths_.clear();
  for (const CachedContact& c : cache.contacts) {
    const Eigen::Vector3d d_B = delta * c.p_B - c.p_B;
    // ODE's normal points into body 1: moving body 1 by d along n reduces the depth by d.n.
    const double depth = c.depth + (c.gripper_is_g1 ? -1.0 : 1.0) * d_B.dot(c.n_B);
    if (depth < 0.0) continue;  // separated since
    if (pad_model_) {
      pad_live_.push_back(c);
      pad_depths_.push_back(depth);
      continue;
    }
    if (role >= 0 && role < static_cast<std::intptr_t>(touched_.size())) touched_[role] = true;
    ++num_contacts_;
    ++stats_.contacts_emitted;
    if (!create_joints) continue;
    dContact contact{};
    contact.geom = c.geom;
    const Eigen::Vector3d p_C = X_CB * c.p_B;
    const Eigen::Vector3d n_C = X_CB.linear() * c.n_B;
    for (int k = 0; k < 3; ++k) {
      contact.geom.pos[k] = p_C[k];
      contact.geom.normal[k] = n_C[k];
    }
    contact.geom.depth = depth;
    contact.surface = surface_;
    dJointID j = dJointCreateContact(world_, group_, &contact);
    dJointAttach(j, dGeomGetBody(c.geom.g1), dGeomGetBody(c.geom.g2));
  }
  if (pad_model_ && !pad_live_.empty()) {
    if (role >= 0 && role < static_cast<std::intptr_t>(touched_.size())) touched_[role] = true;
    ++num_contacts_;
    ++stats_.contacts_emitted;
    if (create_joints) EmitPad(slot, pad_live_, pad_depths_, X_CB);
  }
}

void ContactManager::EmitPad(int slot, const std::vector<CachedContact>& live, const std::vector<double>& depths,
                             const Eigen::Isometry3d& X_CB) {
  // In B, normals turned to point into the gripper (ODE: into body 1; the pad's body 1 is the finger).
  pad_points_.clear();
  pad_normals_.clear();
  for (const CachedContact& c : live) {
    pad_points_.push_back(c.p_B);
    pad_normals_.push_back(c.gripper_is_g1 ? c.n_B : Eigen::Vector3d(-c.n_B));
  }
  const PadPatch pad = ComputePadPatch(pad_points_, pad_normals_, depths);
  const CachedContact& first = live.front();
  dGeomID gripper = gripper_geoms_[slot];
  dGeomID object = first.gripper_is_g1 ? first.geom.g2 : first.geom.g1;
  dContact contact{};
  contact.geom = first.geom;
  contact.geom.g1 = gripper;
  contact.geom.g2 = object;
  contact.geom.side1 = -1;
  contact.geom.side2 = -1;
  const Eigen::Vector3d p_C = X_CB * pad.p;
  const Eigen::Vector3d n_C = X_CB.linear() * pad.n;
  const Eigen::Vector3d u_C = X_CB.linear() * pad.u;
  for (int k = 0; k < 3; ++k) {
    contact.geom.pos[k] = p_C[k];
    contact.geom.normal[k] = n_C[k];
    contact.fdir1[k] = u_C[k];
  }
  contact.geom.depth = pad.depth;
  contact.surface = surface_;
  // Rows: normal, two Approx1 friction rows (t1 = u, t2 = n x u), tilt about u and about v
  // (limits f_n tilt_v, f_n tilt_u: a rigid pad pivots on the patch edge beyond them), spin
  // (mu f_n r_mean). Negative coefficients add no row (ODE's contact getInfo1).
  contact.surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM | dContactMu2 | dContactFDir1 | dContactRolling;
  contact.surface.mu2 = surface_.mu;
  contact.surface.rho = pad.tilt_v > 1e-6 ? pad.tilt_v : -1.0;
  contact.surface.rho2 = pad.tilt_u > 1e-6 ? pad.tilt_u : -1.0;
  const double spin = surface_.mu * std::max(pad.spin_radius, min_spin_radius_);
  contact.surface.rhoN = spin > 0.0 ? spin : -1.0;
  dJointID j = dJointCreateContact(world_, group_, &contact);
  dJointAttach(j, dGeomGetBody(gripper), dGeomGetBody(object));
}

}  // namespace graspd::sim::internal
