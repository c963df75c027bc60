#include "server/server_config.h"

#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace graspd::server {
namespace {

using nlohmann::json;

absl::Status CheckKeys(const json& object, const std::string& where, const std::set<std::string>& allowed) {
  if (!object.is_object()) {
    return absl::InvalidArgumentError(absl::StrCat(where, " must be a JSON object"));
  }
  for (const auto& item : object.items()) {
    if (allowed.count(item.key()) == 0) {
      return absl::InvalidArgumentError(absl::StrCat("unknown key '", where, ".", item.key(),
                                                     "' (known: ", absl::StrJoin(allowed, ", "), ")"));
    }
  }
  return absl::OkStatus();
}

// Reads object[key] into *out when present. The type check is nlohmann's; its exception is
// turned into a status by the caller.
template <typename T>
void Read(const json& object, const char* key, T* out) {
  if (auto it = object.find(key); it != object.end()) *out = it->template get<T>();
}

absl::Status ApplyGripper(const json& g, grasp::GripperSpec* spec) {
  if (absl::Status s = CheckKeys(g, "grippers[]",
                                 {"name", "max_width_m", "min_width_m", "finger_width_m", "finger_length_m",
                                  "finger_thickness_m", "palm_depth_m", "pre_grasp_distance_m", "max_grip_force_n"});
      !s.ok()) {
    return s;
  }
  Read(g, "name", &spec->name);
  Read(g, "max_width_m", &spec->max_width_m);
  Read(g, "min_width_m", &spec->min_width_m);
  Read(g, "finger_width_m", &spec->finger_width_m);
  Read(g, "finger_length_m", &spec->finger_length_m);
  Read(g, "finger_thickness_m", &spec->finger_thickness_m);
  Read(g, "palm_depth_m", &spec->palm_depth_m);
  Read(g, "pre_grasp_distance_m", &spec->pre_grasp_distance_m);
  Read(g, "max_grip_force_n", &spec->max_grip_force_n);
  return absl::OkStatus();
}

absl::Status Apply(const json& root, ServerOptions* o) {
  if (absl::Status s = CheckKeys(root, "config",
                                 {"listen", "models_dir", "gp_max_scored", "worker_threads", "validation_threads", "queue_capacity",
                                  "max_receive_message_bytes", "drain_timeout_s", "enable_reflection",
                                  "default_gripper", "limits", "defaults", "log", "grippers"});
      !s.ok()) {
    return s;
  }
  Read(root, "listen", &o->listen);
  Read(root, "models_dir", &o->models_dir);
  Read(root, "gp_max_scored", &o->gp_max_scored);
  Read(root, "worker_threads", &o->worker_threads);
  Read(root, "validation_threads", &o->validation_threads);
  Read(root, "queue_capacity", &o->queue_capacity);
  Read(root, "max_receive_message_bytes", &o->max_receive_message_bytes);
  Read(root, "drain_timeout_s", &o->drain_timeout_s);
  Read(root, "enable_reflection", &o->enable_reflection);
  Read(root, "default_gripper", &o->default_gripper);
  if (auto it = root.find("limits"); it != root.end()) {
    if (absl::Status s = CheckKeys(*it, "limits", {"max_points", "max_candidates", "max_grasps", "max_sim_trials",
                                                     "max_sim_mesh_triangles", "max_sim_cloud_points"}); !s.ok()) return s;
    Read(*it, "max_points", &o->limits.max_points);
    Read(*it, "max_candidates", &o->limits.max_candidates);
    Read(*it, "max_grasps", &o->limits.max_grasps);
    Read(*it, "max_sim_trials", &o->limits.max_sim_trials);
    Read(*it, "max_sim_mesh_triangles", &o->limits.max_sim_mesh_triangles);
    Read(*it, "max_sim_cloud_points", &o->limits.max_sim_cloud_points);
  }
  if (auto it = root.find("defaults"); it != root.end()) {
    if (absl::Status s = CheckKeys(*it, "defaults",
                                   {"num_candidates", "max_grasps", "voxel_size_m", "min_collision_free",
                                    "max_synthesis_rounds", "plane_weak_quantile", "safe_approach_first",
                                    "safe_approach_within", "safe_approach_unoccluded", "safe_approach_clearance_m"});
        !s.ok()) {
      return s;
    }
    Read(*it, "num_candidates", &o->defaults.num_candidates);
    Read(*it, "min_collision_free", &o->defaults.min_collision_free);
    Read(*it, "max_synthesis_rounds", &o->defaults.max_synthesis_rounds);
    Read(*it, "max_grasps", &o->defaults.max_grasps);
    Read(*it, "voxel_size_m", &o->defaults.voxel_size_m);
    Read(*it, "plane_weak_quantile", &o->defaults.plane_weak_quantile);
    Read(*it, "safe_approach_first", &o->defaults.safe_approach_first);
    Read(*it, "safe_approach_within", &o->defaults.safe_approach_within);
    Read(*it, "safe_approach_unoccluded", &o->defaults.safe_approach_unoccluded);
    Read(*it, "safe_approach_clearance_m", &o->defaults.safe_approach_clearance_m);
  }
  if (auto it = root.find("log"); it != root.end()) {
    if (absl::Status s = CheckKeys(*it, "log", {"format", "level"}); !s.ok()) return s;
    Read(*it, "format", &o->log_format);
    Read(*it, "level", &o->log_level);
  }
  if (auto it = root.find("grippers"); it != root.end()) {
    if (!it->is_array()) return absl::InvalidArgumentError("grippers must be a JSON array");
    for (const json& g : *it) {
      grasp::GripperSpec spec;
      if (absl::Status s = ApplyGripper(g, &spec); !s.ok()) return s;
      bool replaced = false;
      for (grasp::GripperSpec& existing : o->grippers) {
        if (existing.name == spec.name) {
          existing = spec;
          replaced = true;
        }
      }
      if (!replaced) o->grippers.push_back(spec);
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ApplyConfigJson(const std::string& text, const std::string& source, ServerOptions* options) {
  try {
    const json root = json::parse(text);
    if (absl::Status s = Apply(root, options); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(source, ": ", s.message()));
    }
  } catch (const json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": ", e.what()));
  }
  return absl::OkStatus();
}

absl::Status ApplyConfigFile(const std::string& path, ServerOptions* options) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read config file '", path, "'"));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ApplyConfigJson(buffer.str(), path, options);
}

}  // namespace graspd::server
