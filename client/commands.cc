#include "client/commands.h"

#include <chrono>
#include <fstream>
#include <sstream>

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "client/cloud_convert.h"
#include "client/command_util.h"
#include "client/printing.h"
#include "grasp/v1/grasp_planner.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace graspd::client {

std::shared_ptr<grpc::Channel> MakeChannel(const ClientOptions& options) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(static_cast<int>(options.max_message_bytes));
  args.SetMaxSendMessageSize(static_cast<int>(options.max_message_bytes));
  return grpc::CreateCustomChannel(options.target, grpc::InsecureChannelCredentials(), args);
}

std::string StatusCodeName(grpc::StatusCode code) {
  static const char* const kNames[] = {"OK", "CANCELLED", "UNKNOWN", "INVALID_ARGUMENT", "DEADLINE_EXCEEDED",
                                       "NOT_FOUND", "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED",
                                       "FAILED_PRECONDITION", "ABORTED", "OUT_OF_RANGE", "UNIMPLEMENTED",
                                       "INTERNAL", "UNAVAILABLE", "DATA_LOSS", "UNAUTHENTICATED"};
  const int i = static_cast<int>(code);
  return i >= 0 && i < 17 ? kNames[i] : absl::StrCat("CODE_", i);
}

int RunHealth(const ClientOptions& options, const std::string& service, std::ostream& out, std::ostream& err) {
  auto stub = grpc::health::v1::Health::NewStub(MakeChannel(options));
  grpc::ClientContext context;
  SetDeadline(options, &context);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status = stub->Check(&context, request, &response);
  if (!status.ok()) return RpcFailed("health", status, options, err);
  out << grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status()) << "\n";
  return response.status() == grpc::health::v1::HealthCheckResponse::SERVING ? kOk : kNotServing;
}

int RunTasks(const ClientOptions& options, bool json, bool names_only, std::ostream& out, std::ostream& err) {
  auto stub = grasp::v1::GraspPlanner::NewStub(MakeChannel(options));
  grpc::ClientContext context;
  SetDeadline(options, &context);
  grasp::v1::ListTasksResponse response;
  const grpc::Status status = stub->ListTasks(&context, grasp::v1::ListTasksRequest(), &response);
  if (!status.ok()) return RpcFailed("tasks", status, options, err);
  if (json) return PrintJson(response, out, err);
  if (names_only) {
    for (const grasp::v1::TaskInfo& t : response.tasks()) {
      if (t.status() == grasp::v1::SERVING) out << t.task() << "\n";
    }
    return kOk;
  }
  PrintTasksTable(response, out);
  return kOk;
}

int RunScore(const ClientOptions& options, const ScoreArgs& args, std::ostream& out, std::ostream& err) {
  std::optional<LoadedCloud> cloud = LoadCloud(args.cloud_path, args.frame_id, err);
  if (!cloud) return kLocalError;
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = std::move(cloud->proto);
  request.set_task(args.task);
  request.set_max_grasps(args.top);
  request.set_num_candidates(args.candidates);
  request.set_seed(args.seed);
  request.set_gripper(args.gripper);
  request.set_return_features(args.features);
  request.set_return_metrics(args.metrics);
  FillPreprocessing(args.remove_plane, args.voxel_m, request.mutable_preprocessing(), args.plane_as_table);
  if (const std::optional<grasp::v1::GraspOrder> order = GraspOrderFromName(args.order)) request.set_order(*order);
  request.set_keep_task_order(args.keep_order);
  request.set_explain_features(args.explain);
  request.mutable_validation()->set_top_k(args.validate);
  request.mutable_validation()->set_num_trials(args.validate_trials);
  request.mutable_validation()->set_cloud_model(CloudModelFromName(args.validate_model));

  auto stub = grasp::v1::GraspPlanner::NewStub(MakeChannel(options));
  grpc::ClientContext context;
  SetDeadline(options, &context);
  grasp::v1::ScoreGraspsResponse response;
  const grpc::Status status = stub->ScoreGrasps(&context, request, &response);
  if (!status.ok()) return RpcFailed("score", status, options, err);
  if (args.json) return PrintJson(response, out, err);
  PrintScoreTable(response, out);
  return kOk;
}

int RunEvaluate(const ClientOptions& options, const EvaluateArgs& args, std::ostream& out, std::ostream& err) {
  std::optional<grasp::v1::ScoreGraspsResponse> parsed = ReadGraspsFile(args.grasps_path, err);
  if (!parsed) return kLocalError;

  std::optional<LoadedCloud> cloud = LoadCloud(args.cloud_path, args.frame_id, err);
  if (!cloud) return kLocalError;
  grasp::v1::EvaluateGraspsRequest request;
  *request.mutable_cloud() = std::move(cloud->proto);
  *request.mutable_grasps() = parsed->grasps();
  for (grasp::v1::Grasp& g : *request.mutable_grasps()) g.clear_explanation();
  request.set_task(args.task);
  request.set_explain_features(args.explain);
  request.set_gripper(args.gripper);
  request.set_return_features(args.features);
  request.set_return_metrics(args.metrics);
  FillPreprocessing(args.remove_plane, args.voxel_m, request.mutable_preprocessing(), args.plane_as_table);

  auto stub = grasp::v1::GraspPlanner::NewStub(MakeChannel(options));
  grpc::ClientContext context;
  SetDeadline(options, &context);
  grasp::v1::EvaluateGraspsResponse response;
  const grpc::Status status = stub->EvaluateGrasps(&context, request, &response);
  if (!status.ok()) return RpcFailed("evaluate", status, options, err);
  if (args.json) return PrintJson(response, out, err);
  PrintEvaluateTable(response, out);
  return kOk;
}

}  // namespace graspd::client
