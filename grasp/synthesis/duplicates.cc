#include "grasp/synthesis/duplicates.h"

#include <algorithm>
#include <cmath>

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
  std::vector<std::size_t> kept;
  kept.reserve(order.size());
  for (std::size_t i : order) {
    const bool duplicate = std::any_of(kept.begin(), kept.end(),
                                       [&](std::size_t k) { return AreDuplicates(grasps[k], grasps[i], tolerance); });
    if (!duplicate) kept.push_back(i);
  }
  return kept;
}

}  // namespace grasp
