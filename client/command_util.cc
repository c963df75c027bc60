#include "client/command_util.h"

#include <chrono>
#include <fstream>
#include <sstream>

#include <google/protobuf/util/json_util.h>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"

#include "client/printing.h"

namespace graspd::client {

void SetDeadline(const ClientOptions& options, grpc::ClientContext* context) {
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(options.timeout_ms));
}

int RpcFailed(const char* what, const grpc::Status& status, const ClientOptions& options, std::ostream& err) {
  err << "graspctl " << what << " failed: " << StatusCodeName(status.error_code()) << ": "
      << status.error_message() << " (target " << options.target << ")\n";
  return kRpcFailed;
}

int PrintJson(const google::protobuf::Message& message, std::ostream& out, std::ostream& err) {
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
                       grasp::v1::PreprocessingOptions* out, bool plane_as_table) {
  out->set_remove_table_plane(remove_plane);
  out->set_use_removed_plane_as_table(plane_as_table);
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


std::optional<grasp::v1::ScoreGraspsResponse> ReadGraspsFile(const std::string& path, std::ostream& err) {
  std::ifstream in(path);
  if (!in) {
    err << "graspctl: cannot read grasps file '" << path << "'\n";
    return std::nullopt;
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
    err << "graspctl: " << path << " is not a grasp list: " << parse_status.ToString() << "\n";
    return std::nullopt;
  }
  if (parsed.grasps_size() == 0) {
    err << "graspctl: " << path << " holds no grasps\n";
    return std::nullopt;
  }
  return parsed;
}

grasp::v1::CloudModel CloudModelFromName(const std::string& name) {
  if (name == "hull") return grasp::v1::CONVEX_HULL;
  if (name == "pieces") return grasp::v1::CONVEX_PIECES;
  if (name == "spheres") return grasp::v1::VOXEL_SPHERES;
  return grasp::v1::CLOUD_MODEL_UNSPECIFIED;
}

std::optional<grasp::v1::GraspOrder> GraspOrderFromName(const std::string& name) {
  if (name.empty()) return grasp::v1::GRASP_ORDER_DEFAULT;
  if (name == "kde") return grasp::v1::GRASP_ORDER_KDE;
  if (name == "p") return grasp::v1::GRASP_ORDER_P_SUCCESS;
  if (name == "combined") return grasp::v1::GRASP_ORDER_COMBINED;
  if (name == "rank") return grasp::v1::GRASP_ORDER_SUCCESS_RANK;
  if (name == "combined-rank") return grasp::v1::GRASP_ORDER_COMBINED_RANK;
  return std::nullopt;
}

}  // namespace graspd::client
