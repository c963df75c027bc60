#include "grasp/features/codebook_shapes.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace grasp {
namespace shapes {
namespace {

constexpr double kPi = 3.14159265358979323846;

int Count(double length, double spacing) { return std::max(1, static_cast<int>(std::lround(length / spacing))); }

// Concentric rings filling a disc of radius r at height z, normal n_z (+1 or -1).
void Disc(double r_in, double r_out, double z, double nz, double spacing, SurfaceSamples* s) {
  const int rings = Count(r_out - r_in, spacing);
  for (int i = 0; i <= rings; ++i) {
    const double rho = r_in + (r_out - r_in) * i / rings;
    if (rho < 1e-9) {
      s->Add({0, 0, z}, {0, 0, nz});
      continue;
    }
    const int n = Count(2 * kPi * rho, spacing);
    for (int j = 0; j < n; ++j) {
      const double t = 2 * kPi * (j + 0.5 * (i % 2)) / n;
      s->Add({rho * std::cos(t), rho * std::sin(t), z}, {0, 0, nz});
    }
  }
}

// Lateral surface of a cylinder of radius r, z in [z0, z1], normals outward (sign +1) or inward.
void Tube(double r, double z0, double z1, double sign, double spacing, SurfaceSamples* s) {
  const int nz = Count(z1 - z0, spacing), nt = Count(2 * kPi * r, spacing);
  for (int i = 0; i <= nz; ++i) {
    const double z = z0 + (z1 - z0) * i / nz;
    for (int j = 0; j < nt; ++j) {
      const double t = 2 * kPi * (j + 0.5 * (i % 2)) / nt;
      s->Add({r * std::cos(t), r * std::sin(t), z}, {sign * std::cos(t), sign * std::sin(t), 0});
    }
  }
}

}  // namespace

SurfaceSamples SampleSphere(double radius, double spacing) {
  SurfaceSamples s;
  // Fibonacci lattice: n points of equal area 4 pi r^2 / n.
  const int n = std::max(8, static_cast<int>(4 * kPi * radius * radius / (spacing * spacing)));
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double t = golden * i;
    const Eigen::Vector3d u(rho * std::cos(t), rho * std::sin(t), z);
    s.Add(radius * u, u);
  }
  return s;
}

SurfaceSamples SampleCylinder(double radius, double height, double spacing, bool closed) {
  SurfaceSamples s;
  Tube(radius, -0.5 * height, 0.5 * height, +1.0, spacing, &s);
  if (closed) {
    Disc(0.0, radius - 0.5 * spacing, 0.5 * height, +1.0, spacing, &s);
    Disc(0.0, radius - 0.5 * spacing, -0.5 * height, -1.0, spacing, &s);
  }
  return s;
}

SurfaceSamples SampleBox(const Eigen::Vector3d& size, double spacing) {
  SurfaceSamples s;
  const Eigen::Vector3d h = 0.5 * size;
  for (int axis = 0; axis < 3; ++axis) {
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    const int na = Count(size[a], spacing), nb = Count(size[b], spacing);
    for (double sign : {-1.0, 1.0}) {
      for (int i = 0; i <= na; ++i)
        for (int j = 0; j <= nb; ++j) {
          // Each edge belongs to one face only: x faces own their edges, y faces own the y-z
          // edges (their rows i = 0, na), z faces own none.
          if (axis == 1 && (j == 0 || j == nb)) continue;
          if (axis == 2 && (i == 0 || i == na || j == 0 || j == nb)) continue;
          Eigen::Vector3d p;
          p[axis] = sign * h[axis];
          p[a] = -h[a] + size[a] * i / na;
          p[b] = -h[b] + size[b] * j / nb;
          Eigen::Vector3d n = Eigen::Vector3d::Zero();
          n[axis] = sign;
          s.Add(p, n);
        }
    }
  }
  return s;
}

SurfaceSamples SampleCup(double radius, double height, double wall, double spacing) {
  SurfaceSamples s;
  Tube(radius, 0.0, height, +1.0, spacing, &s);                    // outer wall
  Tube(radius - wall, wall, height, -1.0, spacing, &s);            // inner wall, normals inward
  Disc(0.0, radius - 0.5 * spacing, 0.0, -1.0, spacing, &s);       // underside
  Disc(0.0, radius - wall - 0.5 * spacing, wall, +1.0, spacing, &s);  // inside bottom
  Disc(radius - wall + 0.5 * spacing, radius - 0.5 * spacing, height, +1.0, spacing, &s);  // rim
  return s;
}

SurfaceSamples SampleTorus(double major_radius, double tube_radius, double spacing) {
  SurfaceSamples s;
  const int nu = Count(2 * kPi * major_radius, spacing), nv = Count(2 * kPi * tube_radius, spacing);
  for (int i = 0; i < nu; ++i) {
    const double u = 2 * kPi * i / nu;
    for (int j = 0; j < nv; ++j) {
      const double v = 2 * kPi * (j + 0.5 * (i % 2)) / nv;
      const Eigen::Vector3d n(std::cos(v) * std::cos(u), std::cos(v) * std::sin(u), std::sin(v));
      const Eigen::Vector3d c(major_radius * std::cos(u), major_radius * std::sin(u), 0.0);
      s.Add(c + tube_radius * n, n);
    }
  }
  return s;
}

SurfaceSamples SamplePlane(double side, double spacing) {
  SurfaceSamples s;
  const int n = Count(side, spacing);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) s.Add({-0.5 * side + side * i / n, -0.5 * side + side * j / n, 0.0}, {0, 0, 1});
  return s;
}

void AddNoise(SurfaceSamples* s, double sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  for (auto& p : s->points) {
    p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng)).cast<float>();
  }
}

}  // namespace shapes
}  // namespace grasp
