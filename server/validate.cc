#include "server/validate.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "grasp/cloud/table_band.h"
#include "grasp/gripper.h"
#include "server/convert.h"

namespace graspd::server {
namespace {

using grasp::v1::PointField;

// ---------- clouds ----------

int DatatypeSize(int datatype) {
  switch (datatype) {
    case PointField::INT8: case PointField::UINT8: return 1;
    case PointField::INT16: case PointField::UINT16: return 2;
    case PointField::INT32: case PointField::UINT32: case PointField::FLOAT32: return 4;
    case PointField::FLOAT64: return 8;
    default: return 0;
  }
}

std::string DatatypeName(int datatype) {
  if (PointField::Datatype_IsValid(datatype)) return PointField::Datatype_Name(datatype);
  return absl::StrCat(datatype);
}

absl::StatusOr<CloudLayout> CheckPacked(const grasp::v1::PackedPoints& packed, std::int64_t max_points) {
  CloudLayout layout;
  layout.kind = CloudLayout::Kind::kPacked;
  const std::size_t n_bytes = packed.xyz().size();
  if (n_bytes == 0) {
    return absl::InvalidArgumentError("cloud is empty: cloud.packed.xyz has 0 bytes");
  }
  if (n_bytes % 12 != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cloud.packed.xyz has ", n_bytes, " bytes, not a multiple of 12 (3 float32 per point); ",
        n_bytes / 4.0, " floats is not a multiple of 3"));
  }
  layout.num_points = static_cast<std::int64_t>(n_bytes / 12);
  if (layout.num_points > max_points) {
    return absl::ResourceExhaustedError(absl::StrCat("cloud has ", layout.num_points,
                                                     " points, more than the server's max_points ", max_points));
  }
  if (!packed.normals().empty()) {
    if (packed.normals().size() != n_bytes) {
      return absl::InvalidArgumentError(absl::StrCat(
          "cloud.packed.normals has ", packed.normals().size(), " bytes, expected 12 x ", layout.num_points,
          " points = ", n_bytes, " (same count as xyz)"));
    }
    layout.has_normals = true;
  }
  if (!packed.rgb().empty()) {
    const std::size_t expected = 3 * static_cast<std::size_t>(layout.num_points);
    if (packed.rgb().size() != expected) {
      return absl::InvalidArgumentError(absl::StrCat("cloud.packed.rgb has ", packed.rgb().size(),
                                                     " bytes, expected 3 x ", layout.num_points,
                                                     " points = ", expected));
    }
    layout.has_rgb = true;
  }
  return layout;
}

absl::StatusOr<CloudLayout> CheckCloud2(const grasp::v1::PointCloud2& c, std::int64_t max_points) {
  CloudLayout layout;
  layout.kind = CloudLayout::Kind::kCloud2;
  if (c.is_bigendian()) {
    return absl::InvalidArgumentError(
        "cloud.cloud2.is_bigendian is true: only little-endian PointCloud2 data is supported");
  }
  const std::uint64_t n = std::uint64_t{c.width()} * c.height();
  if (n == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("cloud is empty: cloud.cloud2 has width ", c.width(), " x height ", c.height(), " = 0 points"));
  }
  if (c.point_step() == 0) return absl::InvalidArgumentError("cloud.cloud2.point_step is 0");
  if (std::uint64_t{c.row_step()} < std::uint64_t{c.width()} * c.point_step()) {
    return absl::InvalidArgumentError(absl::StrCat("cloud.cloud2.row_step ", c.row_step(), " < width ", c.width(),
                                                   " x point_step ", c.point_step(), " = ",
                                                   std::uint64_t{c.width()} * c.point_step()));
  }
  if (std::uint64_t{c.row_step()} * c.height() != c.data().size()) {
    return absl::InvalidArgumentError(absl::StrCat("cloud.cloud2.row_step ", c.row_step(), " x height ", c.height(),
                                                   " = ", std::uint64_t{c.row_step()} * c.height(),
                                                   " bytes != data size ", c.data().size()));
  }
  if (static_cast<std::int64_t>(n) > max_points) {
    return absl::ResourceExhaustedError(
        absl::StrCat("cloud has ", n, " points, more than the server's max_points ", max_points));
  }
  layout.num_points = static_cast<std::int64_t>(n);
  layout.point_step = c.point_step();
  layout.row_step = c.row_step();
  layout.width = c.width();
  layout.height = c.height();
  layout.drop_non_finite = !c.is_dense();

  std::map<std::string, FieldLayout*> wanted = {
      {"x", &layout.x},           {"y", &layout.y},           {"z", &layout.z},
      {"normal_x", &layout.normal_x}, {"normal_y", &layout.normal_y}, {"normal_z", &layout.normal_z},
      {"rgb", &layout.rgb},       {"rgba", &layout.rgb}};
  std::vector<std::string> names;
  for (const PointField& f : c.fields()) {
    names.push_back(f.name());
    const int size = DatatypeSize(f.datatype());
    if (size == 0) {
      return absl::InvalidArgumentError(absl::StrCat("cloud.cloud2 field '", f.name(), "' has unsupported datatype ",
                                                     DatatypeName(f.datatype()), " (valid: INT8=1 .. FLOAT64=8)"));
    }
    const std::uint64_t count = f.count() == 0 ? 1 : f.count();
    const std::uint64_t end = std::uint64_t{f.offset()} + size * count;
    if (end > c.point_step()) {
      return absl::InvalidArgumentError(absl::StrCat("cloud.cloud2 field '", f.name(), "' (offset ", f.offset(), ", ",
                                                     DatatypeName(f.datatype()), " x ", count, ") ends at byte ", end,
                                                     " > point_step ", c.point_step()));
    }
    auto it = wanted.find(f.name());
    if (it == wanted.end()) continue;  // other fields (intensity, ring, ...) are ignored
    FieldLayout* target = it->second;
    if (target->present) {
      return absl::InvalidArgumentError(absl::StrCat("cloud.cloud2 field '", f.name(), "' appears twice"));
    }
    const bool is_rgb = target == &layout.rgb;
    if (is_rgb) {
      if (size != 4) {
        return absl::InvalidArgumentError(absl::StrCat("cloud.cloud2 field '", f.name(), "' has unsupported datatype ",
                                                       DatatypeName(f.datatype()),
                                                       " (rgb/rgba need FLOAT32 or UINT32 packing 0x00RRGGBB)"));
      }
    } else {
      if (f.datatype() != PointField::FLOAT32 && f.datatype() != PointField::FLOAT64) {
        return absl::InvalidArgumentError(absl::StrCat("cloud.cloud2 field '", f.name(), "' has unsupported datatype ",
                                                       DatatypeName(f.datatype()), " (need FLOAT32 or FLOAT64)"));
      }
      if (count != 1) {
        return absl::InvalidArgumentError(
            absl::StrCat("cloud.cloud2 field '", f.name(), "' has count ", count, " (need 1)"));
      }
    }
    *target = FieldLayout{true, f.offset(), f.datatype()};
  }
  for (const auto& [name, field] : {std::pair<const char*, const FieldLayout*>{"x", &layout.x},
                                    {"y", &layout.y}, {"z", &layout.z}}) {
    if (!field->present) {
      return absl::InvalidArgumentError(absl::StrCat("cloud.cloud2 has no field '", name, "' (fields: [",
                                                     absl::StrJoin(names, ", "), "])"));
    }
  }
  const int normal_fields = layout.normal_x.present + layout.normal_y.present + layout.normal_z.present;
  if (normal_fields != 0 && normal_fields != 3) {
    return absl::InvalidArgumentError(absl::StrCat("cloud.cloud2 has ", normal_fields,
                                                   " of the 3 fields normal_x, normal_y, normal_z (need all or none)"));
  }
  layout.has_normals = normal_fields == 3;
  layout.has_rgb = layout.rgb.present;
  return layout;
}

// ---------- poses, boxes, options ----------

bool Finite(const grasp::v1::Vector3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

std::string Str(const grasp::v1::Vector3& v) { return absl::StrCat("(", v.x(), ", ", v.y(), ", ", v.z(), ")"); }

absl::Status CheckQuaternion(const grasp::v1::Quaternion& q, const std::string& what) {
  const double norm = std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w());
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > kQuaternionNormTolerance) {
    return absl::InvalidArgumentError(absl::StrCat(what, " quaternion (x, y, z, w) = (", q.x(), ", ", q.y(), ", ",
                                                   q.z(), ", ", q.w(), ") has norm ", norm,
                                                   ", not 1 (tolerance ", kQuaternionNormTolerance, ")"));
  }
  return absl::OkStatus();
}

absl::Status CheckWorkspace(const grasp::v1::AxisAlignedBox& box, bool present, grasp::Workspace* out) {
  if (!present) return absl::OkStatus();
  if (!Finite(box.min()) || !Finite(box.max())) {
    return absl::InvalidArgumentError(
        absl::StrCat("workspace min ", Str(box.min()), " / max ", Str(box.max()), " must be finite"));
  }
  const double mins[3] = {box.min().x(), box.min().y(), box.min().z()};
  const double maxs[3] = {box.max().x(), box.max().y(), box.max().z()};
  for (int i = 0; i < 3; ++i) {
    if (mins[i] > maxs[i]) {
      const std::string axis(1, "xyz"[i]);
      return absl::InvalidArgumentError(
          absl::StrCat("workspace.min.", axis, " = ", mins[i], " > workspace.max.", axis, " = ", maxs[i]));
    }
  }
  out->enabled = true;
  out->min = FromProto(box.min());
  out->max = FromProto(box.max());
  return absl::OkStatus();
}

absl::Status CheckScene(const grasp::v1::Scene& scene, grasp::Scene* out) {
  if (scene.has_table()) {
    const auto& n = scene.table().normal();
    const double norm = std::sqrt(n.x() * n.x() + n.y() * n.y() + n.z() * n.z());
    if (!Finite(n) || !std::isfinite(scene.table().offset()) || norm < 1e-9) {
      return absl::InvalidArgumentError(absl::StrCat("scene.table normal ", Str(n), " offset ",
                                                     scene.table().offset(), " must be finite with a non-zero normal"));
    }
    grasp::Plane plane;
    plane.normal = FromProto(n) / norm;  // n . p + d = 0  <=>  (n/|n|) . p + d/|n| = 0
    plane.offset = scene.table().offset() / norm;
    out->table = plane;
  }
  for (int i = 0; i < scene.boxes_size(); ++i) {
    const auto& b = scene.boxes(i);
    const std::string what = absl::StrCat("scene.boxes[", i, "]");
    if (!Finite(b.center())) return absl::InvalidArgumentError(absl::StrCat(what, ".center ", Str(b.center()), " is not finite"));
    if (!Finite(b.size()) || b.size().x() <= 0 || b.size().y() <= 0 || b.size().z() <= 0) {
      return absl::InvalidArgumentError(absl::StrCat(what, ".size ", Str(b.size()), " must be finite and > 0"));
    }
    grasp::OrientedBox box;
    box.center = FromProto(b.center());
    box.size = FromProto(b.size());
    if (b.has_orientation()) {
      if (absl::Status s = CheckQuaternion(b.orientation(), what + ".orientation"); !s.ok()) return s;
      box.rotation = RotationFromProto(b.orientation());
    }
    out->boxes.push_back(box);
  }
  return absl::OkStatus();
}

absl::Status CheckPreprocessing(const grasp::v1::PreprocessingOptions& p, const ServerOptions& options,
                                grasp::PlanOptions* plan) {
  grasp::PreprocessOptions* out = &plan->preprocess;
  if (p.use_removed_plane_as_table() && !p.remove_table_plane()) {
    return absl::InvalidArgumentError(
        "preprocessing.use_removed_plane_as_table = true needs preprocessing.remove_table_plane = true");
  }
  plan->table_from_removed_plane = p.use_removed_plane_as_table();
  out->voxel_size_m = p.has_voxel_size_m() ? p.voxel_size_m() : options.defaults.voxel_size_m;
  if (!std::isfinite(out->voxel_size_m) || out->voxel_size_m < 0 || out->voxel_size_m > 1.0) {
    return absl::InvalidArgumentError(absl::StrCat("preprocessing.voxel_size_m must be in [0, 1] m, got ",
                                                   out->voxel_size_m));
  }
  out->remove_table_plane = p.remove_table_plane();
  if (p.has_plane_distance_threshold_m()) {
    const double t = p.plane_distance_threshold_m();
    if (!std::isfinite(t) || t <= 0 || t > 1.0) {
      return absl::InvalidArgumentError(
          absl::StrCat("preprocessing.plane_distance_threshold_m must be in (0, 1] m, got ", t));
    }
    out->plane_distance_threshold_m = t;
  }
  const double q = p.has_plane_weak_quantile() ? p.plane_weak_quantile() : options.defaults.plane_weak_quantile;
  if (absl::Status s = grasp::ValidatePlaneWeakQuantile(q, "preprocessing.plane_weak_quantile"); !s.ok()) return s;
  out->plane_weak_quantile = q;
  return absl::OkStatus();
}

absl::StatusOr<grasp::GripperSpec> ResolveGripperImpl(const std::string& name, const ServerOptions& options) {
  const std::string& wanted = name.empty() ? options.default_gripper : name;
  std::vector<std::string> known;
  for (const grasp::GripperSpec& g : options.grippers) {
    if (g.name == wanted) return g;
    known.push_back(g.name);
  }
  return absl::NotFoundError(
      absl::StrCat("unknown gripper '", wanted, "' (known: ", absl::StrJoin(known, ", "), ")"));
}

absl::StatusOr<std::shared_ptr<const TaskModel>> ResolveTask(const std::string& task, const ModelRegistry& registry) {
  if (task.empty()) return std::shared_ptr<const TaskModel>();
  if (auto model = registry.Find(task)) return model;
  std::vector<std::string> loaded;
  for (const TaskInfo& info : registry.ListTasks()) {
    if (info.state == TaskModelState::kServing) loaded.push_back(info.task);
  }
  return absl::NotFoundError(absl::StrCat("task '", task, "' is not loaded (",
                                          loaded.empty() ? "no task models loaded"
                                                         : absl::StrCat("loaded: ", absl::StrJoin(loaded, ", ")),
                                          "); use an empty task for task-agnostic grasps"));
}

absl::StatusOr<CloudLayout> CheckRequestCloud(const grasp::v1::PointCloud& cloud, bool present,
                                              std::int64_t max_points) {
  if (!present || cloud.layout_case() == grasp::v1::PointCloud::LAYOUT_NOT_SET) {
    return absl::InvalidArgumentError("cloud is empty: set cloud.packed or cloud.cloud2");
  }
  return CheckCloudLayout(cloud, max_points);
}

// explain_features: 0 = off; 1..kMaxExplainFeatures with a task.
absl::StatusOr<int> CheckExplainFeatures(std::int32_t explain_features, const std::string& task) {
  constexpr int kMaxExplainFeatures = 1000;
  if (explain_features < 0 || explain_features > kMaxExplainFeatures) {
    return absl::InvalidArgumentError(absl::StrCat("explain_features must be in [0, ", kMaxExplainFeatures,
                                                   "], got ", explain_features));
  }
  if (explain_features > 0 && task.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("explain_features = ", explain_features,
                                                   " needs a task: explanations come from a task model"));
  }
  return static_cast<int>(explain_features);
}

// request.validation: top_k and num_trials >= 0, their product within max_sim_trials, a known
// cloud model; the shake options as GripperSim.ShakeTest's defaults, seeded with `seed`.
absl::StatusOr<AnswerValidationOptions> CheckValidation(const grasp::v1::ValidationOptions& v, std::uint64_t seed,
                                                        const ServerOptions& options) {
  AnswerValidationOptions out;
  if (v.top_k() < 0) {
    return absl::InvalidArgumentError(absl::StrCat("validation.top_k must be >= 0 (0 = no validation), got ", v.top_k()));
  }
  if (v.num_trials() < 0) {
    return absl::InvalidArgumentError(absl::StrCat("validation.num_trials must be >= 0 (0 = 10), got ", v.num_trials()));
  }
  out.top_k = v.top_k();
  if (out.top_k == 0) return out;
  const int trials = v.num_trials() == 0 ? 10 : v.num_trials();
  const std::int64_t work = static_cast<std::int64_t>(trials) * out.top_k;
  if (work > options.limits.max_sim_trials) {
    return absl::ResourceExhaustedError(absl::StrCat("validation.top_k ", out.top_k, " x num_trials ", trials, " = ",
                                                     work, " trials, over the server cap max_sim_trials ",
                                                     options.limits.max_sim_trials));
  }
  const std::optional<sim::CloudModel> model = CloudModelFromProto(v.cloud_model(), sim::CloudModel::kConvexPieces);
  if (!model) {
    return absl::InvalidArgumentError(absl::StrCat("validation.cloud_model ", static_cast<int>(v.cloud_model()),
                                                   " is not a grasp.v1.CloudModel value"));
  }
  out.cloud_model = *model;
  out.shake.num_trials = trials;
  out.shake.max_trials = std::max(trials, out.shake.max_trials);
  out.shake.seed = seed;
  out.shake.limits.max_cloud_points = static_cast<std::size_t>(options.limits.max_sim_cloud_points);
  out.threads = options.ResolvedValidationThreads();
  return out;
}

}  // namespace

absl::StatusOr<grasp::GripperSpec> ResolveGripper(const std::string& name, const ServerOptions& options) {
  return ResolveGripperImpl(name, options);
}

absl::StatusOr<grasp::Grasp> GraspFromRequest(const grasp::v1::Grasp& g, const std::string& what) {
  if (!Finite(g.position())) {
    return absl::InvalidArgumentError(absl::StrCat(what, ": position ", Str(g.position()), " is not finite"));
  }
  if (!g.has_orientation()) {
    return absl::InvalidArgumentError(absl::StrCat(what, ": orientation is unset"));
  }
  if (absl::Status s = CheckQuaternion(g.orientation(), what + ": orientation"); !s.ok()) return s;
  if (!std::isfinite(g.width_m()) || g.width_m() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(what, ": width_m must be finite and >= 0, got ", g.width_m()));
  }
  grasp::Grasp core = GraspFromProto(g);
  if (absl::Status s = grasp::ValidateGrasp(core, 1e-6); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(what, ": ", s.message()));
  }
  return core;
}

absl::StatusOr<CloudLayout> CheckCloudLayout(const grasp::v1::PointCloud& cloud, std::int64_t max_points) {
  if (cloud.has_viewpoint() && !Finite(cloud.viewpoint())) {
    return absl::InvalidArgumentError(absl::StrCat("cloud.viewpoint ", Str(cloud.viewpoint()), " is not finite"));
  }
  switch (cloud.layout_case()) {
    case grasp::v1::PointCloud::kPacked: return CheckPacked(cloud.packed(), max_points);
    case grasp::v1::PointCloud::kCloud2: return CheckCloud2(cloud.cloud2(), max_points);
    default: return absl::InvalidArgumentError("cloud is empty: set cloud.packed or cloud.cloud2");
  }
}

absl::StatusOr<ValidatedScoreRequest> ValidateScoreRequest(const grasp::v1::ScoreGraspsRequest& request,
                                                           const ServerOptions& options,
                                                           const ModelRegistry& registry) {
  ValidatedScoreRequest out;
  // Limits first: they are the cheapest and the most useful to a client that sent too much.
  if (request.num_candidates() < 0) {
    return absl::InvalidArgumentError(absl::StrCat("num_candidates must be >= 0 (0 = server default ",
                                                   options.defaults.num_candidates, "), got ",
                                                   request.num_candidates()));
  }
  if (request.num_candidates() > options.limits.max_candidates) {
    return absl::ResourceExhaustedError(absl::StrCat("num_candidates ", request.num_candidates(),
                                                     " exceeds the server cap max_candidates ",
                                                     options.limits.max_candidates));
  }
  if (request.max_grasps() < 0) {
    return absl::InvalidArgumentError(absl::StrCat("max_grasps must be >= 0 (0 = server default ",
                                                   options.defaults.max_grasps, "), got ", request.max_grasps()));
  }
  if (request.max_grasps() > options.limits.max_grasps) {
    return absl::ResourceExhaustedError(absl::StrCat("max_grasps ", request.max_grasps(),
                                                     " exceeds the server cap max_grasps ", options.limits.max_grasps));
  }
  if (!grasp::v1::GraspOrder_IsValid(request.order())) {
    return absl::InvalidArgumentError(absl::StrCat("order ", static_cast<int>(request.order()),
                                                   " is not a grasp.v1.GraspOrder value"));
  }
  auto layout = CheckRequestCloud(request.cloud(), request.has_cloud(), options.limits.max_points);
  if (!layout.ok()) return layout.status();
  out.layout = *layout;

  auto gripper = ResolveGripperImpl(request.gripper(), options);
  if (!gripper.ok()) return gripper.status();
  out.gripper = *gripper;
  auto model = ResolveTask(request.task(), registry);
  if (!model.ok()) return model.status();
  out.model = *model;
  auto explain = CheckExplainFeatures(request.explain_features(), request.task());
  if (!explain.ok()) return explain.status();
  out.explain_features = *explain;
  auto validation = CheckValidation(request.validation(), request.seed(), options);
  if (!validation.ok()) return validation.status();
  out.validation = *std::move(validation);

  if (absl::Status s = CheckWorkspace(request.workspace(), request.has_workspace(), &out.plan.preprocess.workspace);
      !s.ok()) {
    return s;
  }
  if (absl::Status s = CheckScene(request.scene(), &out.scene); !s.ok()) return s;
  if (absl::Status s = CheckPreprocessing(request.preprocessing(), options, &out.plan); !s.ok()) return s;

  out.plan.preprocess.seed = request.seed();
  out.plan.preprocess.use_input_normals = out.layout.has_normals;  // the client's normals win
  out.plan.synthesis.seed = request.seed();
  out.plan.features.seed = request.seed();
  out.plan.synthesis.num_candidates =
      request.num_candidates() == 0 ? options.defaults.num_candidates : request.num_candidates();
  out.max_grasps = request.max_grasps() == 0 ? options.defaults.max_grasps : request.max_grasps();
  out.plan.min_collision_free = options.defaults.min_collision_free;
  out.safe_approach_first = options.defaults.safe_approach_first && !request.keep_task_order();
  out.safe_approach_within = options.defaults.safe_approach_within;
  out.safe_approach_unoccluded = options.defaults.safe_approach_unoccluded;
  out.safe_approach_clearance_m = options.defaults.safe_approach_clearance_m;
  out.plan.max_synthesis_rounds = std::max(
      1, std::min(options.defaults.max_synthesis_rounds,
                  out.plan.synthesis.num_candidates > 0 ? options.limits.max_candidates / out.plan.synthesis.num_candidates : 1));
  if (out.model) {
    // A task model scores every collision-free candidate before the top-k cut.
    out.plan.max_grasps = 0;
    out.plan.compute_features = true;
    out.plan.compute_metrics = true;
  } else {
    out.plan.max_grasps = std::max(out.max_grasps, out.validation.top_k);  // validation picks from the top_k
    out.plan.compute_features = request.return_features();
    out.plan.compute_metrics = request.return_metrics();
  }
  return out;
}

absl::StatusOr<ValidatedEvaluateRequest> ValidateEvaluateRequest(const grasp::v1::EvaluateGraspsRequest& request,
                                                                 const ServerOptions& options,
                                                                 const ModelRegistry& registry) {
  ValidatedEvaluateRequest out;
  if (request.grasps_size() == 0) {
    return absl::InvalidArgumentError("grasps is empty: EvaluateGrasps needs at least one grasp");
  }
  if (request.grasps_size() > options.limits.max_candidates) {
    return absl::ResourceExhaustedError(absl::StrCat("request has ", request.grasps_size(),
                                                     " grasps, more than the server cap max_candidates ",
                                                     options.limits.max_candidates));
  }
  auto layout = CheckRequestCloud(request.cloud(), request.has_cloud(), options.limits.max_points);
  if (!layout.ok()) return layout.status();
  out.layout = *layout;
  auto gripper = ResolveGripperImpl(request.gripper(), options);
  if (!gripper.ok()) return gripper.status();
  out.gripper = *gripper;
  auto model = ResolveTask(request.task(), registry);
  if (!model.ok()) return model.status();
  out.model = *model;
  auto explain = CheckExplainFeatures(request.explain_features(), request.task());
  if (!explain.ok()) return explain.status();
  out.explain_features = *explain;
  if (absl::Status s = CheckWorkspace(request.workspace(), request.has_workspace(), &out.plan.preprocess.workspace);
      !s.ok()) {
    return s;
  }
  if (absl::Status s = CheckScene(request.scene(), &out.scene); !s.ok()) return s;
  if (absl::Status s = CheckPreprocessing(request.preprocessing(), options, &out.plan); !s.ok()) return s;
  out.plan.preprocess.seed = request.seed();
  out.plan.preprocess.use_input_normals = out.layout.has_normals;
  out.plan.features.seed = request.seed();
  out.plan.compute_features = request.return_features() || out.model != nullptr;
  out.plan.compute_metrics = request.return_metrics() || out.model != nullptr;

  out.grasps.reserve(request.grasps_size());
  for (int i = 0; i < request.grasps_size(); ++i) {
    auto core = GraspFromRequest(request.grasps(i), absl::StrCat("grasps[", i, "] (id ", request.grasps(i).id(), ")"));
    if (!core.ok()) return core.status();
    out.grasps.push_back(*core);
  }
  return out;
}

}  // namespace graspd::server
