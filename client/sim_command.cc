#include "client/sim_command.h"

#include <cstring>
#include <iomanip>
#include <map>

#include <grpcpp/grpcpp.h>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "client/command_util.h"
#include "grasp/cloud/prepared_cloud.h"
#include "grasp/io/cloud_io.h"
#include "grasp/v1/grasp_planner.grpc.pb.h"
#include "grasp/v1/gripper_sim.grpc.pb.h"
#include "sim/objects/mesh_io.h"

namespace graspd::client {
namespace {

bool ObjectFromCloud(const SimArgs& args, grasp::v1::SimObject* object, std::ostream& err) {
  return SimObjectFromCloudFile(args.cloud_path, args.remove_plane, args.cloud_model, args.seed, object, err);
}

bool ObjectFromMesh(const SimArgs& args, grasp::v1::SimObject* object, std::ostream& err) {
  return SimObjectFromMeshFile(args.mesh_path, args.mesh_scale, /*file_density=*/args.density_kg_m3 <= 0, object, err);
}

// The top K grasps of ScoreGrasps on the sensor cloud.
int GraspsFromScore(const ClientOptions& options, const SimArgs& args, grasp::v1::ShakeTestRequest* request,
                    std::ostream& err) {
  std::optional<LoadedCloud> cloud = LoadCloud(args.cloud_path, "", err);
  if (!cloud) return kLocalError;
  grasp::v1::ScoreGraspsRequest score;
  *score.mutable_cloud() = std::move(cloud->proto);
  score.set_task(args.task);
  score.set_max_grasps(args.top);
  score.set_num_candidates(args.candidates);
  score.set_seed(args.seed);
  score.set_gripper(args.gripper);
  FillPreprocessing(args.remove_plane, std::nullopt, score.mutable_preprocessing());
  auto stub = grasp::v1::GraspPlanner::NewStub(MakeChannel(options));
  grpc::ClientContext context;
  SetDeadline(options, &context);
  grasp::v1::ScoreGraspsResponse response;
  const grpc::Status status = stub->ScoreGrasps(&context, score, &response);
  if (!status.ok()) return RpcFailed("sim (ScoreGrasps)", status, options, err);
  if (response.grasps_size() == 0) {
    err << "graspctl: ScoreGrasps returned no grasps: " << response.empty_reason() << "\n";
    return kRpcFailed;
  }
  *request->mutable_grasps() = response.grasps();
  return kOk;
}

void PrintSimTable(const grasp::v1::ShakeTestResponse& response, std::ostream& out) {
  out << "gripper: " << response.gripper().name() << "   object mass: " << std::fixed << std::setprecision(3)
      << response.object_mass_kg() << " kg   simulated in " << std::setprecision(0) << response.total_ms()
      << " ms\n";
  out << std::left << std::setw(8) << "grasp" << std::setw(10) << "success" << std::setw(8) << "held"
      << std::setw(14) << "drift_mm" << "outcomes\n";
  for (const grasp::v1::GraspShakeResult& r : response.results()) {
    std::map<std::string, int> outcomes;
    double drift = 0;
    for (const grasp::v1::ShakeTrial& t : r.trials()) {
      ++outcomes[absl::AsciiStrToLower(grasp::v1::TrialOutcome_Name(t.outcome()))];
      drift += t.final_drift_m();
    }
    std::string summary;
    for (const auto& [name, count] : outcomes) absl::StrAppend(&summary, summary.empty() ? "" : ", ", name, " ", count);
    out << std::left << std::setw(8) << r.grasp_id() << std::setw(10) << std::setprecision(2) << r.success_rate()
        << std::setw(8) << absl::StrCat(r.num_held(), "/", r.trials_size()) << std::setw(14) << std::setprecision(1)
        << (r.trials_size() ? 1000 * drift / r.trials_size() : 0.0) << summary << "\n";
  }
}

}  // namespace

// The object cloud: finite points, table plane removed on request, 3 mm voxels (the same
// preprocessing graspd applies before synthesis, so the simulated object is what was planned on).
bool SimObjectFromCloudFile(const std::string& path, bool remove_plane, const std::string& cloud_model,
                            std::uint64_t seed, grasp::v1::SimObject* object, std::ostream& err) {
  absl::StatusOr<grasp::PointCloud> cloud = grasp::ReadCloudFile(path);
  if (!cloud.ok()) {
    err << "graspctl: " << cloud.status().message() << "\n";
    return false;
  }
  grasp::PreprocessOptions options;
  options.remove_table_plane = remove_plane;
  options.seed = seed;
  absl::StatusOr<std::unique_ptr<grasp::PreparedCloud>> prepared = grasp::Preprocess(*cloud, options);
  if (!prepared.ok()) {
    err << "graspctl: " << path << ": " << prepared.status().message() << "\n";
    return false;
  }
  grasp::PointCloud points;
  points.points = (*prepared)->cloud.points;
  points.frame_id = "cloud";
  EncodePacked(points, object->mutable_cloud());
  object->set_cloud_model(CloudModelFromName(cloud_model));  // "" / unknown = the hull, SimObject's default
  return true;
}

bool SimObjectFromMeshFile(const std::string& path, double scale, bool file_density, grasp::v1::SimObject* object,
                           std::ostream& err) {
  sim::MeshReadOptions options;
  options.scale = scale;
  absl::StatusOr<sim::LabelledMesh> mesh = sim::ReadMeshFile(path, options);
  if (!mesh.ok()) {
    err << "graspctl: " << mesh.status().message() << "\n";
    return false;
  }
  std::string vertices(12 * mesh->mesh.vertices.size(), '\0'), triangles(12 * mesh->mesh.triangles.size(), '\0');
  for (std::size_t i = 0; i < mesh->mesh.vertices.size(); ++i) {
    const Eigen::Vector3f v = mesh->mesh.vertices[i].cast<float>();
    std::memcpy(&vertices[12 * i], v.data(), 12);
  }
  for (std::size_t i = 0; i < mesh->mesh.triangles.size(); ++i) {
    std::memcpy(&triangles[12 * i], mesh->mesh.triangles[i].data(), 12);
  }
  object->mutable_mesh()->set_vertices(std::move(vertices));
  object->mutable_mesh()->set_triangles(std::move(triangles));
  if (file_density) object->set_density_kg_m3(mesh->density_kg_m3);
  return true;
}

bool ParseGraspSpec(const std::string& text, std::uint32_t id, grasp::v1::Grasp* out, std::string* error) {
  const std::vector<std::string> parts = absl::StrSplit(text, ',');
  if (parts.size() != 8) {
    *error = absl::StrCat("--grasp '", text, "' has ", parts.size(), " fields; want x,y,z,qx,qy,qz,qw,width");
    return false;
  }
  static const char* const kNames[] = {"x", "y", "z", "qx", "qy", "qz", "qw", "width"};
  double v[8];
  for (int i = 0; i < 8; ++i) {
    if (!absl::SimpleAtod(parts[i], &v[i])) {
      *error = absl::StrCat("--grasp '", text, "': ", kNames[i], " = '", parts[i], "' is not a number");
      return false;
    }
  }
  out->set_id(id);
  out->mutable_position()->set_x(v[0]);
  out->mutable_position()->set_y(v[1]);
  out->mutable_position()->set_z(v[2]);
  out->mutable_orientation()->set_x(v[3]);
  out->mutable_orientation()->set_y(v[4]);
  out->mutable_orientation()->set_z(v[5]);
  out->mutable_orientation()->set_w(v[6]);
  out->set_width_m(v[7]);
  return true;
}

int RunSim(const ClientOptions& options, const SimArgs& args, std::ostream& out, std::ostream& err) {
  const int sources = (!args.grasps.empty()) + (!args.grasps_path.empty()) + (args.from_score ? 1 : 0);
  if (sources != 1) {
    err << "graspctl sim: give exactly one of --grasp, --grasps FILE, --from-score\n";
    return kLocalError;
  }
  if (args.mesh_path.empty() && args.cloud_path.empty()) {
    err << "graspctl sim: give the object as --mesh FILE or --cloud FILE\n";
    return kLocalError;
  }
  if (args.from_score && args.cloud_path.empty()) {
    err << "graspctl sim: --from-score needs --cloud (the sensor cloud ScoreGrasps plans on)\n";
    return kLocalError;
  }
  grasp::v1::ShakeTestRequest request;
  request.set_num_trials(args.trials);
  request.set_seed(args.seed);
  request.set_gripper(args.gripper);
  if (args.density_kg_m3 > 0) request.mutable_object()->set_density_kg_m3(args.density_kg_m3);
  if (args.contact_model == "point") request.mutable_protocol()->set_contact_model(grasp::v1::CONTACT_MODEL_POINT_PATCH);
  if (args.contact_model == "pad") request.mutable_protocol()->set_contact_model(grasp::v1::CONTACT_MODEL_PAD);
  const bool object_ok = args.mesh_path.empty() ? ObjectFromCloud(args, request.mutable_object(), err)
                                                : ObjectFromMesh(args, request.mutable_object(), err);
  if (!object_ok) return kLocalError;

  if (args.from_score) {
    if (int code = GraspsFromScore(options, args, &request, err); code != kOk) return code;
  } else if (!args.grasps_path.empty()) {
    std::optional<grasp::v1::ScoreGraspsResponse> parsed = ReadGraspsFile(args.grasps_path, err);
    if (!parsed) return kLocalError;
    *request.mutable_grasps() = parsed->grasps();
  } else {
    for (std::size_t i = 0; i < args.grasps.size(); ++i) {
      std::string error;
      if (!ParseGraspSpec(args.grasps[i], static_cast<std::uint32_t>(i), request.add_grasps(), &error)) {
        err << "graspctl sim: " << error << "\n";
        return kLocalError;
      }
    }
  }

  auto stub = grasp::v1::GripperSim::NewStub(MakeChannel(options));
  grpc::ClientContext context;
  SetDeadline(options, &context);
  grasp::v1::ShakeTestResponse response;
  const grpc::Status status = stub->ShakeTest(&context, request, &response);
  if (!status.ok()) return RpcFailed("sim", status, options, err);
  if (args.json) return PrintJson(response, out, err);
  PrintSimTable(response, out);
  return kOk;
}

}  // namespace graspd::client
