// Grasp synthesis, paper 002 (task-constrained-grasping-lmnn-kde) §2.3:
//   "we slice the object with a plane constructed by points in the point cloud, and select an
//    approach vector that is orthogonal to the plane. The width of gripper is computed by taking
//    the minimum point spread of the two orthogonal directions to the plane. The height of the
//    gripper is set to a random value."
//
// Choices the paper leaves open, and ours:
//   * The plane. Through a sampled point p with unit normal n, spanned by n and a random unit
//     tangent t = cos(theta) t1 + sin(theta) t2, theta ~ U[0, pi). Its normal is m = n x t. A plane
//     that contains the surface normal cuts across the body (for a cylinder any such plane holds a
//     diameter, for a sphere it is a great circle), so the in-plane spread measures the object's
//     cross-section. The tangent plane (m = n) would measure only a surface chord. Varying theta
//     varies the planes: theta along a cylinder's axis gives side grasps closing across the
//     diameter, theta around it gives grasps along the axis (e.g. top-down on an upright can).
//   * The slab. Points q with |m.(q - p)| <= s/2 (s = slice thickness) and |q - p| <= R, with
//     R = hypot(max_width, finger_width) + margin: the gripper cannot span more than that.
//   * The two orthogonal in-plane directions. With 2-D coordinates a = n.(q - p), b = t.(q - p),
//     closing is the direction of minimum width of the slab (the minimum over hull edges of the
//     farthest hull vertex from the edge line: the minimum width of a convex polygon is attained
//     with one side flush with an edge), axis is the orthogonal in-plane direction. The paper's
//     "minimum of the two spreads" is then the spread along closing, by construction <= the spread
//     along axis. Unlike PCA axes, this stays exact for clipped or asymmetric slabs.
//   * width = (c_max - c_min) + width_margin, where [c_min, c_max] is the slab extent along
//     closing; candidates with width > max_width are dropped (counted as too wide).
//   * The approach is +-m. The sign puts the palm on the side away from the object's bulk:
//     approach.(centroid_O - centre) >= 0. When that is ambiguous (|.| < voxel, e.g. the plane
//     holds the centroid) the palm comes from the sensor's side, where space is seen to be free:
//     approach.(centre - viewpoint) >= 0. So the approach points from the palm toward the object.
//   * The height h ~ U[s, L - s] (L = finger length) is how far the fingertips reach past the slab
//     plane: position = centre + approach (h - L/2), so the slab lies inside the closing region at
//     G-depth z = L/2 - h. centre = p + c_mid closing + v_mid axis, the mid-points of the slab's
//     extents along closing and axis.
//   * R_CG = [closing, axis, approach] with axis = approach x closing (right-handed).
//   * Tangent slices (a fraction `tangent_fraction` of the candidates). The cross-section planes
//     above all contain n, so their approach is never along -n; on a flat object lying on a table
//     (knife, pen) every such candidate closes vertically and meets the table. A tangent candidate
//     uses the tangent plane at p (m = n), approach = -n (palm outside the seen surface), and the
//     points the fingers would enclose: depth d = n.(p - q) in [-s/2, h] (h = the random
//     fingertip depth) within R of p, projected onto the plane (coordinates t1.(q - p),
//     t2.(q - p)); closing and axis as above from that projection. Along the axis the pads span
//     only the finger width w, and the projection reaches R from p (on a pen or a knife, its whole
//     length): so when its axis extent exceeds w, the window [lo, lo + w] with
//     lo = max(v_min, min(-w/2, v_max - w)) (around p, moved inward to lie on the object) sets
//     the axis centre, and the points inside it the closing extent and width. Centring on the
//     whole extent instead put every candidate on a pen near its middle (held-out set: none of
//     the random baseline's 30 top-5 grasps on the six pen clouds had the cap between the pads;
//     the zoo data had 7 cap positives, 48 with the window).
//     position = centre + approach (h - L/2) with centre the mid-point of the extents on the
//     tangent plane. On a sphere or a side of a cylinder deeper than h this is a chord; on a knife
//     it is a top grasp across the blade.
//   * Levelling (our addition; SynthesisOptions::support_plane, set from the scene's table). The
//     paper's construction does not know the table. On an object lying on it, a cross-section
//     candidate that closes along the table normal u puts its lower finger through the table, and
//     a top candidate (approach within 45 degrees of -u) tilted by a side normal reaches into it;
//     the collision check rejects them all, and PlanGrasps' retreat (moving back along the
//     approach) also moves a tilted one sideways off a narrow object. So a candidate that closes
//     within 45 degrees of u or approaches within 45 degrees of -u, and whose palm or fingers
//     (at the grasp pose) come closer than the clearance c to the plane, is rebuilt at the same
//     sample p as an enclosing slice on the plane through p parallel to the table: approach = -u,
//     closing/width/centre from the enclosed points as for a tangent slice, fingertip depth
//     h' = min(h, u.p + d - c) (the paper's random height where it fits, else the fingertips stop
//     c above the table). When h' < the smallest height (p lies within about a slice thickness
//     of the table: a knife blade) or the rebuild is too wide or degenerate, the candidate is kept
//     as built. Measured on held-out knife o10 view 0 (gen-data seed 7, 300 candidates;
//     bench/README "Levelling"): 0 collision-free candidates before, 46 after.
//   * Determinism: candidate i draws from std::mt19937_64 seeded with SplitMix64(seed, i), so it
//     depends on (seed, i) only, and the loop can run in any order.

#include "grasp/synthesis/synthesizer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "grasp/gripper.h"
#include "grasp/parallel_for.h"

namespace grasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::uint64_t CandidateSeed(std::uint64_t seed, std::uint64_t i) { return SplitMix64(seed ^ SplitMix64(i)); }

/// A unit tangent basis (t1, t2) of unit n, fixed per n: t1 = normalize(n x e), e the coordinate
/// axis least aligned with n; t2 = n x t1.
void TangentBasis(const Eigen::Vector3d& n, Eigen::Vector3d* t1, Eigen::Vector3d* t2) {
  Eigen::Index k;
  n.cwiseAbs().minCoeff(&k);
  *t1 = n.cross(Eigen::Vector3d::Unit(k)).normalized();
  *t2 = n.cross(*t1);
}

double Cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

/// Packs plane coordinates (|a|, |b| < 1 m) at 1 um resolution into one sortable 64-bit key,
/// (a + 1 m) in the high and (b + 1 m) in the low 32 bits: sorting keys sorts points by (a, b)
/// lexicographically, several times faster than comparing double pairs.
constexpr double kKeyScale = 1e6;
std::uint64_t PlaneKey(double a, double b) {
  const auto qa = static_cast<std::uint64_t>(std::llround((a + 1.0) * kKeyScale));
  const auto qb = static_cast<std::uint64_t>(std::llround((b + 1.0) * kKeyScale));
  return (qa << 32) | qb;
}
Eigen::Vector2d FromPlaneKey(std::uint64_t k) {
  return {static_cast<double>(k >> 32) / kKeyScale - 1.0, static_cast<double>(k & 0xffffffffull) / kKeyScale - 1.0};
}

/// Andrew's monotone chain over points given as sorted PlaneKeys; returns the hull
/// counter-clockwise without repeating the first vertex (all points if fewer than 3).
void ConvexHull(const std::vector<std::uint64_t>& sorted_keys, std::vector<Eigen::Vector2d>* hull) {
  hull->clear();
  const std::size_t n = sorted_keys.size();
  if (n < 3) {
    for (auto k : sorted_keys) hull->push_back(FromPlaneKey(k));
    return;
  }
  std::vector<Eigen::Vector2d>& H = *hull;
  H.resize(2 * n);
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d p = FromPlaneKey(sorted_keys[i]);
    while (k >= 2 && Cross2(H[k - 2], H[k - 1], p) <= 0) --k;
    H[k++] = p;
  }
  for (std::size_t i = n - 1, t = k + 1; i-- > 0;) {
    const Eigen::Vector2d p = FromPlaneKey(sorted_keys[i]);
    while (k >= t && Cross2(H[k - 2], H[k - 1], p) <= 0) --k;
    H[k++] = p;
  }
  H.resize(k - 1);
}

/// Unit 2-D direction of minimum width of a convex polygon (counter-clockwise `hull`): rotating
/// calipers. For each edge (h_i, h_i+1) with inward unit normal u_i, the width across it is
///   w_i = max_j u_i.(h_j - h_i),
/// and the antipodal vertex j only moves forward as i does, so all w_i cost O(hull size).
Eigen::Vector2d MinWidthDirection(const std::vector<Eigen::Vector2d>& hull) {
  const std::size_t h = hull.size();
  if (h < 2) return Eigen::Vector2d::UnitX();
  if (h == 2) {
    const Eigen::Vector2d e = hull[1] - hull[0];
    return e.norm() > 0 ? Eigen::Vector2d(-e.y(), e.x()).normalized() : Eigen::Vector2d::UnitX();
  }
  // For a counter-clockwise hull the inward normal of edge e = (ex, ey) is (-ey, ex).
  double best = std::numeric_limits<double>::max();
  Eigen::Vector2d best_dir = Eigen::Vector2d::UnitX();
  std::size_t j = 1;
  for (std::size_t i = 0; i < h; ++i) {
    const Eigen::Vector2d& a = hull[i];
    const Eigen::Vector2d e = hull[(i + 1) % h] - a;
    const double len = e.norm();
    if (len <= 0) continue;
    const Eigen::Vector2d u(-e.y() / len, e.x() / len);
    while (u.dot(hull[(j + 1) % h] - a) > u.dot(hull[j] - a)) j = (j + 1) % h;
    const double w = u.dot(hull[j] - a);
    if (w < best) {
      best = w;
      best_dir = u;
    }
  }
  return best_dir;
}

}  // namespace

double EffectiveSliceThickness(const PreparedCloud& cloud, const SynthesisOptions& options) {
  if (options.slice_thickness_m > 0) return options.slice_thickness_m;
  return cloud.voxel_size_m > 0 ? 1.5 * cloud.voxel_size_m : 0.0045;
}

namespace {

/// Per-request constants of the construction.
struct Context {
  const PreparedCloud* cloud;
  const GripperSpec* spec;
  const SynthesisOptions* options;
  double half_s, radius, voxel, h_lo, h_hi;
  Eigen::Vector3d centroid, viewpoint;
  std::optional<Plane> support;  ///< options.support_plane with a unit normal (unset if degenerate)
};

Context MakeContext(const PreparedCloud& cloud, const GripperSpec& spec, const SynthesisOptions& options) {
  Context ctx;
  ctx.cloud = &cloud;
  ctx.spec = &spec;
  ctx.options = &options;
  const double s = EffectiveSliceThickness(cloud, options);
  const double L = spec.finger_length_m;
  ctx.half_s = 0.5 * s;
  ctx.radius = std::hypot(spec.max_width_m, spec.finger_width_m) + options.width_margin_m;
  ctx.voxel = cloud.voxel_size_m > 0 ? cloud.voxel_size_m : 0.003;
  // Depth range of the slab below the fingertips; fingers shorter than 2 s use L/2.
  ctx.h_lo = std::min(s, 0.5 * L);
  ctx.h_hi = std::max(L - s, 0.5 * L);
  ctx.centroid = cloud.frame.centroid;
  ctx.viewpoint = cloud.cloud.viewpoint.cast<double>();
  if (const std::optional<Plane>& plane = options.support_plane) {
    const double norm = plane->normal.norm();
    if (std::isfinite(norm) && norm > 1e-9 && std::isfinite(plane->offset)) {
      ctx.support = Plane{plane->normal / norm, plane->offset / norm};
    }
  }
  return ctx;
}

/// Per-thread scratch buffers.
struct Scratch {
  std::vector<std::uint32_t> idx;
  std::vector<std::uint64_t> keys;
  std::vector<Eigen::Vector2d> hull;
};

using Outcome = SliceInfo::Outcome;

/// One slicing plane at sample point p: normal m and in-plane basis (e1, e2). `enclose` (tangent
/// and levelled slices): the slab is what the fingers enclose, depth m.(p - q) in [-s/2, height],
/// and the approach is -m; else the paper's cross-section slab |m.(q - p)| <= s/2 with approach
/// +-m by the bulk rule.
struct Slice {
  Eigen::Vector3d m, e1, e2;
  bool enclose = false;
  double height = 0.0;
};

/// The candidate of `slice` at sample p (the construction described at the top of this file).
Outcome BuildFromSlice(const Context& ctx, const Eigen::Vector3d& p, const Slice& slice, Scratch* sc, Grasp* g,
                       SliceInfo* info) {
  const std::vector<Eigen::Vector3f>& points = ctx.cloud->cloud.points;
  const GripperSpec& spec = *ctx.spec;
  const Eigen::Vector3d& m = slice.m;
  if (slice.enclose) {
    const double lo = -ctx.half_s, hi = slice.height;
    const Eigen::Vector3d c = p - m * (0.5 * (lo + hi));
    ctx.cloud->tree->Slab(c.cast<float>(), static_cast<float>(std::hypot(ctx.radius, 0.5 * (hi - lo))),
                          m.cast<float>(), static_cast<float>(0.5 * (hi - lo)), &sc->idx);
  } else {
    ctx.cloud->tree->Slab(p.cast<float>(), static_cast<float>(ctx.radius), m.cast<float>(),
                          static_cast<float>(ctx.half_s), &sc->idx);
  }
  if (info) {
    info->plane_normal = m;
    info->slab_points = sc->idx.size();
    info->height_m = slice.height;
  }
  if (sc->idx.size() < 3) return Outcome::kDegenerate;
  sc->keys.clear();
  for (std::uint32_t j : sc->idx) {
    const Eigen::Vector3d d = points[j].cast<double>() - p;
    if (slice.enclose && (d - m * m.dot(d)).squaredNorm() > ctx.radius * ctx.radius) continue;
    sc->keys.push_back(PlaneKey(slice.e1.dot(d), slice.e2.dot(d)));
  }
  if (sc->keys.size() < 3) return Outcome::kDegenerate;
  std::sort(sc->keys.begin(), sc->keys.end());
  ConvexHull(sc->keys, &sc->hull);

  // closing_2 = direction of minimum width; axis_2 its in-plane perpendicular. A set's extents
  // along any direction are those of its hull.
  const Eigen::Vector2d c2 = MinWidthDirection(sc->hull);
  const Eigen::Vector2d v2(-c2.y(), c2.x());
  double c_min = std::numeric_limits<double>::max(), c_max = -c_min, v_min = c_min, v_max = -c_min;
  for (const auto& q : sc->hull) {
    const double c = c2.dot(q), v = v2.dot(q);
    c_min = std::min(c_min, c);
    c_max = std::max(c_max, c);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
  }
  if (slice.enclose && v_max - v_min > spec.finger_width_m) {
    // Enclosing slices reach R from p, along a long object its whole visible length: centring
    // on that would put every candidate at the object's middle. The pads span the finger width
    // along the axis, so the grasp stays at the sample: the window [lo, lo + w] around v = 0,
    // moved inward to lie on the object, and the closing extent of the points inside it.
    const double w = spec.finger_width_m;
    const double lo = std::max(v_min, std::min(-0.5 * w, v_max - w));
    double cw_min = std::numeric_limits<double>::max(), cw_max = -cw_min;
    for (std::uint64_t k : sc->keys) {
      const Eigen::Vector2d q = FromPlaneKey(k);
      const double v = v2.dot(q);
      if (v < lo || v > lo + w) continue;
      cw_min = std::min(cw_min, c2.dot(q));
      cw_max = std::max(cw_max, c2.dot(q));
    }
    if (cw_max >= cw_min) {
      c_min = cw_min;
      c_max = cw_max;
      v_min = lo;
      v_max = lo + w;
    }
  }
  if (info) info->spread_m = c_max - c_min;
  const double width = std::max(c_max - c_min + ctx.options->width_margin_m, spec.min_width_m);
  if (width > spec.max_width_m) return Outcome::kTooWide;

  const Eigen::Vector3d closing = (c2.x() * slice.e1 + c2.y() * slice.e2).normalized();
  const Eigen::Vector3d centre =
      p + 0.5 * (c_min + c_max) * closing + 0.5 * (v_min + v_max) * (v2.x() * slice.e1 + v2.y() * slice.e2);
  Eigen::Vector3d approach = slice.enclose ? Eigen::Vector3d(-m) : m;
  if (!slice.enclose) {
    const double bulk = approach.dot(ctx.centroid - centre);
    if (std::abs(bulk) >= ctx.voxel ? bulk < 0 : approach.dot(centre - ctx.viewpoint) < 0) approach = -approach;
  }
  const Eigen::Vector3d axis = approach.cross(closing).normalized();

  g->width_m = width;
  g->rotation.col(0) = closing;
  g->rotation.col(1) = axis;
  g->rotation.col(2) = closing.cross(axis);  // == approach, re-orthogonalized
  g->position = centre + g->rotation.col(2) * (slice.height - 0.5 * spec.finger_length_m);
  return Outcome::kGrasp;
}

/// Levelling (see the top of this file): does candidate g need rebuilding top-down on `plane`?
bool NeedsLevelling(const Grasp& g, const GripperSpec& spec, const Plane& plane, double clearance) {
  constexpr double kCos45 = 0.70710678118654752;
  const Eigen::Vector3d& u = plane.normal;
  if (!(std::abs(g.closing().dot(u)) > kCos45 || g.approach().dot(u) < -kCos45)) return false;
  return LowestCornerDistance(MakeGripperBoxes(g, spec), plane) < clearance;
}

/// Candidate i of the construction described at the top of this file.
Outcome SynthesizeOne(const Context& ctx, std::uint64_t i, Scratch* sc, Grasp* g, SliceInfo* info,
                      bool* was_levelled = nullptr) {
  const std::vector<Eigen::Vector3f>& points = ctx.cloud->cloud.points;
  std::mt19937_64 rng(CandidateSeed(ctx.options->seed, i));
  const std::size_t sample = std::uniform_int_distribution<std::size_t>(0, points.size() - 1)(rng);
  const double theta = std::uniform_real_distribution<double>(0.0, kPi)(rng);
  const double height = std::uniform_real_distribution<double>(ctx.h_lo, ctx.h_hi)(rng);
  // Drawn last, so that candidate i of a cross-section-only run is unchanged.
  const bool tangent = std::uniform_real_distribution<double>(0.0, 1.0)(rng) < ctx.options->tangent_fraction;

  const Eigen::Vector3d p = points[sample].cast<double>();
  const Eigen::Vector3d n = ctx.cloud->cloud.normals[sample].cast<double>().normalized();
  Eigen::Vector3d t1, t2;
  TangentBasis(n, &t1, &t2);
  const Eigen::Vector3d t = std::cos(theta) * t1 + std::sin(theta) * t2;
  // Slicing-plane normal m and the plane's in-plane basis (e1, e2): (n, t) for a cross-section,
  // (t1, t2) for the tangent plane; m = n x t is unit since n is orthogonal to t.
  Slice slice;
  slice.m = tangent ? n : n.cross(t);
  slice.e1 = tangent ? t1 : n;
  slice.e2 = tangent ? t2 : t;
  slice.enclose = tangent;
  slice.height = height;
  if (info) {
    info->sample = static_cast<std::uint32_t>(sample);
    info->levelled = false;
  }
  Outcome outcome = BuildFromSlice(ctx, p, slice, sc, g, info);
  g->id = static_cast<std::uint32_t>(i);
  const std::optional<Plane>& support = ctx.support;
  const double clearance = ctx.options->support_clearance_m;
  if (outcome != Outcome::kGrasp || !support || !NeedsLevelling(*g, *ctx.spec, *support, clearance)) return outcome;

  // Levelled: the enclosing slice on the plane through p parallel to the support, approach
  // straight down, the fingertips at the random height but at least `clearance` above the support.
  const double level_height = std::min(height, support->SignedDistance(p) - clearance);
  if (level_height < ctx.h_lo) return outcome;
  Slice level;
  level.m = support->normal;
  TangentBasis(level.m, &level.e1, &level.e2);
  level.enclose = true;
  level.height = level_height;
  Grasp levelled;
  levelled.id = g->id;
  SliceInfo level_info;
  if (BuildFromSlice(ctx, p, level, sc, &levelled, info ? &level_info : nullptr) != Outcome::kGrasp) return outcome;
  *g = levelled;
  if (was_levelled) *was_levelled = true;
  if (info) {
    level_info.sample = info->sample;
    level_info.levelled = true;
    *info = level_info;
  }
  return Outcome::kGrasp;
}

bool Usable(const PreparedCloud& cloud) { return !cloud.cloud.empty() && cloud.tree && cloud.cloud.has_normals(); }

}  // namespace

std::optional<Grasp> SynthesizeCandidate(const PreparedCloud& cloud, const GripperSpec& spec,
                                         const SynthesisOptions& options, std::uint32_t i, SliceInfo* info) {
  if (!Usable(cloud)) return std::nullopt;
  const Context ctx = MakeContext(cloud, spec, options);
  thread_local Scratch scratch;
  Grasp g;
  const Outcome o = SynthesizeOne(ctx, i, &scratch, &g, info);
  if (info) info->outcome = o;
  if (o != Outcome::kGrasp) return std::nullopt;
  return g;
}

std::vector<Grasp> SynthesizeGrasps(const PreparedCloud& cloud, const GripperSpec& spec,
                                    const SynthesisOptions& options, SynthesisStats* stats) {
  SynthesisStats local;
  SynthesisStats& st = stats ? *stats : local;
  st = SynthesisStats{};
  std::vector<Grasp> out;
  if (!Usable(cloud) || options.num_candidates <= 0) return out;

  const Context ctx = MakeContext(cloud, spec, options);
  const std::size_t n = static_cast<std::size_t>(options.num_candidates);
  std::vector<Grasp> slots(n);
  std::vector<Outcome> outcomes(n);
  std::vector<char> levelled(n, 0);
  ParallelFor(n, options.num_threads, [&](std::size_t begin, std::size_t end, int /*worker*/) {
    Scratch scratch;
    for (std::size_t i = begin; i < end; ++i) {
      bool was_levelled = false;
      outcomes[i] = SynthesizeOne(ctx, options.first_index + i, &scratch, &slots[i], nullptr, &was_levelled);
      levelled[i] = was_levelled ? 1 : 0;
    }
  });
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    ++st.sampled;
    switch (outcomes[i]) {
      case Outcome::kGrasp:
        out.push_back(slots[i]);
        st.levelled += levelled[i] ? 1 : 0;
        break;
      case Outcome::kTooWide: ++st.too_wide; break;
      case Outcome::kDegenerate: ++st.degenerate; break;
    }
  }
  return out;
}

}  // namespace grasp
