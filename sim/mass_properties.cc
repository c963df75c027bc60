#include "sim/mass_properties.h"

#include <cmath>

namespace graspd::sim {

MassProperties ClosedMeshMassProperties(const std::vector<Eigen::Vector3d>& vertices,
                                        const std::vector<std::array<std::uint32_t, 3>>& triangles,
                                        double density_kg_m3) {
  Eigen::Matrix3d S0;
  S0 << 2, 1, 1, 1, 2, 1, 1, 1, 2;
  S0 /= 120.0;
  // Work relative to a vertex-ish reference point to reduce cancellation far from the origin.
  const Eigen::Vector3d ref = vertices.empty() ? Eigen::Vector3d::Zero() : vertices.front();

  double V = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (const auto& t : triangles) {
    Eigen::Matrix3d A;
    A.col(0) = vertices[t[0]] - ref;
    A.col(1) = vertices[t[1]] - ref;
    A.col(2) = vertices[t[2]] - ref;
    const double det = A.determinant();  // = 6 v
    V += det / 6.0;
    // first moment of a tetrahedron = v (a + b + c + 0) / 4
    first += det / 6.0 * (A.col(0) + A.col(1) + A.col(2)) / 4.0;
    S += det * A * S0 * A.transpose();
  }
  MassProperties mp;
  mp.volume_m3 = V;
  if (std::abs(V) < 1e-300) return mp;
  const Eigen::Vector3d c = first / V;  // relative to ref
  // S_c = S - V c c^T
  const Eigen::Matrix3d Sc = S - V * c * c.transpose();
  mp.mass_kg = density_kg_m3 * V;
  mp.center_of_mass = c + ref;
  mp.inertia = density_kg_m3 * (Sc.trace() * Eigen::Matrix3d::Identity() - Sc);
  return mp;
}

MassProperties PrimitiveMassProperties(const Primitive& p, double rho) {
  MassProperties mp;
  const double r = p.radius_m, L = p.length_m;
  switch (p.type) {
    case PrimitiveType::kBox: {
      const Eigen::Vector3d& s = p.box_size;
      mp.volume_m3 = s.prod();
      mp.mass_kg = rho * mp.volume_m3;
      // I_xx = m (y^2 + z^2) / 12, ...
      mp.inertia.diagonal() << s.y() * s.y() + s.z() * s.z(), s.x() * s.x() + s.z() * s.z(),
          s.x() * s.x() + s.y() * s.y();
      mp.inertia *= mp.mass_kg / 12.0;
      break;
    }
    case PrimitiveType::kSphere:
      mp.volume_m3 = 4.0 / 3.0 * M_PI * r * r * r;
      mp.mass_kg = rho * mp.volume_m3;
      mp.inertia = Eigen::Matrix3d::Identity() * (0.4 * mp.mass_kg * r * r);
      break;
    case PrimitiveType::kCylinder:
      mp.volume_m3 = M_PI * r * r * L;
      mp.mass_kg = rho * mp.volume_m3;
      // I_zz = m r^2 / 2, I_xx = I_yy = m (3 r^2 + L^2) / 12
      mp.inertia.diagonal() << mp.mass_kg * (3 * r * r + L * L) / 12.0, mp.mass_kg * (3 * r * r + L * L) / 12.0,
          0.5 * mp.mass_kg * r * r;
      break;
    case PrimitiveType::kCapsule: {
      // Cylinder (mass mc) plus two hemispheres (total ms): the closed form ODE's dMassSetCapsule uses.
      const double mc = rho * M_PI * r * r * L;
      const double ms = rho * 4.0 / 3.0 * M_PI * r * r * r;
      mp.volume_m3 = M_PI * r * r * L + 4.0 / 3.0 * M_PI * r * r * r;
      mp.mass_kg = mc + ms;
      const double Izz = 0.5 * mc * r * r + 0.4 * ms * r * r;
      const double Ixx = mc * (0.25 * r * r + L * L / 12.0) + ms * (0.4 * r * r + 0.375 * r * L + 0.25 * L * L);
      mp.inertia.diagonal() << Ixx, Ixx, Izz;
      break;
    }
  }
  return mp;
}

}  // namespace graspd::sim
