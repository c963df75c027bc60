#pragma once
// JSON config file → ServerOptions. Keys mirror ServerOptions (see deploy/example-config.json):
//   listen, models_dir, worker_threads, validation_threads, queue_capacity, max_receive_message_bytes,
//   drain_timeout_s, enable_reflection, default_gripper,
//   limits {max_points, max_candidates, max_grasps},
//   defaults {num_candidates, max_grasps, voxel_size_m},
//   log {format, level},
//   grippers [{name, max_width_m, min_width_m, finger_width_m, finger_length_m,
//              finger_thickness_m, palm_depth_m, pre_grasp_distance_m, max_grip_force_n}].
// A gripper entry starts from grasp::GripperSpec's defaults and replaces a built-in gripper of
// the same name. Unknown keys and wrong types are errors (INVALID_ARGUMENT naming the key), so a
// typo does not silently fall back to a default.

#include <string>

#include "absl/status/status.h"
#include "server/server_options.h"

namespace graspd::server {

/// Applies the JSON text `json` on top of `*options`. `source` names it in error messages.
absl::Status ApplyConfigJson(const std::string& json, const std::string& source, ServerOptions* options);

/// Reads `path` and applies it (NOT_FOUND if it cannot be read).
absl::Status ApplyConfigFile(const std::string& path, ServerOptions* options);

}  // namespace graspd::server
