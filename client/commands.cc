#include "client/commands.h"

#include <chrono>
#include <fstream>
#include <sstream>

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "client/cloud_convert.h"
#include "client/printing.h"
#include "grasp/v1/grasp_planner.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace graspd::client {
namespace {

void SetDeadline(const ClientOptions& options, grpc::ClientContext* context) {
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(options.timeout_ms));
}

int RpcFailed(const char* what, const grpc::Status& status, const ClientOptions& options, std::ostream& err) {
  err << "graspctl " << what << " failed: " << StatusCodeName(status.error_code()) << ": "
      << status.error_message() << " (target " << options.target << ")\n";
  return kRpcFailed;
}

template <typename Message>
int PrintJson(const Message& message, std::ostream& out, std::ostream& err) {
  absl::StatusOr<std::string> json = ToJson(message);
  if (!json.ok()) {
    err << "graspctl: " << json.status().message() << "\n";
    return kLocalError;
  }
  out << *json;
  if (json->empty() || json->back() != '\n') out << "\n";
  return kOk;
}

void FillPreprocessing(bool remove_plane, const std::optional<double>& voxel_m,
                       grasp::v1::PreprocessingOptions* out) {
  out->set_remove_table_plane(remove_plane);
  if (voxel_m) out->set_voxel_size_m(*voxel_m);
}

std::optional<LoadedCloud> LoadCloud(const std::string& path, const std::string& frame_id, std::ostream& err) {
  absl::StatusOr<LoadedCloud> cloud = LoadCloudFile(path, frame_id);
  if (!cloud.ok()) {
    err << "graspctl: " << cloud.status().message() << "\n";
    return std::nullopt;
  }
  if (cloud->non_finite_dropped > 0) {
    err << "graspctl: dropped " << cloud->non_finite_dropped << " non-finite points of " << path << "\n";
  }
  return *std::move(cloud);
}

}  // namespace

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
  FillPreprocessing(args.remove_plane, args.voxel_m, request.mutable_preprocessing());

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
  std::ifstream in(args.grasps_path);
  if (!in) {
    err << "graspctl: cannot read grasps file '" << args.grasps_path << "'\n";
    return kLocalError;
  }
  std::stringstream text;
  text << in.rdbuf();
  std::string json(absl::StripAsciiWhitespace(text.str()));
  if (!json.empty() && json.front() == '[') json = absl::StrCat("{\"grasps\": ", json, "}");
  // ScoreGraspsResponse holds `repeated Grasp grasps`, so score --json output reads as is.
  grasp::v1::ScoreGraspsResponse parsed;
  google::protobuf::util::JsonParseOptions parse_options;
  parse_options.ignore_unknown_fields = true;
  const auto parse_status = google::protobuf::util::JsonStringToMessage(json, &parsed, parse_options);
  if (!parse_status.ok()) {
    err << "graspctl: " << args.grasps_path << " is not a grasp list: " << parse_status.ToString() << "\n";
    return kLocalError;
  }
  if (parsed.grasps_size() == 0) {
    err << "graspctl: " << args.grasps_path << " holds no grasps\n";
    return kLocalError;
  }

  std::optional<LoadedCloud> cloud = LoadCloud(args.cloud_path, args.frame_id, err);
  if (!cloud) return kLocalError;
  grasp::v1::EvaluateGraspsRequest request;
  *request.mutable_cloud() = std::move(cloud->proto);
  *request.mutable_grasps() = parsed.grasps();
  request.set_task(args.task);
  request.set_gripper(args.gripper);
  request.set_return_features(args.features);
  request.set_return_metrics(args.metrics);
  FillPreprocessing(args.remove_plane, args.voxel_m, request.mutable_preprocessing());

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
