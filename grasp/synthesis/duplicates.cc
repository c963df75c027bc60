#include "grasp/synthesis/duplicates.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace grasp {
namespace {

// trace(R_a^T R_b) and trace(R_a^T R_b diag(-1, -1, 1)) from the column dot products:
// trace(R_a^T R_b) = sum_j a_j . b_j over the columns (closing, axis, approach).
void Traces(const Grasp& a, const Grasp& b, double* same, double* flipped) {
  const double c = a.rotation.col(0).dot(b.rotation.col(0));
  const double y = a.rotation.col(1).dot(b.rotation.col(1));
  const double z = a.rotation.col(2).dot(b.rotation.col(2));
  *same = c + y + z;
  *flipped = -c - y + z;
}

}  // namespace

double SymmetricRotationAngle(const Grasp& a, const Grasp& b) {
  double same = 0.0, flipped = 0.0;
  Traces(a, b, &same, &flipped);
  // Angle of a rotation R: trace(R) = 1 + 2 cos(theta).
  const double cos_theta = std::clamp((std::max(same, flipped) - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(cos_theta);
}

bool AreDuplicates(const Grasp& a, const Grasp& b, const DuplicateTolerance& tolerance) {
  if (!tolerance.enabled()) return false;
  if (std::abs(a.width_m - b.width_m) > tolerance.width_m) return false;
  if ((a.position - b.position).squaredNorm() > tolerance.position_m * tolerance.position_m) return false;
  double same = 0.0, flipped = 0.0;
  Traces(a, b, &same, &flipped);
  return std::max(same, flipped) >= 1.0 + 2.0 * std::cos(tolerance.angle_rad);
}

std::vector<std::size_t> KeepDistinct(const std::vector<Grasp>& grasps, const std::vector<std::size_t>& order,
                                      const DuplicateTolerance& tolerance) {
  if (!tolerance.enabled()) return order;
  // Kept grasps hashed by position on a grid of cell = position_m (at least 0.1 mm): a duplicate
  // of grasp i lies in i's cell or one of its 26 neighbours, so each check reads a few cells
  // instead of every kept grasp (5,000 distinct candidates: 12.5 M comparisons without it).
  const double cell = std::max(tolerance.position_m, 1e-4);
  // Cell coordinates clamped to +-2^52 before the cast (a client's cloud may sit anywhere);
  // the key wraps in unsigned arithmetic. Clamped or colliding cells only cost comparisons.
  auto cell_of = [cell](double x) {
    return static_cast<std::int64_t>(std::clamp(std::floor(x / cell), -4503599627370496.0, 4503599627370496.0));
  };
  auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
    return (static_cast<std::uint64_t>(x) * 73856093u) ^ (static_cast<std::uint64_t>(y) * 19349663u) ^
           (static_cast<std::uint64_t>(z) * 83492791u);
  };
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> cells;
  std::vector<std::size_t> kept;
  kept.reserve(order.size());
  for (std::size_t i : order) {
    const Eigen::Vector3d& p = grasps[i].position;
    const std::int64_t cx = cell_of(p.x()), cy = cell_of(p.y()), cz = cell_of(p.z());
    bool duplicate = false;
    for (std::int64_t dx = -1; dx <= 1 && !duplicate; ++dx) {
      for (std::int64_t dy = -1; dy <= 1 && !duplicate; ++dy) {
        for (std::int64_t dz = -1; dz <= 1 && !duplicate; ++dz) {
          const auto it = cells.find(key(cx + dx, cy + dy, cz + dz));
          if (it == cells.end()) continue;
          duplicate = std::any_of(it->second.begin(), it->second.end(),
                                  [&](std::size_t k) { return AreDuplicates(grasps[k], grasps[i], tolerance); });
        }
      }
    }
    if (duplicate) continue;
    kept.push_back(i);
    cells[key(cx, cy, cz)].push_back(i);
  }
  return kept;
}

}  // namespace grasp
