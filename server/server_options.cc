#include "server/server_options.h"

#include <cmath>
#include <set>
#include <thread>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "grasp/cloud/table_band.h"
#include "grasp/gripper.h"
#include "grasp/pipeline.h"

namespace graspd::server {

absl::Status ServerOptions::Validate() const {
  const std::size_t colon = listen.rfind(':');
  int port = -1;
  if (colon == std::string::npos || colon == 0 || !absl::SimpleAtoi(listen.substr(colon + 1), &port) || port < 0 ||
      port > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat("listen must be HOST:PORT with PORT in [0, 65535], got '", listen, "'"));
  }
  if (worker_threads < 0 || worker_threads > 1024) {
    return absl::InvalidArgumentError(absl::StrCat("worker_threads must be in [0, 1024], got ", worker_threads));
  }
  if (validation_threads < 0 || validation_threads > 1024) {
    return absl::InvalidArgumentError(
        absl::StrCat("validation_threads must be in [0, 1024], got ", validation_threads));
  }
  if (gp_max_scored < 0) {
    return absl::InvalidArgumentError(absl::StrCat("gp_max_scored must be >= 0, got ", gp_max_scored));
  }
  if (queue_capacity < 0) {
    return absl::InvalidArgumentError(absl::StrCat("queue_capacity must be >= 0, got ", queue_capacity));
  }
  if (max_receive_message_bytes < (1 << 20) || max_receive_message_bytes > (std::int64_t{2} << 30) - 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "max_receive_message_bytes must be in [1 MiB, 2 GiB), got ", max_receive_message_bytes));
  }
  if (!std::isfinite(drain_timeout_s) || drain_timeout_s < 0) {
    return absl::InvalidArgumentError(absl::StrCat("drain_timeout_s must be finite and >= 0, got ", drain_timeout_s));
  }
  if (limits.max_points < 1 || limits.max_candidates < 1 || limits.max_grasps < 1) {
    return absl::InvalidArgumentError(absl::StrCat("limits must be >= 1, got max_points=", limits.max_points,
                                                   " max_candidates=", limits.max_candidates,
                                                   " max_grasps=", limits.max_grasps));
  }
  if (limits.max_sim_trials < 1 || limits.max_sim_mesh_triangles < 1 || limits.max_sim_cloud_points < 1) {
    return absl::InvalidArgumentError(absl::StrCat("limits must be >= 1, got max_sim_trials=", limits.max_sim_trials,
                                                   " max_sim_mesh_triangles=", limits.max_sim_mesh_triangles,
                                                   " max_sim_cloud_points=", limits.max_sim_cloud_points));
  }
  if (!serve_planner && !serve_sim) {
    return absl::InvalidArgumentError("serve_planner and serve_sim are both false: nothing to serve");
  }
  if (defaults.min_collision_free < 0 || defaults.max_synthesis_rounds < 1 || defaults.max_synthesis_rounds > 64) {
    return absl::InvalidArgumentError(absl::StrCat("defaults.min_collision_free must be >= 0 and max_synthesis_rounds in [1, 64], got ",
                                                   defaults.min_collision_free, " and ", defaults.max_synthesis_rounds));
  }
  if (defaults.safe_approach_within < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "defaults.safe_approach_within must be >= 0 (0 = the whole order), got ", defaults.safe_approach_within));
  }
  if (!std::isfinite(defaults.safe_approach_clearance_m) || defaults.safe_approach_clearance_m < 0 ||
      defaults.safe_approach_clearance_m > grasp::kApproachClearanceCapM) {
    return absl::InvalidArgumentError(absl::StrCat("defaults.safe_approach_clearance_m must be in [0, ",
                                                   grasp::kApproachClearanceCapM, "] m, got ",
                                                   defaults.safe_approach_clearance_m));
  }
  if (defaults.num_candidates < 1 || defaults.num_candidates > limits.max_candidates) {
    return absl::InvalidArgumentError(absl::StrCat("defaults.num_candidates must be in [1, limits.max_candidates=",
                                                   limits.max_candidates, "], got ", defaults.num_candidates));
  }
  if (defaults.max_grasps < 1 || defaults.max_grasps > limits.max_grasps) {
    return absl::InvalidArgumentError(absl::StrCat("defaults.max_grasps must be in [1, limits.max_grasps=",
                                                   limits.max_grasps, "], got ", defaults.max_grasps));
  }
  if (!std::isfinite(defaults.voxel_size_m) || defaults.voxel_size_m < 0 || defaults.voxel_size_m > 1.0) {
    return absl::InvalidArgumentError(
        absl::StrCat("defaults.voxel_size_m must be in [0, 1] m, got ", defaults.voxel_size_m));
  }
  if (absl::Status s = grasp::ValidatePlaneWeakQuantile(defaults.plane_weak_quantile, "defaults.plane_weak_quantile");
      !s.ok()) {
    return s;
  }
  std::set<std::string> names;
  for (const grasp::GripperSpec& g : grippers) {
    if (g.name.empty()) return absl::InvalidArgumentError("every gripper needs a non-empty name");
    if (!names.insert(g.name).second) {
      return absl::InvalidArgumentError(absl::StrCat("gripper name '", g.name, "' appears twice"));
    }
    if (absl::Status s = grasp::ValidateGripperSpec(g); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("gripper '", g.name, "': ", s.message()));
    }
  }
  if (names.count(default_gripper) == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("default_gripper '", default_gripper, "' is not among the configured grippers"));
  }
  if (log_format != "text" && log_format != "json") {
    return absl::InvalidArgumentError(absl::StrCat("log_format must be 'text' or 'json', got '", log_format, "'"));
  }
  static const std::set<std::string> kLevels = {"trace", "debug", "info", "warn", "warning", "error", "critical", "off"};
  if (kLevels.count(log_level) == 0) {
    return absl::InvalidArgumentError(absl::StrCat("log_level '", log_level, "' is not a spdlog level"));
  }
  return absl::OkStatus();
}

namespace {
int CoresIfZero(int threads) {
  if (threads > 0) return threads;
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}
}  // namespace

int ServerOptions::ResolvedWorkerThreads() const { return CoresIfZero(worker_threads); }

int ServerOptions::ResolvedValidationThreads() const { return CoresIfZero(validation_threads); }

}  // namespace graspd::server
