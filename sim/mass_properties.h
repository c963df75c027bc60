#pragma once
// Mass properties of uniform-density solids: closed triangle meshes and ODE's primitives.
//
// Closed mesh (divergence theorem, tetrahedra from the origin): for each outward triangle
// (a, b, c) the signed tetrahedron (0, a, b, c) has volume v = a.(b x c) / 6 and second moment
//   S_tet = det(A) A S0 A^T,   A = [a b c],   S0 = [[2 1 1] [1 2 1] [1 1 2]] / 120,
// where S = integral of x x^T dV over the solid. Summing gives V, the first moment and S about
// the origin; then c = first moment / V, S_c = S - V c c^T, and the inertia about the centre of
// mass is I = rho (tr(S_c) Id - S_c).
// All types are copyable values.

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "sim/sim_object.h"

namespace graspd::sim {

struct MassProperties {
  double volume_m3 = 0.0;
  double mass_kg = 0.0;
  Eigen::Vector3d center_of_mass = Eigen::Vector3d::Zero();  ///< in the solid's own frame [m]
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();         ///< about the centre of mass [kg m^2]
};

/// Uniform-density mass properties of a closed mesh. The volume is signed: negative for an
/// inward-oriented mesh (the caller flips it). @pre indices in range.
MassProperties ClosedMeshMassProperties(const std::vector<Eigen::Vector3d>& vertices,
                                        const std::vector<std::array<std::uint32_t, 3>>& triangles,
                                        double density_kg_m3);

/// Closed forms for the primitives (centre of mass at the origin of O; cylinders/capsules along z).
MassProperties PrimitiveMassProperties(const Primitive& primitive, double density_kg_m3);

}  // namespace graspd::sim
