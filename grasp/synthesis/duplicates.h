#pragma once
// Near-identical candidates. Different sampled planes can build the same grasp: every levelled
// candidate of a slab parallel to the table (synthesizer.cc, "Levelling") whose axis window
// covers the same points has the same centre, frame and width, so a pen lying on a table gave
// five identical poses as its top-5 (bench/results/eval-full, pens o18-o20). Such copies carry
// no information for the robot and take places of the answer; PlanGrasps keeps the best-scored
// one of each group (PlanOptions::duplicates).

#include <cstddef>
#include <vector>

#include "grasp/types.h"

namespace grasp {

/// Two grasps are duplicates when all three hold:
///   |p_a - p_b| <= position_m;
///   the rotation between R_a and R_b, or between R_a and R_b diag(-1, -1, 1) (the same jaws with
///   closing and axis reversed: a parallel-jaw gripper is symmetric under a half turn about its
///   approach), is at most angle_rad: trace(R_a^T R_b) >= 1 + 2 cos(angle_rad);
///   |w_a - w_b| <= width_m.
/// Any of the three < 0 turns the check off (no two grasps are duplicates).
struct DuplicateTolerance {
  double position_m = 0.002;
  double angle_rad = 0.0872664625997164788;  ///< 5 degrees
  double width_m = 0.002;

  bool enabled() const { return position_m >= 0.0 && angle_rad >= 0.0 && width_m >= 0.0; }
};

/// The smaller of the two rotation angles above [rad], in [0, pi].
double SymmetricRotationAngle(const Grasp& a, const Grasp& b);

bool AreDuplicates(const Grasp& a, const Grasp& b, const DuplicateTolerance& tolerance);

/// Greedy suppression over `grasps` taken in the order `order` (best first): keeps an entry when it
/// is no duplicate of an entry kept before it. Returns the kept entries of `order`, in order.
/// Kept grasps are hashed on a position grid, so each entry is compared with the kept grasps
/// within one cell of it only (grasp/synthesis/duplicates.cc).
std::vector<std::size_t> KeepDistinct(const std::vector<Grasp>& grasps, const std::vector<std::size_t>& order,
                                      const DuplicateTolerance& tolerance);

}  // namespace grasp
