#include "client/eval_report.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <initializer_list>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/report_plots.h"

namespace graspd::client {
namespace {

using Json = nlohmann::json;
constexpr double kTop1SuccessTarget = 0.95, kSatisfactionTarget = 0.95, kAucTarget = 0.90;

std::vector<std::string> MethodsOf(const Json& report) {
  return report["config"]["methods"].get<std::vector<std::string>>();
}

std::string MethodLabel(const std::string& method) {
  if (method.rfind("task:", 0) == 0) return "task-aware (" + method.substr(5) + ")";
  return method;
}

std::string Pct(const Json& j, const char* key) {
  if (!j.contains(key)) return "—";
  return absl::StrFormat("%.1f %%", 100.0 * j[key].get<double>());
}

// " (lo-hi %)" of j[group][key] = {mean, lo, hi} (models/eval/bootstrap.h); "" when absent.
std::string Interval(const Json& j, const char* group, const char* key) {
  if (!j.contains(group) || !j[group].contains(key) || !j[group][key].is_object()) return "";
  const Json& ci = j[group][key];
  return absl::StrFormat(" (%.1f to %.1f)", 100.0 * ci["lo"].get<double>(), 100.0 * ci["hi"].get<double>());
}

// Each task-aware method's pooled top-1 rates minus the baselines' on the same pairs (random,
// geometric, and for a validated order the same order unvalidated).
void PairedDifferences(const Json& report, std::ostream& md) {
  bool header = false;
  for (const auto& [method, t] : report["shake_pooled"].items()) {
    for (const auto& [key, d] : t.items()) {
      if (!absl::StartsWith(key, "minus_") || method == "random" || method == "geometric") continue;
      const std::string baseline = MethodLabel(key.substr(6));
      if (!header) {
        md << "\nPaired differences in percentage points (task-aware minus baseline on the same (cloud, task) "
              "pairs; empty answers count as failures). In brackets: 95 % interval of the cluster bootstrap over "
              "objects (2000 resamples; a cloud's tasks and an object's views are not independent, so objects are "
              "resampled, not pairs). An interval that contains 0 is no measured difference.\n\n"
           << "| method | baseline | top-1 success | top-1 satisfied | top-1 held and satisfied |\n|---|---|---|---|---|\n";
        header = true;
      }
      md << "| " << MethodLabel(method) << " | " << baseline << " | "
         << PointsWithInterval(d.value("top1_success", Json())) << " | "
         << PointsWithInterval(d.value("top1_satisfied", Json())) << " | "
         << PointsWithInterval(d.value("top1_success_and_satisfied", Json())) << " |\n";
    }
  }
}

// The GP variant of the shipped models' configuration (t-test, 3 metrics, 3 components), or
// the first t-test variant.
const Json* ShippedGpVariant(const Json& gp) {
  const Json* first = nullptr;
  if (!gp.contains("variants")) return nullptr;
  for (const Json& v : gp["variants"]) {
    if (!v["ttest_selection"].get<bool>()) continue;
    if (first == nullptr) first = &v;
    if (v["num_selected"] == 3 && v["num_components"] == 3) return &v;
  }
  return first;
}

// The variant with `selected` metrics (all metrics = no t-test) and `components` PCs, or null.
const Json* GpVariantOf(const Json& gp, int selected, int components) {
  if (!gp.contains("variants")) return nullptr;
  int M = 0;
  for (const Json& v : gp["variants"]) M = std::max(M, v["num_selected"].get<int>());
  selected = std::min(selected, M);
  components = std::min(components, selected);
  for (const Json& v : gp["variants"]) {
    if (v["num_selected"] == selected && v["num_components"] == components &&
        v["ttest_selection"].get<bool>() == (selected < M)) {
      return &v;
    }
  }
  return nullptr;
}

const Json* BestGpVariant(const Json& gp) {
  const Json* best = nullptr;
  if (!gp.contains("variants")) return nullptr;
  for (const Json& v : gp["variants"]) {
    if (best == nullptr || v["auc_mean"].get<double>() > (*best)["auc_mean"].get<double>()) best = &v;
  }
  return best;
}

std::string VariantName(const Json& v) {
  return absl::StrCat(v["ttest_selection"].get<bool>() ? "t-test " : "all ", v["num_selected"].get<int>(),
                      " metrics, ", v["num_components"].get<int>(), " PC");
}

// The simulator's trial outcomes, in the order of sim::TrialOutcome (proto names).
constexpr const char* kOutcomes[] = {"HELD",           "SLIPPED_IN_LIFT",      "DROPPED_IN_SHAKE", "SLIPPED_IN_SHAKE",
                                     "COLLIDED_ON_APPROACH", "DID_NOT_CLOSE", "UNSTABLE"};

// One row of trial shares: `label | grasps | trials | share per outcome`.
void OutcomeRow(const std::string& label, const Json& counts, std::ostream& md) {
  const Json& trials = counts["trials"];
  int total = 0;
  for (const auto& [name, n] : trials.items()) total += n.get<int>();
  md << "| " << label << " | " << counts["grasps"] << " | " << total << " |";
  for (const char* o : kOutcomes) {
    const int n = trials.contains(o) ? trials[o].get<int>() : 0;
    md << (total > 0 ? absl::StrFormat(" %.1f %% |", 100.0 * n / total) : std::string(" — |"));
  }
  md << "\n";
}

// Section 3b: what happened in the shake trials of the answers (report["outcomes"]).
void Outcomes(const Json& report, std::ostream& md) {
  if (!report.contains("outcomes")) return;
  const Json& o = report["outcomes"];
  std::string header = "| | grasps | trials |";
  std::string rule = "|---|---|---|";
  for (const char* name : kOutcomes) {
    std::string lower(name);
    for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    absl::StrAppend(&header, " ", lower, " |");
    absl::StrAppend(&rule, "---|");
  }
  md << "### 3b. Shake-trial outcomes\n\n"
     << "Share of trials per outcome over the distinct grasps of all clouds (a cloud's geometric and random "
        "answers are shared by its tasks and counted once). a.r = approach . (unit ray from the cloud's viewpoint "
        "to the grasp position): a.r < 0 means the palm comes from the side the camera did not see.\n\n"
     << "| method, top-1 |" << header.substr(3) << "\n" << rule << "\n";
  for (const std::string& m : MethodsOf(report)) {
    if (o["top1"].contains(m)) OutcomeRow(MethodLabel(m), o["top1"][m], md);
  }
  md << "\n| method, top-" << report["config"]["top"] << " |" << header.substr(3) << "\n" << rule << "\n";
  for (const std::string& m : MethodsOf(report)) {
    if (o["topk"].contains(m)) OutcomeRow(MethodLabel(m), o["topk"][m], md);
  }
  // One table of top-k outcomes per bin of a per-grasp quantity (report["outcomes"][key]).
  auto binned = [&](const char* key, const char* what, std::initializer_list<const char*> bin_order) {
    md << "\n| method, top-" << report["config"]["top"] << ", " << what << " |" << header.substr(3) << "\n" << rule
       << "\n";
    for (const std::string& m : MethodsOf(report)) {
      if (!o[key].contains(m)) continue;
      const Json& bins = o[key][m];
      for (const char* bin : bin_order) {
        if (bins.contains(bin)) OutcomeRow(absl::StrCat(MethodLabel(m), ", ", bin), bins[bin], md);
      }
    }
  };
  binned("topk_by_approach_view", "approach vs view", {"a.r < -0.5", "-0.5 <= a.r < 0", "0 <= a.r < 0.5", "a.r >= 0.5"});
  if (o.contains("topk_by_occluded_fraction") && !o["topk_by_occluded_fraction"].empty()) {
    md << "\nOccluded fraction = the largest share of the palm's or a finger's swept volume that lies behind the "
          "cloud's observed surface as seen from its viewpoint (grasp::OcclusionMap).\n";
    binned("topk_by_occluded_fraction", "occluded fraction", {"0", "(0, 0.05]", "(0.05, 0.2]", "(0.2, 0.5]", "> 0.5"});
  }
  if (o.contains("topk_by_grip_contact_cos") && !o["topk_by_grip_contact_cos"].empty()) {
    md << "\nGrip on the cloud (grasp::AnalyzeGrip): the pads closed on the prepared cloud; contact cos = mean "
          "|n . closing| of the weaker pad's contact normals, contact depth = how far past the fingertip edge that "
          "pad's deepest contact lies (grasps with contacts).\n";
    binned("topk_by_grip_contact_cos", "contact cos", {"no contact", "< 0.7", "[0.7, 0.85)", "[0.85, 0.95)", ">= 0.95"});
    binned("topk_by_grip_contact_depth", "contact depth", {"< 4 mm", "[4, 8) mm", "[8, 12) mm", "[12, 20) mm", ">= 20 mm"});
  }
  md << "\n";
}

// Section 2b (client/eval_served.h): the served model files on the held-out labelled grasps.
void ServedModels(const Json& served, std::ostream& md) {
  md << "## 2b. The served models on the held-out labelled grasps\n\n"
     << "Sections 1 and 2 refit on splits of the held-out objects; here each served model file predicts every "
        "labelled grasp of the held-out set as it is (trained on other objects). Filter: the k-NN vote against the "
        "teacher's labels where the task applies; *accepted task-positive* = share of the accepted grasps the "
        "teacher labels positive. GP: AUC of P(success) against the shake-test labels of every grasp; *within "
        "objects* counts only pairs of grasps on the same object (models/eval/roc.h), the ranking one answer needs; "
        "*ranker within objects* is the same for the model's within-object success ranker (success_rank, "
        "models/stats/pairwise_ranker.h; — for a model without one). In brackets: the 95 % interval of the cluster bootstrap over objects.\n\n"
     << "| task | version | rows | filter accuracy | accepted | accepted task-positive | GP AUC (95 % interval) | GP AUC "
        "within objects | ranker within objects |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  const auto auc = [](const Json& j, const char* key) {
    return j.contains(key) ? absl::StrFormat("%.3f (%.3f to %.3f)", j[key]["mean"].get<double>(),
                                             j[key]["lo"].get<double>(), j[key]["hi"].get<double>())
                           : std::string("—");
  };
  for (const auto& [task, j] : served.items()) {
    if (j.contains("error")) {
      md << "| " << task << " | " << j.value("version", std::string()) << " | not evaluated: "
         << j["error"].get<std::string>() << " | | | | | | |\n";
      continue;
    }
    md << "| " << task << " | " << j.value("version", std::string()) << " | " << j.value("rows", 0) << " | "
       << Pct(j, "filter_accuracy") << " | " << j.value("accepted", 0) << " | " << Pct(j, "accepted_positive_share")
       << " | " << auc(j, "gp_auc") << " | " << auc(j, "gp_auc_within_object") << " | "
       << auc(j, "rank_auc_within_object") << " |\n";
  }
  md << "\n";
}

// Calls row(task, method, tally) on the pooled tallies (task "all", every method), then on each
// task's task-aware ones.
template <typename Row>
void PooledThenPerTask(const Json& report, const Row& row) {
  for (const std::string& m : MethodsOf(report)) {
    if (report["shake_pooled"].contains(m)) row("all", m, report["shake_pooled"][m]);
  }
  for (const auto& [task, per_method] : report["shake"].items()) {
    for (const std::string& m : MethodsOf(report)) {
      if (m.rfind("task:", 0) == 0 && per_method.contains(m)) row(task, m, per_method[m]);
    }
  }
}

// How much of the satisfaction shortfall no order of the candidates could remove: a pair is
// satisfiable when the teacher judges one of its collision-free candidates positive.
void SatisfiablePairs(const Json& report, std::ostream& md) {
  bool any = false;
  for (const auto& [method, t] : report["shake_pooled"].items()) any = any || t.contains("satisfiable");
  if (!any) return;
  md << "\nSatisfiable pairs: the teacher judges at least one of the cloud's collision-free candidates to satisfy "
        "the task. On the others no order can satisfy the task, and an empty answer is a right abstention.\n\n"
     << "| task | method | pairs | satisfiable | top-1 satisfied over satisfiable | empty, satisfiable | empty, "
        "nothing satisfies |\n|---|---|---|---|---|---|---|\n";
  auto row = [&](const std::string& task, const std::string& m, const Json& t) {
    if (!t.contains("satisfiable")) return;
    md << "| " << task << " | " << MethodLabel(m) << " | " << t["clouds"] << " | " << t["satisfiable"] << " | "
       << Pct(t, "top1_satisfied_satisfiable") << " | " << t["empty_satisfiable"] << " | " << t["empty_unsatisfiable"]
       << " |\n";
  };
  PooledThenPerTask(report, row);
}

// The ceiling of any order of the candidates (eval --pool-trials): a pair is achievable when one
// of its collision-free candidates holds in the pool's shake test and satisfies the task.
void AchievablePairs(const Json& report, std::ostream& md) {
  bool any = false;
  for (const auto& [method, t] : report["shake_pooled"].items()) any = any || t.contains("achievable");
  if (!any) return;
  md << "\nCeiling of ranking (--pool-trials " << report["config"].value("pool_trials", 0)
     << "): every collision-free candidate shake-tested. A pair is achievable when a candidate holds (success rate >= "
        "the threshold) and satisfies the task; no order does better than the achievable share. Pairs lost there "
        "are lost to the candidates or the gripper, not to the ranking. The pool's rates are noisy, so the "
        "ceiling is an upper estimate.\n\n"
     << "| task | method | pairs | with a held candidate | top-1 held over those | achievable | ceiling | "
        "top-1 held and satisfied over achievable |\n|---|---|---|---|---|---|---|---|\n";
  auto row = [&](const std::string& task, const std::string& m, const Json& t) {
    if (!t.contains("achievable")) return;
    md << "| " << task << " | " << MethodLabel(m) << " | " << t["clouds"] << " | " << t["held_possible"] << " | "
       << Pct(t, "top1_held_held_possible") << " | " << t["achievable"] << " | "
       << Pct(t, "ceiling_success_and_satisfied") << " | " << Pct(t, "top1_both_achievable") << " |\n";
  };
  PooledThenPerTask(report, row);
}

// client/eval_concordance.h: how each score orders the grasps of one cloud.
void WithinCloud(const Json& report, std::ostream& md) {
  if (!report.contains("within_cloud") || report["within_cloud"].empty()) return;
  md << "\nWithin one cloud (client/eval_concordance.h): of two grasps of the same (cloud, task) pair's task-aware "
        "answers with different shake-test success rates, the share the score ranks the better-held one higher (ties "
        "count half; 0.5 is chance). Section 2b's AUC pools all objects; top-1 success depends on this one.\n\n"
     << "| score | (cloud, task) pairs | grasp pairs | concordant | discordant | ties | concordance |\n"
     << "|---|---|---|---|---|---|---|\n";
  for (const auto& [score, c] : report["within_cloud"].items()) {
    md << "| " << score << " | " << c["groups"] << " | " << c["pairs"] << " | " << c["concordant"] << " | "
       << c["discordant"] << " | " << c["ties"] << " | " << absl::StrFormat("%.3f", c["concordance"].get<double>())
       << " |\n";
  }
}

void Targets(const Json& report, std::ostream& md) {
  md << "## Targets (issue 5)\n\n| target | task | measured | met |\n|---|---|---|---|\n";
  auto row = [&](const std::string& what, const std::string& task, double value, bool met, bool percent) {
    md << "| " << what << " | " << task << " | "
       << (percent ? absl::StrFormat("%.1f %%", 100 * value) : absl::StrFormat("%.3f", value)) << " | "
       << (met ? "met" : "**missed**") << " |\n";
  };
  for (const auto& [task, methods] : report["shake"].items()) {
    for (const auto& [method, t] : methods.items()) {
      if (method.rfind("task:", 0) != 0) continue;
      row(absl::StrCat("top-1 shake-test success >= 95 %, ", MethodLabel(method)), task,
          t["top1_success"].get<double>(), t["top1_success"].get<double>() >= kTop1SuccessTarget, true);
      if (t.contains("top1_satisfied")) {
        row(absl::StrCat("task-constraint satisfaction (top-1) >= 95 %, ", MethodLabel(method)), task,
            t["top1_satisfied"].get<double>(), t["top1_satisfied"].get<double>() >= kSatisfactionTarget, true);
      }
    }
  }
  for (const auto& [task, k] : report["knn"].items()) {
    if (!k.contains("lmnn_mean")) continue;
    // The shipped configuration: LMNN shrunk by the model's lambda (equal to LMNN at lambda 0).
    const double lmnn = k.value("shrunk_mean", k["lmnn_mean"].get<double>());
    const double diff = lmnn - k["euclidean_mean"].get<double>();
    row(absl::StrFormat("LMNN (shipped shrinkage %g) >= Euclidean 5-NN (accuracy difference)",
                        k.value("shipped_lmnn_shrinkage", 0.0)),
        task, diff, diff >= 0.0, false);
  }
  if (report.contains("gp")) {
    // One row per GP variant the served models use, naming the tasks that use it.
    std::vector<std::pair<const Json*, std::vector<std::string>>> by_variant;
    if (report.contains("models")) {
      for (const auto& [task, m] : report["models"].items()) {
        if (!m.contains("gp_num_selected")) continue;
        const Json* v = GpVariantOf(report["gp"], m["gp_num_selected"].get<int>(), m["gp_num_components"].get<int>());
        if (v == nullptr) continue;
        auto same = std::find_if(by_variant.begin(), by_variant.end(), [&](const auto& e) { return e.first == v; });
        if (same == by_variant.end()) same = by_variant.insert(by_variant.end(), {v, {}});
        same->second.push_back(task);
      }
    }
    const bool per_task = !by_variant.empty();
    for (const auto& [v, tasks] : by_variant) {
      row(absl::StrCat("GP AUC >= 0.90 (", VariantName(*v), ", as shipped)"), absl::StrJoin(tasks, ", "),
          (*v)["auc_mean"].get<double>(), (*v)["auc_mean"].get<double>() >= kAucTarget, false);
    }
    if (!per_task) {
      if (const Json* v = ShippedGpVariant(report["gp"]); v != nullptr) {
        row(absl::StrCat("GP AUC >= 0.90 (", VariantName(*v), ", as shipped)"), "all", (*v)["auc_mean"].get<double>(),
            (*v)["auc_mean"].get<double>() >= kAucTarget, false);
      }
    }
  }
  if (report.contains("served")) {
    // Served models that carry the same GP score the same AUC: one row names all their tasks.
    std::vector<std::pair<double, std::vector<std::string>>> by_auc;
    for (const auto& [task, j] : report["served"].items()) {
      if (!j.contains("gp_auc")) continue;
      const double auc = j["gp_auc"]["mean"].get<double>();
      auto same = std::find_if(by_auc.begin(), by_auc.end(), [&](const auto& e) { return e.first == auc; });
      if (same == by_auc.end()) same = by_auc.insert(by_auc.end(), {auc, {}});
      same->second.push_back(task);
    }
    for (const auto& [auc, tasks] : by_auc) {
      row("GP AUC >= 0.90 (the served model file, on the held-out labelled grasps)", absl::StrJoin(tasks, ", "), auc,
          auc >= kAucTarget, false);
    }
  }
  md << "\n";
}

std::vector<models::RocPoint> RocFromJson(const Json& roc) {
  std::vector<models::RocPoint> out;
  for (const Json& p : roc) {
    models::RocPoint r;
    r.false_positive_rate = p[0].get<double>();
    r.true_positive_rate = p[1].get<double>();
    out.push_back(r);
  }
  return out;
}

absl::Status Plots(const Json& report, const std::filesystem::path& dir) {
  // k-NN accuracies.
  std::vector<std::string> tasks;
  std::vector<std::vector<double>> knn(3);
  for (const auto& [task, k] : report["knn"].items()) {
    if (!k.contains("lmnn_mean")) continue;
    tasks.push_back(task);
    knn[0].push_back(k["lmnn_mean"].get<double>());
    knn[1].push_back(k.value("shrunk_mean", k["lmnn_mean"].get<double>()));
    knn[2].push_back(k["euclidean_mean"].get<double>());
  }
  if (!tasks.empty()) {
    if (absl::Status s = PlotGroupedBars(tasks, {"LMNN 5-NN", "LMNN shrunk (shipped lambda)", "Euclidean 5-NN"}, knn, 1.0, 0.0,
                                         "task accuracy on held-out objects", (dir / "knn.png").string());
        !s.ok()) {
      return s;
    }
  }
  // GP ROC curves: the t-test variants and the best all-metric variant.
  if (report.contains("gp") && report["gp"].contains("variants")) {
    std::vector<std::vector<models::RocPoint>> curves;
    std::vector<std::string> labels;
    const Json* best_all = nullptr;
    for (const Json& v : report["gp"]["variants"]) {
      if (v["ttest_selection"].get<bool>()) {
        curves.push_back(RocFromJson(v["roc"]));
        labels.push_back(absl::StrFormat("%s  AUC %.3f", VariantName(v), v["auc_mean"].get<double>()));
      } else if (best_all == nullptr || v["auc_mean"].get<double>() > (*best_all)["auc_mean"].get<double>()) {
        best_all = &v;
      }
    }
    if (best_all != nullptr) {
      curves.push_back(RocFromJson((*best_all)["roc"]));
      labels.push_back(absl::StrFormat("%s  AUC %.3f", VariantName(*best_all), (*best_all)["auc_mean"].get<double>()));
    }
    if (!curves.empty()) {
      if (absl::Status s = PlotRocCurves(curves, labels, "GP success classifier, held-out objects",
                                         (dir / "gp_roc.png").string());
          !s.ok()) {
        return s;
      }
    }
  }
  // Shake test and satisfaction of the top-1 grasp per task and method.
  std::vector<std::string> shake_tasks;
  const std::vector<std::string> methods = MethodsOf(report);
  std::vector<std::vector<double>> success(methods.size()), satisfied(methods.size());
  for (const auto& [task, per_method] : report["shake"].items()) {
    shake_tasks.push_back(task);
    for (std::size_t m = 0; m < methods.size(); ++m) {
      const Json& t = per_method.contains(methods[m]) ? per_method[methods[m]] : Json::object();
      success[m].push_back(t.value("top1_success", std::numeric_limits<double>::quiet_NaN()));
      satisfied[m].push_back(t.value("top1_satisfied", std::numeric_limits<double>::quiet_NaN()));
    }
  }
  if (!shake_tasks.empty()) {
    std::vector<std::string> series;
    for (const std::string& m : methods) series.push_back(MethodLabel(m));
    if (absl::Status s = PlotGroupedBars(shake_tasks, series, success, 1.0, kTop1SuccessTarget,
                                         "top-1 shake-test success (true meshes)", (dir / "shake_top1.png").string());
        !s.ok()) {
      return s;
    }
    if (absl::Status s = PlotGroupedBars(shake_tasks, series, satisfied, 1.0, kSatisfactionTarget,
                                         "top-1 task-constraint satisfaction (teacher)",
                                         (dir / "satisfaction_top1.png").string());
        !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

}  // namespace

std::string EvalSummaryMarkdown(const Json& report) {
  std::ostringstream md;
  const Json& c = report["config"];
  md << "# graspd evaluation report\n\n";
  md << "Data: `" << c["data"].get<std::string>() << "` (gen-data seed " << c["data_seed"] << ", "
     << report["held_out"]["objects"] << " objects, " << report["held_out"]["grasps"] << " labelled grasps)";
  if (report["held_out"].contains("shared_instances")) {
    md << "; object instances shared with the training data (" << report["held_out"]["training_manifest"].get<std::string>()
       << "): " << report["held_out"]["shared_instances"];
  }
  md << ".\nServer " << c["target"].get<std::string>() << "; top " << c["top"] << ", " << c["trials"]
     << " shake trials per grasp, seed " << c["seed"] << ", success = success rate >= " << c["success_threshold"]
     << ". Run time " << absl::StrFormat("%.0f s", report.value("seconds", 0.0)) << ".\n\n";

  if (!report["knn"].empty()) {
  md << "## 1. LMNN vs Euclidean 5-NN on held-out objects (" << c["knn_splits"]
     << " random 70/30 splits by object, paper 002 Fig. 4)\n\n";
  md << "LMNN is refitted on each split's training objects; \"shipped lambda\" shrinks that fit toward Euclidean by the "
        "served model's lmnn_shrinkage (chosen by the trainer's object-grouped CV on its own objects).\n\n";
  md << "LMNN pairs: *cross-object* = targets and impostors on other objects only, as the served model was trained "
        "(models/metric/lmnn.h); *paper* = all pairs (002 §2.1).\n\n";
  md << "| task | rows | positives | objects | LMNN pairs | LMNN 5-NN | LMNN, shipped lambda | Euclidean 5-NN | most relevant features (LMNN weight) |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [task, k] : report["knn"].items()) {
    if (k.contains("error")) {
      md << "| " << task << " | " << k.value("rows", 0) << " | " << k.value("positives", 0) << " | "
         << k.value("objects", 0) << " | | not evaluated: " << k["error"].get<std::string>() << " | | | |\n";
      continue;
    }
    std::vector<std::string> top;
    for (const Json& w : k["top_weights"]) {
      top.push_back(absl::StrFormat("%s (%.2f)", w["feature"].get<std::string>(), w["weight_mean"].get<double>()));
    }
    const std::string shrunk =
        k.contains("shrunk_mean")
            ? absl::StrFormat("%.3f ± %.3f (lambda %g)", k["shrunk_mean"].get<double>(), k["shrunk_sd"].get<double>(),
                              k.value("shipped_lmnn_shrinkage", 0.0))
            : std::string("—");
    md << absl::StrFormat("| %s | %d | %d | %d | %s | %.3f ± %.3f | %s | %.3f ± %.3f | %s |\n", task, k["rows"].get<int>(),
                          k["positives"].get<int>(), k["objects"].get<int>(),
                          k.value("lmnn_cross_group", false) ? "cross-object" : "paper", k["lmnn_mean"].get<double>(),
                          k["lmnn_sd"].get<double>(), shrunk, k["euclidean_mean"].get<double>(), k["euclidean_sd"].get<double>(),
                          absl::StrJoin(top, ", "));
  }
  md << "\n";
  }

  if (report.contains("gp")) {
    const Json& gp = report["gp"];
    md << "## 2. GP success classifier on held-out objects (" << gp.value("splits", 0)
       << " splits by object, paper 003 Tables 5.1, 5.2)\n\n";
    if (gp.contains("error")) {
      md << "Not evaluated: " << gp["error"].get<std::string>() << "\n\n";
    } else {
      md << gp["rows"] << " grasps, " << gp["positives"] << " held in the shake test.\n\n"
         << "| selection | metrics | PCA components | AUC | FPR | TPR | metrics selected (split 1) | fit time |\n"
            "|---|---|---|---|---|---|---|---|\n";
      for (const Json& v : gp["variants"]) {
        std::vector<std::string> names = v["selected_first_split"].get<std::vector<std::string>>();
        if (!v["ttest_selection"].get<bool>()) names = {"(all)"};
        md << absl::StrFormat("| %s | %d | %d | %.3f ± %.3f | %.3f | %.3f | %s | %.1f s |\n",
                              v["ttest_selection"].get<bool>() ? "t-test" : "none", v["num_selected"].get<int>(),
                              v["num_components"].get<int>(), v["auc_mean"].get<double>(), v["auc_sd"].get<double>(),
                              v["false_positive_rate"].get<double>(), v["true_positive_rate"].get<double>(),
                              absl::StrJoin(names, ", "), v["fit_seconds"].get<double>());
      }
      if (const Json* best = BestGpVariant(gp); best != nullptr) {
        md << "\nBest: " << VariantName(*best) << absl::StrFormat(", AUC %.3f.", (*best)["auc_mean"].get<double>());
      }
      md << "\n\n";
    }
  }

  if (report.contains("served") && !report["served"].empty()) ServedModels(report["served"], md);

  md << "## 3. Top grasps of ScoreGrasps, shake-tested on the true meshes and judged by the teacher\n\n"
     << "Per cloud and task: *task-aware (order)* = ScoreGrasps with the task in that order (kde = KDE "
        "log-likelihood, combined = Borda of KDE and P(success) ranks, p = P(success), rank = the model's "
        "within-object success ranker, combined-rank = Borda of KDE and ranker ranks, weighted per task by the model, "
        "and the server default), "
        "*geometric* = ScoreGrasps without a task (geometric order), *random* = collision-free candidates drawn at random (seeded). Success = mean "
        "fraction of trials held; held = success rate >= threshold; an empty answer counts as a failure.\n\n"
     << "| task | method | clouds | answered | top-1 success | top-1 held | top-" << c["top"]
     << " success | top-1 satisfied | top-" << c["top"] << " satisfied | top-1 held and satisfied |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [task, per_method] : report["shake"].items()) {
    for (const std::string& m : MethodsOf(report)) {
      if (!per_method.contains(m)) continue;
      const Json& t = per_method[m];
      md << "| " << task << " | " << MethodLabel(m) << " | " << t["clouds"] << " | " << t["answered"] << " | "
         << Pct(t, "top1_success") << " | " << Pct(t, "top1_held") << " | " << Pct(t, "topk_success") << " | "
         << Pct(t, "top1_satisfied") << " | " << Pct(t, "topk_satisfied") << " | "
         << Pct(t, "top1_success_and_satisfied") << " |\n";
    }
  }
  if (report.contains("shake_pooled") && !report["shake_pooled"].empty()) {
    md << "\nPooled over every (cloud, task) pair; *over answered* leaves the empty answers out. In brackets: 95 % "
          "interval of the cluster bootstrap over objects (see the paired differences below).\n\n"
       << "| method | pairs | answered | top-1 success | top-1 success over answered | top-1 held | top-1 satisfied |\n"
       << "|---|---|---|---|---|---|---|\n";
    for (const std::string& m : MethodsOf(report)) {
      if (!report["shake_pooled"].contains(m)) continue;
      const Json& t = report["shake_pooled"][m];
      md << "| " << MethodLabel(m) << " | " << t["clouds"] << " | " << t["answered"] << " | " << Pct(t, "top1_success")
         << Interval(t, "ci95", "top1_success") << " | " << Pct(t, "top1_success_answered") << " | "
         << Pct(t, "top1_held") << " | " << Pct(t, "top1_satisfied") << Interval(t, "ci95", "top1_satisfied") << " |\n";
    }
    PairedDifferences(report, md);
    SatisfiablePairs(report, md);
    AchievablePairs(report, md);
    WithinCloud(report, md);
  }
  md << "\n";
  Outcomes(report, md);

  if (!report["real"].empty()) {
    md << "## 4. Real clouds, shake-tested on a reconstruction from the cloud\n\n"
       << "Reconstruction: the cloud with its table plane removed, 3 mm voxels, as a `"
       << c["reconstruction"].get<std::string>()
       << "` object (a convex hull closes the unseen back of the object; it cannot represent a handle's hole). No "
          "part labels, so no teacher judgement.\n\n"
       << "| cloud | task | method | grasps | top-1 success | top-" << c["top"] << " success |\n|---|---|---|---|---|---|\n";
    for (const Json& r : report["real"]) {
      const std::string name = std::filesystem::path(r["cloud"].get<std::string>()).filename().string();
      for (const auto& [task, per_method] : r["tasks"].items()) {
        for (const std::string& m : MethodsOf(report)) {
          if (!per_method.contains(m)) continue;
          const Json& t = per_method[m];
          md << "| " << name << " | " << task << " | " << MethodLabel(m) << " | " << t["grasps"].size() << " | "
             << Pct(t, "top1_success") << " | " << Pct(t, "topk_success") << " |\n";
        }
      }
    }
    md << "\n";
  }
  Targets(report, md);
  return md.str();
}

absl::Status WriteEvalReport(const Json& report, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return absl::InternalError(absl::StrCat("cannot create '", dir, "': ", ec.message()));
  const std::filesystem::path root(dir);
  {
    std::ofstream json(root / "report.json");
    json << report.dump(1) << "\n";
    if (!json) return absl::InternalError(absl::StrCat("cannot write ", (root / "report.json").string()));
  }
  {
    std::ofstream md(root / "report.md");
    md << EvalSummaryMarkdown(report);
    if (!md) return absl::InternalError(absl::StrCat("cannot write ", (root / "report.md").string()));
  }
  return Plots(report, root);
}

std::string PointsWithInterval(const Json& ci) {
  if (!ci.is_object()) return "—";
  return absl::StrFormat("%+.1f (%+.1f to %+.1f)", 100.0 * ci["mean"].get<double>(), 100.0 * ci["lo"].get<double>(),
                         100.0 * ci["hi"].get<double>());
}

}  // namespace graspd::client
