#pragma once
// Gripper geometry from a GripperSpec and a Grasp: the boxes every stage (collision, features,
// metrics, simulation, tests) agrees on. See GripperSpec for the layout.

#include <array>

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

/// The space the palm and each finger sweep through on the way to `grasp` (GripperSim's
/// protocol, sim/shake_options.h): the hand starts spec.pre_grasp_distance_m behind the grasp
/// along -approach, opened to o = min(width + 2 open_clearance_m, max_width), moves straight to
/// the grasp pose, then the fingers close from o towards `width`. In the grasp frame G:
///   finger (per side): |x| in [width/2, o/2 + t],   z in [-L/2 - d, L/2]
///   palm:              the palm box extended by d along -z
/// (t finger thickness, L finger length, d pre-grasp distance). Contains the boxes of
/// MakeGripperBoxes; closing_region is the same.
GripperBoxes MakeSweptGripperBoxes(const Grasp& grasp, const GripperSpec& spec, double open_clearance_m);

/// The approach alone of MakeSweptGripperBoxes, without the fingers' closing sweep: the opened
/// fingers travelling from the pre-grasp pose to the grasp, and the palm with them. In G:
///   finger (per side): |x| in [o/2, o/2 + t],       z in [-L/2 - d, L/2]
///   palm:              as in MakeSweptGripperBoxes
/// Their distance to the object is the room the approach leaves for positioning error.
GripperBoxes MakeApproachBoxes(const Grasp& grasp, const GripperSpec& spec, double open_clearance_m);

/// The 8 corners of `box` in C (bit k of the index: + or - half size along axis k).
std::array<Eigen::Vector3d, 8> BoxCorners(const OrientedBox& box);

/// The lowest signed distance to `plane` over the corners of the palm and both fingers (the
/// closing region is not solid): below 0 the gripper reaches through the plane.
double LowestCornerDistance(const GripperBoxes& boxes, const Plane& plane);

/// True if p_C lies inside `box` (closed box, with `margin` added on every side).
bool BoxContains(const OrientedBox& box, const Eigen::Vector3d& p_C, double margin = 0.0);

/// Checks that every dimension is finite, positive where it must be, and ordered
/// (min_width <= max_width). The message names the offending field and value.
absl::Status ValidateGripperSpec(const GripperSpec& spec);

/// Checks a grasp: finite position, R_CG orthonormal and right-handed within `tol`, finite
/// non-negative width. The message names the offending value.
absl::Status ValidateGrasp(const Grasp& grasp, double tol = 1e-6);

}  // namespace grasp
