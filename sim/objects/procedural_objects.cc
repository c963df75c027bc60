#include "sim/objects/procedural_objects.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "absl/strings/str_cat.h"
#include "sim/objects/mesh_builder.h"

namespace graspd::sim {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Ring = std::vector<Vector3d>;
constexpr PartLabel kBody = PartLabel::kBody;

void SetColor(LabelledMesh* m, PartLabel l, Rgb c) { m->part_rgb[static_cast<std::size_t>(l)] = c; }

LabelledMesh Start(ObjectClass c) {
  LabelledMesh m;
  m.object_class = c;
  m.density_kg_m3 = DefaultDensity(c);
  for (auto& rgb : m.part_rgb) rgb = {180, 180, 180};
  return m;
}

/// X_OL that maps the lathe axis z_L onto O's +x, the axis passing through (0, 0, z_axis).
Eigen::Isometry3d AlongX(double z_axis) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(M_PI / 2.0, Vector3d::UnitY()).toRotationMatrix();  // R_y(90) z -> x
  X.translation() = Vector3d(0.0, 0.0, z_axis);
  return X;
}

/// Ellipse of semi-axes (a_y, a_z) in the plane x = const, centred at (x, 0, z_c), k points.
Ring EllipseRingX(double x, double a_y, double a_z, double z_c, int k) {
  Ring ring;
  for (int s = 0; s < k; ++s) {
    const double phi = 2.0 * M_PI * s / k;
    ring.emplace_back(x, a_y * std::cos(phi), z_c + a_z * std::sin(phi));
  }
  return ring;
}

/// Rectangle [y_lo, y_hi] x [z_lo, z_hi] in the plane x = const.
Ring RectRingX(double x, double y_lo, double y_hi, double z_lo, double z_hi) {
  return {Vector3d(x, y_lo, z_lo), Vector3d(x, y_hi, z_lo), Vector3d(x, y_hi, z_hi), Vector3d(x, y_lo, z_hi)};
}

/// An open container's shell as one lathe: outer wall up to the rim, rim, the opening band of the
/// inner wall, the rest of the inner wall, inner bottom. r_outer(z) = r0 + (r1 - r0) z / h.
void AddContainerShell(MeshBuilder* b, LabelledMesh* m, double r0, double r1, double h, double wall,
                       double bottom, double band, int segments) {
  auto r_outer = [&](double z) { return r0 + (r1 - r0) * z / h; };
  band = std::min(band, 0.5 * (h - bottom));
  const std::vector<Vector2d> profile = {
      {r0, 0.0}, {r_outer(0.5 * h), 0.5 * h}, {r1, h}, {r1 - wall, h},
      {r_outer(h - band) - wall, h - band}, {r_outer(bottom) - wall, bottom}};
  b->AddLathe(profile, {kBody, kBody, PartLabel::kOpening, PartLabel::kOpening, kBody}, kBody, kBody, segments);
  m->openings.push_back({Vector3d(0.0, 0.0, h), Vector3d::UnitZ(), r1 - wall});
}

}  // namespace

double DefaultDensity(ObjectClass c) {
  switch (c) {
    case ObjectClass::kMug: return 2000.0;
    case ObjectClass::kGlass: return 2500.0;
    case ObjectClass::kBottle: return 1000.0;
    case ObjectClass::kKnife: return 4000.0;
    case ObjectClass::kHammer: return 3000.0;
    case ObjectClass::kScrewdriver: return 1500.0;
    case ObjectClass::kPen: return 1200.0;
    case ObjectClass::kUnknown: break;
  }
  return 500.0;
}

LabelledMesh MakeMug(const MugParams& p) {
  LabelledMesh m = Start(ObjectClass::kMug);
  MeshBuilder b(&m);
  const double h = p.height_m, t = p.wall_m;
  AddContainerShell(&b, &m, p.radius_bottom_m, p.radius_top_m, h, t, p.bottom_m, p.opening_band_m, p.segments);

  // Handle: a tube of radius r_h along a half-ellipse in the xz plane (theta in [0, pi]):
  //   x(theta) = x_end(theta) + reach sin(theta),  z(theta) = z_c + b cos(theta),
  //   x_end(theta) = lerp(x_top, x_bottom, (1 - cos theta) / 2),  x_* = r_outer(z_*) - eps,
  // so both ends leave the wall radially (dx_end/dtheta = 0 there) and their end discs (planes
  // x = r_outer - eps, eps = 0.6 wall) stay inside the wall: r_h^2 < 2 r eps (checked by the
  // parameter ranges: r >= 3 cm, wall >= 3 mm, r_h <= 7 mm).
  auto r_outer = [&](double z) { return p.radius_bottom_m + (p.radius_top_m - p.radius_bottom_m) * z / h; };
  const double z_top = p.handle_high * h, z_bottom = p.handle_low * h;
  const double z_c = 0.5 * (z_top + z_bottom), half = 0.5 * (z_top - z_bottom);
  const double eps = 0.6 * t;
  const double x_top = r_outer(z_top) - eps, x_bottom = r_outer(z_bottom) - eps;
  const int n_path = 20, k = 12;
  std::vector<Ring> rings;
  std::vector<PartLabel> bands;
  for (int j = 0; j <= n_path; ++j) {
    const double th = M_PI * j / n_path;
    const double w = 0.5 * (1.0 - std::cos(th));
    const Vector3d c(x_top + (x_bottom - x_top) * w + p.handle_reach_m * std::sin(th), 0.0, z_c + half * std::cos(th));
    // Tangent T = (dx/dtheta, dz/dtheta); in-plane normal N = (-T_z, T_x) (xz components).
    const double tx = 0.5 * (x_bottom - x_top) * std::sin(th) + p.handle_reach_m * std::cos(th);
    const double tz = -half * std::sin(th);
    const Vector3d n = Vector3d(-tz, 0.0, tx).normalized();
    Ring ring;
    for (int s = 0; s < k; ++s) {
      const double phi = 2.0 * M_PI * s / k;
      ring.push_back(c + p.handle_radius_m * (std::cos(phi) * n + std::sin(phi) * Vector3d::UnitY()));
    }
    rings.push_back(std::move(ring));
    if (j < n_path) bands.push_back(PartLabel::kHandle);
  }
  b.AddLoft(rings, bands, PartLabel::kHandle, PartLabel::kHandle);
  b.RestOnGround();
  return m;
}

LabelledMesh MakeGlass(const GlassParams& p) {
  LabelledMesh m = Start(ObjectClass::kGlass);
  MeshBuilder b(&m);
  AddContainerShell(&b, &m, p.radius_bottom_m, p.radius_top_m, p.height_m, p.wall_m, p.base_m, p.opening_band_m,
                    p.segments);
  b.RestOnGround();
  return m;
}

LabelledMesh MakeBottle(const BottleParams& p) {
  LabelledMesh m = Start(ObjectClass::kBottle);
  MeshBuilder b(&m);
  const double hb = p.body_height_m, hs = p.shoulder_height_m;
  std::vector<Vector2d> profile = {{p.body_radius_m, 0.0}, {p.body_radius_m, hb}};
  std::vector<PartLabel> bands = {kBody};
  // Shoulder: quarter ellipse r = r_n + (R - r_n) cos(a), z = h_b + h_s sin(a), a in (0, pi/2].
  for (int i = 1; i <= 6; ++i) {
    const double a = 0.5 * M_PI * i / 6;
    profile.emplace_back(p.neck_radius_m + (p.body_radius_m - p.neck_radius_m) * std::cos(a), hb + hs * std::sin(a));
    bands.push_back(kBody);
  }
  const double z_cap = hb + hs + p.neck_height_m;
  profile.emplace_back(p.neck_radius_m, z_cap);                       // neck
  bands.push_back(kBody);
  profile.emplace_back(p.cap_radius_m, z_cap);                        // cap underside
  bands.push_back(PartLabel::kCap);
  profile.emplace_back(p.cap_radius_m, z_cap + p.cap_height_m);       // cap side
  bands.push_back(PartLabel::kCap);
  b.AddLathe(profile, bands, kBody, PartLabel::kCap, p.segments);
  b.RestOnGround();
  return m;
}

LabelledMesh MakeKnife(const KnifeParams& p) {
  LabelledMesh m = Start(ObjectClass::kKnife);
  MeshBuilder b(&m);
  const double z_c = 0.5 * p.handle_thickness_m;
  // Handle: elliptic section (width/2, thickness/2) from x = -L_h to x = 0, slightly tapered.
  {
    const double ay = 0.5 * p.handle_width_m, az = 0.5 * p.handle_thickness_m, lh = p.handle_length_m;
    std::vector<Ring> rings = {EllipseRingX(-lh, 0.9 * ay, 0.9 * az, z_c, 16),
                               EllipseRingX(-0.9 * lh, ay, az, z_c, 16), EllipseRingX(-0.1 * lh, ay, az, z_c, 16),
                               EllipseRingX(0.0, 0.95 * ay, 0.95 * az, z_c, 16)};
    b.AddLoft(rings, {PartLabel::kHandle, PartLabel::kHandle, PartLabel::kHandle}, PartLabel::kHandle,
              PartLabel::kHandle);
  }
  // Blade: spine straight at y_s; the edge y_lo(s) = y_s - w f(s), s = x / L, with
  // f = 1 up to s = 0.55 and f = 1 - ((s - 0.55) / 0.45)^2 after (curving up to the point).
  {
    const double y_s = 0.3 * p.handle_width_m, w = p.blade_width_m, L = p.blade_length_m;
    const double z_lo = z_c - 0.5 * p.blade_thickness_m, z_hi = z_c + 0.5 * p.blade_thickness_m;
    std::vector<Ring> rings = {RectRingX(-0.01, y_s - std::min(w, 0.5 * p.handle_width_m), y_s, z_lo, z_hi)};
    const int n = 14;
    for (int i = 0; i <= n; ++i) {
      const double s = 0.002 / L + (1.0 - 0.002 / L) * i / n;
      const double f = s <= 0.55 ? 1.0 : 1.0 - std::pow((s - 0.55) / 0.45, 2);
      const double width = std::max(w * f, 0.0004);
      rings.push_back(RectRingX(s * L, y_s - width, y_s, z_lo, z_hi));
    }
    b.AddLoft(rings, std::vector<PartLabel>(rings.size() - 1, PartLabel::kBlade), PartLabel::kBlade,
              PartLabel::kBlade);
  }
  b.RestOnGround();
  return m;
}

LabelledMesh MakeHammer(const HammerParams& p) {
  LabelledMesh m = Start(ObjectClass::kHammer);
  MeshBuilder b(&m);
  const double z_c = 0.5 * p.head_height_m, L = p.handle_length_m;
  const double ay = 0.5 * p.handle_width_m, az = 0.5 * p.handle_height_m;
  b.AddLoft({EllipseRingX(0.0, 1.05 * ay, 1.05 * az, z_c, 16), EllipseRingX(0.1 * L, ay, az, z_c, 16),
             EllipseRingX(0.7 * L, 0.85 * ay, 0.85 * az, z_c, 16), EllipseRingX(L, 0.85 * ay, 0.85 * az, z_c, 16)},
            {PartLabel::kHandle, PartLabel::kHandle, PartLabel::kHandle}, PartLabel::kHandle, PartLabel::kHandle);
  Eigen::Isometry3d X_OH = Eigen::Isometry3d::Identity();
  X_OH.translation() = Vector3d(L, 0.0, z_c);
  b.AddBox(Vector3d(p.head_width_m, p.head_length_m, p.head_height_m), X_OH, PartLabel::kHead);
  b.RestOnGround();
  return m;
}

LabelledMesh MakeScrewdriver(const ScrewdriverParams& p) {
  LabelledMesh m = Start(ObjectClass::kScrewdriver);
  MeshBuilder b(&m);
  const double rh = p.handle_radius_m, lh = p.handle_length_m, rs = p.shaft_radius_m;
  const Eigen::Isometry3d X_OL = AlongX(rh);  // lathe z_L = O's x, axis at height r_h
  b.AddLathe({{0.75 * rh, 0.0}, {rh, 0.1 * lh}, {rh, 0.8 * lh}, {0.55 * rh, lh}},
             {PartLabel::kHandle, PartLabel::kHandle, PartLabel::kHandle}, PartLabel::kHandle, PartLabel::kHandle,
             p.segments, X_OL);
  const double x_end = lh + p.shaft_length_m;
  b.AddLathe({{rs, lh - 0.01}, {rs, x_end}}, {PartLabel::kShaft}, PartLabel::kShaft, PartLabel::kShaft,
             std::max(12, p.segments / 2), X_OL);
  // Flat tip: rectangle sections from inside the shaft end (half side 0.7 r_s, inside the circle)
  // to the blade edge (half width r_s, half thickness 0.2 r_s).
  b.AddLoft({RectRingX(x_end - 0.002, -0.7 * rs, 0.7 * rs, rh - 0.7 * rs, rh + 0.7 * rs),
             RectRingX(x_end + p.tip_length_m, -rs, rs, rh - 0.2 * rs, rh + 0.2 * rs)},
            {PartLabel::kTip}, PartLabel::kTip, PartLabel::kTip);
  b.RestOnGround();
  return m;
}

LabelledMesh MakePen(const PenParams& p) {
  LabelledMesh m = Start(ObjectClass::kPen);
  MeshBuilder b(&m);
  const double r = p.radius_m, rc = p.radius_m + p.cap_extra_m, L = p.length_m;
  const Eigen::Isometry3d X_OL = AlongX(rc);
  // Barrel: back end at x = 0, tip cone (hidden under the cap) over the last 1.5 cm.
  b.AddLathe({{r, 0.0}, {r, L - 0.015}, {0.35 * r, L}}, {kBody, kBody}, kBody, kBody, p.segments, X_OL);
  // Cap: solid, from x0 to x1 = L + 3 mm, rounded front.
  const double x1 = L + 0.003, x0 = x1 - p.cap_length_m;
  b.AddLathe({{rc, x0}, {rc, x1 - 0.002}, {0.8 * rc, x1}}, {PartLabel::kCap, PartLabel::kCap}, PartLabel::kCap,
             PartLabel::kCap, p.segments, X_OL);
  // Clip on the +y side, overlapping the cap by 0.25 mm.
  Eigen::Isometry3d X_OC = Eigen::Isometry3d::Identity();
  X_OC.translation() = Vector3d(x1 - 0.004 - 0.5 * p.clip_length_m, rc + 0.0005, rc);
  b.AddBox(Vector3d(p.clip_length_m, 0.0015, 0.004), X_OC, PartLabel::kCap);
  b.RestOnGround();
  return m;
}

namespace {

class Drawer {
 public:
  explicit Drawer(std::uint64_t seed) : rng_(seed) {}
  double Uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  /// One palette entry, each channel jittered by +-12 and clamped to [0, 255].
  Rgb Color(const std::vector<Rgb>& palette) {
    const Rgb& base = palette[std::uniform_int_distribution<std::size_t>(0, palette.size() - 1)(rng_)];
    Rgb c;
    for (int i = 0; i < 3; ++i) {
      const int v = base[i] + std::uniform_int_distribution<int>(-12, 12)(rng_);
      c[i] = static_cast<std::uint8_t>(std::clamp(v, 0, 255));
    }
    return c;
  }

 private:
  std::mt19937_64 rng_;
};

const std::vector<Rgb> kBright = {{230, 230, 225}, {200, 30, 35},  {30, 70, 170},  {40, 140, 60},
                                  {235, 200, 40},  {30, 30, 30},   {240, 120, 30}};
const std::vector<Rgb> kMetal = {{185, 185, 190}, {160, 162, 168}, {205, 205, 210}};
const std::vector<Rgb> kDarkMetal = {{70, 70, 75}, {95, 95, 100}, {50, 50, 55}};
const std::vector<Rgb> kWood = {{160, 110, 60}, {120, 80, 45}, {190, 150, 95}};
const std::vector<Rgb> kGlassy = {{200, 220, 230}, {190, 230, 210}, {215, 215, 220}};
const std::vector<Rgb> kBottleBody = {{40, 110, 50}, {110, 60, 25}, {200, 220, 230}, {40, 80, 160}};

}  // namespace

absl::StatusOr<LabelledMesh> RandomObject(ObjectClass object_class, std::uint64_t seed) {
  Drawer d(seed);
  LabelledMesh m;
  switch (object_class) {
    case ObjectClass::kMug: {
      MugParams p;
      p.radius_bottom_m = d.Uniform(0.030, 0.045);
      p.radius_top_m = p.radius_bottom_m * d.Uniform(1.0, 1.12);
      p.height_m = d.Uniform(0.080, 0.120);
      p.wall_m = d.Uniform(0.003, 0.006);
      p.bottom_m = d.Uniform(0.004, 0.008);
      p.handle_low = d.Uniform(0.18, 0.30);
      p.handle_high = d.Uniform(0.68, 0.80);
      p.handle_reach_m = d.Uniform(0.020, 0.035);
      p.handle_radius_m = d.Uniform(0.004, 0.007);
      m = MakeMug(p);
      const Rgb body = d.Color(kBright);
      SetColor(&m, kBody, body);
      SetColor(&m, PartLabel::kOpening, body);
      SetColor(&m, PartLabel::kHandle, d.Uniform(0.0, 1.0) < 0.5 ? body : d.Color(kBright));
      break;
    }
    case ObjectClass::kGlass: {
      GlassParams p;
      p.radius_bottom_m = d.Uniform(0.025, 0.035);
      p.radius_top_m = p.radius_bottom_m * d.Uniform(1.0, 1.3);
      p.height_m = d.Uniform(0.080, 0.150);
      p.wall_m = d.Uniform(0.002, 0.004);
      p.base_m = d.Uniform(0.005, 0.015);
      m = MakeGlass(p);
      const Rgb body = d.Color(kGlassy);
      SetColor(&m, kBody, body);
      SetColor(&m, PartLabel::kOpening, body);
      break;
    }
    case ObjectClass::kBottle: {
      BottleParams p;
      p.body_radius_m = d.Uniform(0.025, 0.045);
      p.body_height_m = d.Uniform(0.10, 0.20);
      p.shoulder_height_m = d.Uniform(0.020, 0.050);
      p.neck_radius_m = d.Uniform(0.010, 0.016);
      p.neck_height_m = d.Uniform(0.015, 0.040);
      p.cap_radius_m = p.neck_radius_m + d.Uniform(0.001, 0.003);
      p.cap_height_m = d.Uniform(0.012, 0.025);
      m = MakeBottle(p);
      SetColor(&m, kBody, d.Color(kBottleBody));
      SetColor(&m, PartLabel::kCap, d.Color(kBright));
      break;
    }
    case ObjectClass::kKnife: {
      KnifeParams p;
      p.blade_length_m = d.Uniform(0.08, 0.20);
      p.blade_width_m = d.Uniform(0.015, 0.040);
      p.blade_thickness_m = d.Uniform(0.0015, 0.003);
      p.handle_length_m = d.Uniform(0.08, 0.12);
      p.handle_width_m = d.Uniform(0.015, 0.025);
      p.handle_thickness_m = d.Uniform(0.010, 0.018);
      m = MakeKnife(p);
      SetColor(&m, PartLabel::kBlade, d.Color(kMetal));
      SetColor(&m, PartLabel::kHandle, d.Uniform(0.0, 1.0) < 0.5 ? d.Color(kWood) : d.Color(kBright));
      break;
    }
    case ObjectClass::kHammer: {
      HammerParams p;
      p.handle_length_m = d.Uniform(0.22, 0.33);
      p.handle_width_m = d.Uniform(0.018, 0.030);
      p.handle_height_m = d.Uniform(0.012, 0.020);
      p.head_length_m = d.Uniform(0.08, 0.13);
      p.head_width_m = d.Uniform(0.020, 0.035);
      p.head_height_m = d.Uniform(0.022, 0.035);
      m = MakeHammer(p);
      SetColor(&m, PartLabel::kHead, d.Color(kDarkMetal));
      SetColor(&m, PartLabel::kHandle, d.Uniform(0.0, 1.0) < 0.5 ? d.Color(kWood) : d.Color(kBright));
      break;
    }
    case ObjectClass::kScrewdriver: {
      ScrewdriverParams p;
      p.handle_radius_m = d.Uniform(0.011, 0.018);
      p.handle_length_m = d.Uniform(0.08, 0.12);
      p.shaft_radius_m = d.Uniform(0.002, 0.004);
      p.shaft_length_m = d.Uniform(0.06, 0.15);
      p.tip_length_m = d.Uniform(0.008, 0.012);
      m = MakeScrewdriver(p);
      SetColor(&m, PartLabel::kHandle, d.Color(kBright));
      const Rgb metal = d.Color(kMetal);
      SetColor(&m, PartLabel::kShaft, metal);
      SetColor(&m, PartLabel::kTip, metal);
      break;
    }
    case ObjectClass::kPen: {
      PenParams p;
      p.radius_m = d.Uniform(0.004, 0.006);
      p.length_m = d.Uniform(0.12, 0.15);
      p.cap_length_m = d.Uniform(0.030, 0.050);
      p.cap_extra_m = d.Uniform(0.0005, 0.0012);
      p.clip_length_m = p.cap_length_m * d.Uniform(0.6, 0.8);
      m = MakePen(p);
      const Rgb body = d.Color(kBright);
      SetColor(&m, kBody, body);
      SetColor(&m, PartLabel::kCap, d.Uniform(0.0, 1.0) < 0.5 ? body : d.Color(kBright));
      break;
    }
    case ObjectClass::kUnknown:
      return absl::InvalidArgumentError("RandomObject: class 'unknown' has no procedural generator");
  }
  m.seed = seed;
  return m;
}

}  // namespace graspd::sim
