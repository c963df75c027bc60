#include "tests/util/analytic_clouds.h"

#include <cmath>
#include <functional>
#include <random>
#include <vector>

namespace grasp::testutil {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// One surface patch: its area and a sampler mapping two uniforms in [0,1) to a point and its
/// outward unit normal in O (area-uniform when the map has constant Jacobian).
struct Patch {
  double area = 0.0;
  std::function<void(double, double, Eigen::Vector3d*, Eigen::Vector3d*)> sample;
  // For maps with a non-constant Jacobian (torus): accept-reject weight in [0,1].
  std::function<double(double, double)> weight;
};

PointCloud SamplePatches(const std::vector<Patch>& patches, const SurfaceOptions& options) {
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, options.noise_stddev_m > 0 ? options.noise_stddev_m : 1.0);
  std::vector<double> areas;
  for (const Patch& p : patches) areas.push_back(p.area);
  std::discrete_distribution<int> pick(areas.begin(), areas.end());

  PointCloud cloud;
  if (options.visible_from) cloud.viewpoint = options.visible_from->cast<float>();
  cloud.points.reserve(options.num_points);
  cloud.normals.reserve(options.num_points);
  for (int i = 0; i < options.num_points; ++i) {
    const Patch& patch = patches[pick(rng)];
    Eigen::Vector3d p_O, n_O;
    for (;;) {
      const double a = uniform(rng), b = uniform(rng);
      if (patch.weight && uniform(rng) > patch.weight(a, b)) continue;
      patch.sample(a, b, &p_O, &n_O);
      break;
    }
    Eigen::Vector3d p_C = options.X_CO * p_O;
    const Eigen::Vector3d n_C = options.X_CO.linear() * n_O;
    if (options.noise_stddev_m > 0) p_C += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    if (options.visible_from && n_C.dot(*options.visible_from - p_C) <= 0.0) continue;
    cloud.points.push_back(p_C.cast<float>());
    cloud.normals.push_back(n_C.normalized().cast<float>());
  }
  if (options.color) cloud.rgb.assign(cloud.points.size(), *options.color);
  return cloud;
}

/// Lateral surface of a cylinder (outward when `outward`, else facing the axis), z in [z0, z1].
Patch CylinderWall(double r, double z0, double z1, bool outward) {
  Patch p;
  p.area = 2.0 * kPi * r * (z1 - z0);
  p.sample = [=](double a, double b, Eigen::Vector3d* x, Eigen::Vector3d* n) {
    const double th = 2.0 * kPi * a;
    *x = {r * std::cos(th), r * std::sin(th), z0 + b * (z1 - z0)};
    *n = Eigen::Vector3d(std::cos(th), std::sin(th), 0.0) * (outward ? 1.0 : -1.0);
  };
  return p;
}

/// Annulus r in [r0, r1] at height z with normal (0, 0, nz); area-uniform via r = sqrt(.).
Patch Annulus(double r0, double r1, double z, double nz) {
  Patch p;
  p.area = kPi * (r1 * r1 - r0 * r0);
  p.sample = [=](double a, double b, Eigen::Vector3d* x, Eigen::Vector3d* n) {
    const double r = std::sqrt(r0 * r0 + a * (r1 * r1 - r0 * r0));
    const double th = 2.0 * kPi * b;
    *x = {r * std::cos(th), r * std::sin(th), z};
    *n = {0.0, 0.0, nz};
  };
  return p;
}

/// Axis-aligned rectangle face of a box: normal along +-axis `k`, centred at `c`.
Patch BoxFace(const Eigen::Vector3d& size, int k, double sign) {
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  Patch p;
  p.area = size[i] * size[j];
  p.sample = [=](double a, double b, Eigen::Vector3d* x, Eigen::Vector3d* n) {
    x->setZero();
    (*x)[k] = sign * 0.5 * size[k];
    (*x)[i] = (a - 0.5) * size[i];
    (*x)[j] = (b - 0.5) * size[j];
    n->setZero();
    (*n)[k] = sign;
  };
  return p;
}

}  // namespace

PointCloud SampleCylinder(double radius, double height, bool caps, const SurfaceOptions& options) {
  std::vector<Patch> patches{CylinderWall(radius, -0.5 * height, 0.5 * height, true)};
  if (caps) {
    patches.push_back(Annulus(0.0, radius, 0.5 * height, 1.0));
    patches.push_back(Annulus(0.0, radius, -0.5 * height, -1.0));
  }
  return SamplePatches(patches, options);
}

PointCloud SampleBox(const Eigen::Vector3d& size, const SurfaceOptions& options) {
  std::vector<Patch> patches;
  for (int k = 0; k < 3; ++k) {
    patches.push_back(BoxFace(size, k, 1.0));
    patches.push_back(BoxFace(size, k, -1.0));
  }
  return SamplePatches(patches, options);
}

PointCloud SampleSphere(double radius, const SurfaceOptions& options) {
  Patch p;
  p.area = 4.0 * kPi * radius * radius;
  // Archimedes: z uniform in [-r, r] and azimuth uniform give an area-uniform sphere sample.
  p.sample = [=](double a, double b, Eigen::Vector3d* x, Eigen::Vector3d* n) {
    const double z = 2.0 * a - 1.0;
    const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double th = 2.0 * kPi * b;
    *n = {s * std::cos(th), s * std::sin(th), z};
    *x = radius * *n;
  };
  return SamplePatches({p}, options);
}

PointCloud SampleCup(const CupShape& shape, const SurfaceOptions& options) {
  const double r_out = shape.outer_radius;
  const double r_in = shape.outer_radius - shape.wall_thickness;
  const double z_bottom = -0.5 * shape.height;
  const double z_top = 0.5 * shape.height;
  const double z_floor = z_bottom + shape.wall_thickness;  // inside bottom face
  std::vector<Patch> patches{
      CylinderWall(r_out, z_bottom, z_top, true),     // outer wall
      CylinderWall(r_in, z_floor, z_top, false),      // inner wall faces the axis
      Annulus(r_in, r_out, z_top, 1.0),               // rim
      Annulus(0.0, r_out, z_bottom, -1.0),            // outside of the bottom
      Annulus(0.0, r_in, z_floor, 1.0),               // inside floor
  };
  if (shape.handle) {
    // Half torus in the x-z plane, centre-line radius R around (r_out, 0, 0), the part outside
    // the wall (x >= r_out). Parameters: u along the centre line in [-pi/2, pi/2], v around
    // the tube. Area element (R + rho cos v) rho du dv: accept-reject on (R + rho cos v)/(R + rho).
    const double R = shape.handle_major_radius, rho = shape.handle_tube_radius;
    Patch h;
    h.area = 2.0 * kPi * rho * kPi * R;  // half torus area (pi R)(2 pi rho)
    h.weight = [=](double /*a*/, double b) { return (R + rho * std::cos(2.0 * kPi * b)) / (R + rho); };
    h.sample = [=](double a, double b, Eigen::Vector3d* x, Eigen::Vector3d* n) {
      const double u = kPi * (a - 0.5);  // angle along the centre line
      const double v = 2.0 * kPi * b;    // angle around the tube
      const Eigen::Vector3d radial(std::cos(u), 0.0, std::sin(u));  // centre-line direction from its centre
      const Eigen::Vector3d centre = Eigen::Vector3d(r_out, 0.0, 0.0) + R * radial;
      *n = std::cos(v) * radial + std::sin(v) * Eigen::Vector3d::UnitY();
      *x = centre + rho * *n;
    };
    patches.push_back(h);
  }
  return SamplePatches(patches, options);
}

PointCloud SamplePlanePatch(double side, const SurfaceOptions& options) {
  return SamplePatches({BoxFace(Eigen::Vector3d(side, side, 0.0), 2, 1.0)}, options);
}

void AppendCloud(const PointCloud& b, PointCloud* a) {
  a->points.insert(a->points.end(), b.points.begin(), b.points.end());
  a->normals.insert(a->normals.end(), b.normals.begin(), b.normals.end());
  a->rgb.insert(a->rgb.end(), b.rgb.begin(), b.rgb.end());
}

}  // namespace grasp::testutil
