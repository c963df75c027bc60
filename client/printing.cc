#include "client/printing.h"

#include <cstdio>

#include <google/protobuf/util/json_util.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_join.h"

namespace graspd::client {
namespace {

std::string Optional(bool has, double value, const char* format = "%.4f") {
  if (!has) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, value);
  return buf;
}

std::string Vec(const grasp::v1::Vector3& v, int precision) {
  return absl::StrFormat("(%+.*f, %+.*f, %+.*f)", precision, v.x(), precision, v.y(), precision, v.z());
}

void PrintGripper(const grasp::v1::GripperSpec& g, std::ostream& out) {
  out << absl::StrFormat(
      "gripper: %s (width %.3f..%.3f m, finger %.3f x %.3f x %.3f m, palm depth %.3f m, pre-grasp %.3f m)\n",
      g.name(), g.min_width_m(), g.max_width_m(), g.finger_thickness_m(), g.finger_width_m(), g.finger_length_m(),
      g.palm_depth_m(), g.pre_grasp_distance_m());
}

template <typename Response>
void PrintAbsent(const Response& r, std::ostream& out) {
  if (r.absent_scores_size() == 0) return;
  // Group the scores that share a reason (the usual case: all of them).
  std::vector<std::string> names;
  std::string reason;
  for (const auto& a : r.absent_scores()) {
    if (!names.empty() && a.reason() != reason) {
      out << "absent scores: " << absl::StrJoin(names, ", ") << ": " << reason << "\n";
      names.clear();
    }
    names.push_back(a.score());
    reason = a.reason();
  }
  out << "absent scores: " << absl::StrJoin(names, ", ") << ": " << reason << "\n";
}

template <typename Response>
void PrintIgnoredGroups(const Response& r, std::ostream& out) {
  if (r.ignored_feature_groups_size() == 0) return;
  out << "features left out (the cloud has no colour): " << absl::StrJoin(r.ignored_feature_groups(), ", ") << "\n";
}

void PrintTimings(const grasp::v1::StageTimings& t, std::ostream& out) {
  out << absl::StrFormat(
      "timings [ms]: queue %.1f, decode %.1f, preprocess %.1f, synthesis %.1f, collision %.1f, features %.1f, "
      "metrics %.1f, task %.1f, validation %.1f, total %.1f\n",
      t.queue_ms(), t.decode_ms(), t.preprocess_ms(), t.synthesis_ms(), t.collision_ms(), t.features_ms(),
      t.metrics_ms(), t.task_scoring_ms(), t.validation_ms(), t.total_ms());
}

void PrintGraspHeader(std::ostream& out, const char* first) {
  out << absl::StrFormat("%-6s %6s %6s %8s  %-30s %-24s %6s %8s %6s %6s %6s %7s %6s\n", first, "id", "geom", "width_m",
                         "position_m (x, y, z)", "approach (x, y, z)", "knn", "kde", "p_succ", "rank", "occl", "room_mm",
                         "held");
}

void PrintGraspRow(const std::string& first, const grasp::v1::Grasp& g, std::ostream& out) {
  const grasp::v1::GraspScores& s = g.scores();
  out << absl::StrFormat("%-6s %6d %6.3f %8.4f  %-30s %-24s %6s %8s %6s %6s %6s %7s %6s\n", first, g.id(), s.geometric_score(),
                         g.width_m(), Vec(g.position(), 4), Vec(g.approach(), 2),
                         Optional(s.has_knn_vote(), s.knn_vote(), "%.2f"),
                         Optional(s.has_kde_log_likelihood(), s.kde_log_likelihood(), "%.2f"),
                         Optional(s.has_p_success(), s.p_success(), "%.3f"),
                         Optional(s.has_success_rank(), s.success_rank(), "%.2f"),
                         Optional(s.has_occluded_fraction(), s.occluded_fraction(), "%.3f"),
                         Optional(s.has_approach_clearance_m(), 1e3 * s.approach_clearance_m(), "%.1f"),
                         Optional(s.has_validated_success_rate(), s.validated_success_rate(), "%.2f"));
}

}  // namespace

absl::StatusOr<std::string> ToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  std::string json;
  const auto status = google::protobuf::util::MessageToJsonString(message, &json, options);
  if (!status.ok()) return absl::InternalError(absl::StrCat("JSON conversion failed: ", status.ToString()));
  return json;
}

// "why: nearest demonstration #12 at 0.84; feature (weight) grasp vs demo -> contribution".
static void PrintExplanation(const grasp::v1::Grasp& g, std::ostream& out) {
  if (!g.has_explanation()) return;
  const grasp::v1::GraspExplanation& e = g.explanation();
  out << absl::StrFormat("         why: nearest positive demonstration #%d at distance %.3f (learned metric)\n",
                         e.nearest_demonstration(), e.distance());
  for (const grasp::v1::FeatureContribution& f : e.features()) {
    out << absl::StrFormat("           %-36s weight %6.3f  grasp %8.3f  demo %8.3f  contribution %+8.3f\n",
                           f.feature(), f.lmnn_weight(), f.value(), f.demonstration_value(), f.contribution());
  }
}

void PrintScoreTable(const grasp::v1::ScoreGraspsResponse& r, std::ostream& out) {
  out << "frame: " << r.frame_id() << "   task: " << (r.task().empty() ? "(none: geometric order)" : r.task())
      << (r.task_model_version().empty() ? "" : " v" + r.task_model_version()) << "   seed: " << r.seed() << "\n";
  PrintGripper(r.gripper(), out);
  const grasp::v1::PreprocessSummary& p = r.preprocess();
  out << absl::StrFormat("cloud: %d points in, %d used (voxel %.4f m; %d outside workspace, %d on the plane)\n",
                         p.input_points(), p.points_used(), p.voxel_size_m(), p.outside_workspace_removed(),
                         p.plane_removed());
  const grasp::v1::CandidateCounts& c = r.counts();
  out << absl::StrFormat(
      "candidates: %d synthesized; rejected: %d cloud collision, %d scene collision, %d too wide, %d empty, %d "
      "duplicate, %d by task; %d returned\n",
      c.synthesized(), c.rejected_cloud_collision(), c.rejected_scene_collision(), c.rejected_too_wide(),
      c.rejected_empty(), c.rejected_duplicate(), c.rejected_by_task(), c.returned());
  PrintTimings(r.timings(), out);
  PrintAbsent(r, out);
  PrintIgnoredGroups(r, out);
  if (r.has_validation()) {
    const grasp::v1::ValidationSummary& v = r.validation();
    if (!v.skipped_reason().empty()) {
      out << "validation skipped: " << v.skipped_reason() << "\n";
    } else {
      out << absl::StrFormat("validated: the best %d grasps, %d shake trials each on the cloud's %s (guessed mass %.3f kg); "
                             "'held' = fraction held, and they are reordered by it\n",
                             v.grasps_validated(), v.trials_per_grasp(),
                             absl::AsciiStrToLower(grasp::v1::CloudModel_Name(v.cloud_model())), v.object_mass_kg());
    }
  }
  if (r.grasps_size() == 0) {
    out << "no grasps: " << r.empty_reason() << "\n";
    return;
  }
  PrintGraspHeader(out, "rank");
  for (int i = 0; i < r.grasps_size(); ++i) {
    PrintGraspRow(absl::StrCat(i + 1), r.grasps(i), out);
    PrintExplanation(r.grasps(i), out);
  }
}

void PrintEvaluateTable(const grasp::v1::EvaluateGraspsResponse& r, std::ostream& out) {
  out << "frame: " << r.frame_id() << "   task: " << (r.task().empty() ? "(none)" : r.task()) << "\n";
  PrintGripper(r.gripper(), out);
  PrintTimings(r.timings(), out);
  PrintAbsent(r, out);
  PrintIgnoredGroups(r, out);
  PrintGraspHeader(out, "#");
  for (int i = 0; i < r.results_size(); ++i) {
    PrintGraspRow(absl::StrCat(i), r.results(i).grasp(), out);
    PrintExplanation(r.results(i).grasp(), out);
    out << "         collision: " << grasp::v1::CollisionStatus_Name(r.results(i).collision()) << "\n";
  }
}

void PrintTasksTable(const grasp::v1::ListTasksResponse& r, std::ostream& out) {
  if (r.tasks_size() == 0) {
    out << "no task models loaded (ScoreGrasps with an empty task returns geometric grasps)\n";
    return;
  }
  out << absl::StrFormat("%-20s %-10s %-10s %-18s %s\n", "task", "version", "status", "gripper", "metrics");
  for (const grasp::v1::TaskInfo& t : r.tasks()) {
    std::vector<std::string> metrics;
    for (const auto& [k, v] : t.training_metrics()) metrics.push_back(absl::StrFormat("%s=%.3g", k, v));
    std::sort(metrics.begin(), metrics.end());
    out << absl::StrFormat("%-20s %-10s %-10s %-18s %s\n", t.task(), t.version(),
                           grasp::v1::TaskModelStatus_Name(t.status()), t.gripper(), absl::StrJoin(metrics, " "));
    if (!t.status_message().empty()) out << "    " << t.status_message() << "\n";
  }
}

}  // namespace graspd::client
