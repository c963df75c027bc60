#pragma once
// Gripper geometry from a GripperSpec and a Grasp: the boxes every stage (collision, features,
// metrics, simulation, tests) agrees on. See GripperSpec for the layout.

#include "absl/status/status.h"
#include "grasp/types.h"

namespace grasp {

/// The four boxes of a parallel-jaw gripper at a grasp, in C.
struct GripperBoxes {
  OrientedBox closing_region;  ///< between the pads: width x finger_width x finger_length
  OrientedBox left_finger;     ///< at -closing
  OrientedBox right_finger;    ///< at +closing
  OrientedBox palm;            ///< behind the fingers along -approach
};

/// Boxes of `spec` opened to `grasp.width_m` at pose X_CG. @pre ValidateGripperSpec(spec).ok().
GripperBoxes MakeGripperBoxes(const Grasp& grasp, const GripperSpec& spec);

/// True if p_C lies inside `box` (closed box, with `margin` added on every side).
bool BoxContains(const OrientedBox& box, const Eigen::Vector3d& p_C, double margin = 0.0);

/// Checks that every dimension is finite, positive where it must be, and ordered
/// (min_width <= max_width). The message names the offending field and value.
absl::Status ValidateGripperSpec(const GripperSpec& spec);

/// Checks a grasp: finite position, R_CG orthonormal and right-handed within `tol`, finite
/// non-negative width. The message names the offending value.
absl::Status ValidateGrasp(const Grasp& grasp, double tol = 1e-6);

}  // namespace grasp
