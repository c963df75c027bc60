#pragma once
// Analytic surface samples (points + outward unit normals) of the shapes the default FPFH
// codebook is learnt on: sphere, closed cylinder, box, cup (thick wall, open top), torus (a
// handle) and a plane. Evenly spaced (about `spacing` apart, like a voxel-downsampled cloud) plus
// seeded Gaussian noise on the positions. Used by FpfhCodebook::Default() and by tests.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace grasp {
namespace shapes {

struct SurfaceSamples {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;
  void Add(const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
    points.push_back(p.cast<float>());
    normals.push_back(n.normalized().cast<float>());
  }
};

SurfaceSamples SampleSphere(double radius, double spacing);
/// Axis z, centred at the origin, with both caps when `closed`.
SurfaceSamples SampleCylinder(double radius, double height, double spacing, bool closed);
SurfaceSamples SampleBox(const Eigen::Vector3d& size, double spacing);
/// Cup standing on z = 0, opening toward +z: outer and inner walls, bottom (both sides) and rim.
SurfaceSamples SampleCup(double radius, double height, double wall, double spacing);
/// Torus in the xy-plane: major radius R, tube radius r.
SurfaceSamples SampleTorus(double major_radius, double tube_radius, double spacing);
/// Square patch in the xy-plane, normal +z.
SurfaceSamples SamplePlane(double side, double spacing);

/// Adds N(0, sigma^2) to every coordinate, seeded.
void AddNoise(SurfaceSamples* s, double sigma, std::uint64_t seed);

}  // namespace shapes
}  // namespace grasp
