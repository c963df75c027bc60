#pragma once
// Helpers shared by graspctl's commands (commands.cc, sim_command.cc).

#include <optional>
#include <ostream>
#include <string>

#include <google/protobuf/message.h>
#include <grpcpp/grpcpp.h>

#include "client/cloud_convert.h"
#include "client/commands.h"
#include "grasp/v1/grasp_planner.pb.h"

namespace graspd::client {

/// Sets the call deadline to now + options.timeout_ms.
void SetDeadline(const ClientOptions& options, grpc::ClientContext* context);
/// Prints "graspctl WHAT failed: CODE: message (target ...)" and returns kRpcFailed.
int RpcFailed(const char* what, const grpc::Status& status, const ClientOptions& options, std::ostream& err);
/// Prints `message` in the proto3 JSON mapping; kOk or kLocalError.
int PrintJson(const google::protobuf::Message& message, std::ostream& out, std::ostream& err);
/// `plane_as_table`: the removed plane is the scene's table (PreprocessingOptions.use_removed_plane_as_table).
void FillPreprocessing(bool remove_plane, const std::optional<double>& voxel_m, grasp::v1::PreprocessingOptions* out,
                       bool plane_as_table = false);
/// "hull", "pieces", "spheres" as a grasp.v1.CloudModel; anything else (e.g. "") is
/// CLOUD_MODEL_UNSPECIFIED, the server's default for the field it is set on.
grasp::v1::CloudModel CloudModelFromName(const std::string& name);

/// A task-aware order's command-line name as a grasp.v1.GraspOrder: kde, p, combined, rank,
/// combined-rank; "" is GRASP_ORDER_DEFAULT; anything else nullopt.
std::optional<grasp::v1::GraspOrder> GraspOrderFromName(const std::string& name);

/// Reads a cloud file (reporting dropped non-finite points on `err`); nullopt after printing why.
std::optional<LoadedCloud> LoadCloud(const std::string& path, const std::string& frame_id, std::ostream& err);
/// Reads grasps from JSON: {"grasps": [...]} (e.g. `graspctl score --json` output; other keys
/// are ignored) or a bare array [...] of grasp.v1.Grasp; nullopt after printing why.
std::optional<grasp::v1::ScoreGraspsResponse> ReadGraspsFile(const std::string& path, std::ostream& err);

}  // namespace graspd::client
