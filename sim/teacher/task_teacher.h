#pragma once
// TaskTeacher: a rule-based stand-in for the papers' human demonstrators. It labels a grasp on a
// labelled mesh as a positive or negative example of a task, the way the demonstrators of
// task-constrained-grasping-lmnn-kde §3.1 placed "positive and negative grasp examples for four
// different tasks: lift up, pouring, handle, and corks" (Fig. 1b, Fig. 5: "we have defined the
// handle grasps as not good for pouring"), plus tool use (DESIGN.md "Training data").
//
// What the gripper holds and covers is read from labelled surface samples (SampleLabelledSurface,
// spacing `sample_spacing_m`) and, for open containers, samples of the opening disc
// (LabelledMesh::openings, labelled kOpening, not solid) that fall inside the gripper boxes of
// grasp/gripper.h (MakeGripperBoxes):
//   grasped(l) = samples of part l inside the closing region;
//   covered(l) = samples of part l inside the closing region or either finger.
// Common preconditions (any task): the closing region holds >= min_grasped_samples solid samples
// ("closes on air" otherwise); with reject_collisions, no solid sample lies inside a finger or the
// palm shrunk by collision_tolerance_m ("penetrates").
//
// | task      | applies to                            | positive iff                                          |
// |-----------|---------------------------------------|-------------------------------------------------------|
// | pouring   | mug, glass, bottle (and any mesh with | covered(opening) = covered(cap) = covered(handle) = 0: |
// |           | kOpening triangles)                   | the hand leaves the opening (a bottle pours through    |
// |           |                                       | its cap) and the handle free                           |
// | handover  | every object                          | covered(handle) = 0 (the receiver takes the handle)    |
// | tool_use  | meshes with kHandle and a functional  | grasped(handle) > 0 and covered(blade, head, shaft,    |
// |           | part (blade, head, shaft or tip)      | tip) = 0: on the handle, away from the working end     |
// | lift_up   | every object                          | dist(c, closing region) <= lift_up_max_distance_ratio  |
// |           |                                       | * L_max: the centre of mass c lies between the pads or |
// |           |                                       | close to them (L_max = largest side of the mesh's      |
// |           |                                       | bounding box; 0.2 => 2 cm on a 10 cm mug)              |
// | cap       | meshes with kCap (bottle, pen)        | grasped(cap) >= cap_min_fraction * grasped(all): the   |
// |           |                                       | closing region is mostly on the cap ("corks")          |
// lift_up deviates from "closing-region centre near the centre of mass" on purpose: a side grasp
// on a 7 cm mug holds its closing-region centre ~2 cm in front of the axis (the palm must clear
// the wall), so the centre distance punishes every correct body grasp; the distance from c to the
// closing-region box does not (TeacherLabel::com_distance_m still reports |p_G - c|).
// A task that does not apply returns applicable = false, positive = false (a data generator
// skips it). The teacher ignores the table and other obstacles (the collision stage filters those).
//
// Frames: the mesh lives in O; a grasp may be given in any frame C with X_CO (the pose of O in C):
// the teacher uses X_OG = X_CO^-1 X_CG. Copyable value; const methods are thread-safe.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "grasp/types.h"
#include "sim/objects/labelled_mesh.h"

namespace graspd::sim {

enum class Task : std::uint8_t { kPouring, kHandover, kToolUse, kLiftUp, kCap };
inline constexpr int kNumTasks = 5;

/// "pouring", "handover", "tool_use", "lift_up", "cap".
std::string_view TaskName(Task task);
/// Accepts TaskName, '-' for '_', any case, and the papers' synonyms "handle" (tool_use) and
/// "cork"/"corks" (cap). INVALID_ARGUMENT naming the input otherwise.
absl::StatusOr<Task> ParseTask(std::string_view name);
const std::vector<Task>& AllTasks();

struct TeacherOptions {
  double sample_spacing_m = 0.002;      ///< surface samples: one per spacing^2 of area
  std::size_t min_samples_per_part = 200;
  std::size_t max_samples = 200000;
  std::uint64_t seed = 0;               ///< surface sampling seed
  int min_grasped_samples = 5;          ///< fewer solid samples in the closing region: "closes on air"
  bool reject_collisions = true;
  double collision_tolerance_m = 0.002;  ///< fingers/palm shrunk by this before the penetration test
  double lift_up_max_distance_ratio = 0.2;
  double cap_min_fraction = 0.5;
  absl::Status Validate() const;
};

struct TeacherLabel {
  Task task = Task::kLiftUp;
  bool applicable = false;
  bool positive = false;
  std::string reason;  ///< one line: why (the rule that decided, with the counts or distance)
  std::array<int, kNumPartLabels> grasped{};  ///< samples per part in the closing region
  std::array<int, kNumPartLabels> covered{};  ///< samples per part in the closing region or fingers
  int penetrating = 0;                        ///< solid samples inside the shrunk fingers/palm
  double com_distance_m = 0.0;                ///< |p_G - c| in O
  double com_region_distance_m = 0.0;         ///< distance from c to the closing-region box (lift_up rule)
};

class TaskTeacher {
 public:
  /// INVALID_ARGUMENT for an invalid mesh or options.
  static absl::StatusOr<TaskTeacher> Create(LabelledMesh mesh_O, const TeacherOptions& options = {});

  /// Label of `grasp_C` (in C, with X_CO the pose of the mesh frame in C) for `task`.
  /// INVALID_ARGUMENT for an invalid grasp or gripper spec (ValidateGrasp / ValidateGripperSpec).
  absl::StatusOr<TeacherLabel> Label(const grasp::Grasp& grasp_C, const grasp::GripperSpec& spec, Task task,
                                     const Eigen::Isometry3d& X_CO = Eigen::Isometry3d::Identity()) const;

  /// Every task at once (one box test per sample).
  absl::StatusOr<std::array<TeacherLabel, kNumTasks>> LabelAll(
      const grasp::Grasp& grasp_C, const grasp::GripperSpec& spec,
      const Eigen::Isometry3d& X_CO = Eigen::Isometry3d::Identity()) const;

  bool Applies(Task task) const;
  const LabelledMesh& mesh() const { return mesh_; }
  const Eigen::Vector3d& center_of_mass_O() const { return com_O_; }
  double max_extent_m() const { return max_extent_m_; }
  std::size_t num_samples() const { return solid_.size() + opening_disc_.size(); }

 private:
  TaskTeacher() = default;
  struct Counts;
  Counts Count(const grasp::Grasp& grasp_O, const grasp::GripperSpec& spec) const;
  TeacherLabel Decide(Task task, const Counts& counts) const;

  LabelledMesh mesh_;
  TeacherOptions options_;
  std::vector<LabelledSample> solid_;             ///< surface samples
  std::vector<Eigen::Vector3d> opening_disc_;     ///< samples of the opening discs (kOpening)
  Eigen::Vector3d com_O_ = Eigen::Vector3d::Zero();
  double max_extent_m_ = 0.0;
};

}  // namespace graspd::sim
