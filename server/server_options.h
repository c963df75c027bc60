#pragma once
// Everything graspd is configured with: listen address, threads, limits, request defaults,
// grippers, logging. Built from flags + an optional JSON config file (server_config.h);
// GraspServer takes it by value. Copyable value; Validate() names the offending field.

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "grasp/cloud/prepared_cloud.h"
#include "grasp/types.h"

namespace graspd::server {

/// Caps on what one request may ask for. Exceeding one → RESOURCE_EXHAUSTED with both values.
struct RequestLimits {
  std::int64_t max_points = 2'000'000;   ///< points in a request cloud
  std::int32_t max_candidates = 5'000;   ///< ScoreGrasps num_candidates; EvaluateGrasps grasps
  std::int32_t max_grasps = 1'000;       ///< ScoreGrasps max_grasps
  std::int32_t max_sim_trials = 500;     ///< ShakeTest grasps x trials (~70 ms of one core each)
  std::int64_t max_sim_mesh_triangles = 200'000;  ///< ShakeTest mesh size
  std::int64_t max_sim_cloud_points = 200'000;    ///< ShakeTest cloud object size
};

/// Values used when a request leaves a field at 0 / unset.
struct RequestDefaults {
  std::int32_t num_candidates = 500;
  std::int32_t max_grasps = 10;
  double voxel_size_m = 0.003;
  /// PreprocessingOptions.plane_weak_quantile when a request leaves it unset: 0 = the fixed
  /// table band, q in (0, 0.5) = the hysteresis band (grasp/cloud/table_band.h; the shipped
  /// models were trained with the default).
  double plane_weak_quantile = grasp::kDefaultPlaneWeakQuantile;
  /// A cloud on which fewer than min_collision_free candidates survive the collision check gets
  /// further rounds of num_candidates (grasp::PlanOptions), up to max_synthesis_rounds in all
  /// and never more than RequestLimits::max_candidates planes. 0 / 1 = one round.
  std::int32_t min_collision_free = 20;
  std::int32_t max_synthesis_rounds = 4;
  /// safe_approach_first: a task model's order is re-sorted so that grasps with the safer
  /// approach come first, each group in the model's order, among its first
  /// `safe_approach_within` accepted grasps (0 = the whole order; 5 measured best: re-sorting
  /// the whole order reaches grasps the task model ranks far down). A grasp's approach scores a
  /// point for passing only through space the sensor saw (safe_approach_unoccluded:
  /// grasp::PlannedGrasp::occluded_fraction == 0) and one for leaving at least
  /// safe_approach_clearance_m of room to the opened hand (PlannedGrasp::approach_clearance_m;
  /// 0 = not scored). Both predict the collisions on the approach that the rejection rules let
  /// through (bench/README "Safe approaches first"). Task-agnostic answers keep the geometric order.
  bool safe_approach_first = true;
  std::int32_t safe_approach_within = 5;
  bool safe_approach_unoccluded = true;
  double safe_approach_clearance_m = 0.01;
};

struct ServerOptions {
  std::string listen = "127.0.0.1:50051";     ///< HOST:PORT; port 0 picks a free port
  std::string models_dir = "models/zoo";
  /// Task models: > 0 = the GP scores at most this many accepted grasps per request, the best
  /// by KDE rank, so only their hull metrics are computed (DESIGN.md's "top N" budget: ~0.4 ms
  /// a grasp); the rest carry no p_success and rank after them. 0 = every accepted grasp.
  int gp_max_scored = 0;
  int worker_threads = 0;                     ///< 0 = std::thread::hardware_concurrency()
  /// Threads one ScoreGrasps validation (ScoreGraspsRequest.validation) spreads its shake
  /// trials over, the worker's own included; 0 = one per core. The answer does not depend on it.
  int validation_threads = 0;
  int queue_capacity = 64;                    ///< requests waiting for a worker, beyond that RESOURCE_EXHAUSTED
  std::int64_t max_receive_message_bytes = 128LL << 20;  ///< 128 MiB: a 1M-point cloud with normals and rgb fits
  double drain_timeout_s = 10.0;              ///< Shutdown waits this long for in-flight requests
  bool enable_reflection = true;
  bool serve_planner = true;                  ///< grasp.v1.GraspPlanner (graspd); off in gripper-simd
  bool serve_sim = true;                      ///< grasp.v1.GripperSim
  RequestLimits limits;
  RequestDefaults defaults;
  /// Gripper registry; the first one named `default_gripper` is used for an empty request
  /// field. Always contains at least grasp::GripperSpec{} ("parallel_jaw_85").
  std::vector<grasp::GripperSpec> grippers = {grasp::GripperSpec{}};
  std::string default_gripper = "parallel_jaw_85";
  std::string log_format = "text";            ///< "text" or "json"
  std::string log_level = "info";             ///< spdlog level name: trace, debug, info, warn, error, off

  /// Checks ranges and consistency (unique gripper names, default gripper present, valid specs).
  absl::Status Validate() const;
  /// worker_threads with 0 resolved to the machine's core count (at least 1).
  int ResolvedWorkerThreads() const;
  /// validation_threads with 0 resolved the same way.
  int ResolvedValidationThreads() const;
};

}  // namespace graspd::server
