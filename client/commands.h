#pragma once
// graspctl's commands, callable from main.cc and from tests. Each writes its answer to `out`,
// problems to `err`, and returns the process exit code:
//   0 success; 1 the RPC failed (the status code and message are printed);
//   2 a local problem (unreadable file, bad JSON); 3 health check answered "not serving".

#include <cstdint>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

#include <grpcpp/channel.h>
#include <grpcpp/support/status_code_enum.h>

namespace graspd::client {

enum ExitCode { kOk = 0, kRpcFailed = 1, kLocalError = 2, kNotServing = 3 };

struct ClientOptions {
  std::string target = "127.0.0.1:50051";
  std::int64_t timeout_ms = 10'000;              ///< per-call deadline
  std::int64_t max_message_bytes = 128LL << 20;  ///< send and receive limit of the channel
};

std::shared_ptr<grpc::Channel> MakeChannel(const ClientOptions& options);

/// "INVALID_ARGUMENT" etc.
std::string StatusCodeName(grpc::StatusCode code);

/// grpc.health.v1 Check of `service` ("" = the server as a whole).
int RunHealth(const ClientOptions& options, const std::string& service, std::ostream& out, std::ostream& err);

/// ListTasks. `names_only`: one task name a line (for scripts).
int RunTasks(const ClientOptions& options, bool json, bool names_only, std::ostream& out, std::ostream& err);

struct ScoreArgs {
  std::string task;
  std::string cloud_path;
  std::string frame_id;          ///< empty = "cloud"
  std::string gripper;
  int top = 0;                   ///< max_grasps; 0 = server default
  int candidates = 0;            ///< num_candidates; 0 = server default
  std::uint64_t seed = 0;
  bool remove_plane = false;
  bool plane_as_table = false;   ///< the removed plane is the scene's table
  std::optional<double> voxel_m;
  bool features = false, metrics = false;
  bool json = false;
  std::string order;             ///< "", kde, p, combined (task-aware answers)
  bool keep_order = false;       ///< keep_task_order: no safe-approach re-sort of the task order
  int explain = 0;               ///< explain_features (needs a task)
  int validate = 0;              ///< validation.top_k: shake-test the best K on the cloud (0 = off)
  int validate_trials = 0;       ///< validation.num_trials (0 = server default 10)
  std::string validate_model;    ///< "", hull, pieces, spheres (validation.cloud_model)
};
int RunScore(const ClientOptions& options, const ScoreArgs& args, std::ostream& out, std::ostream& err);

struct EvaluateArgs {
  std::string task;
  std::string cloud_path;
  /// JSON file with grasps: {"grasps": [...]} (e.g. `graspctl score --json` output; other keys
  /// are ignored) or a bare array [...] of grasp.v1.Grasp in the proto3 JSON mapping.
  std::string grasps_path;
  std::string frame_id;
  std::string gripper;
  bool remove_plane = false;
  bool plane_as_table = false;   ///< the removed plane is the scene's table
  std::optional<double> voxel_m;
  bool features = false, metrics = false;
  bool json = false;
  int explain = 0;               ///< explain_features (needs a task)
};
int RunEvaluate(const ClientOptions& options, const EvaluateArgs& args, std::ostream& out, std::ostream& err);

}  // namespace graspd::client
