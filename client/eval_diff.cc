#include "client/eval_diff.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/commands.h"
#include "client/eval_report.h"
#include "models/eval/bootstrap.h"

namespace graspd::client {
namespace {

using Json = nlohmann::json;

// The top-1 outcome of one (cloud, task) pair under one method.
struct Top1 {
  double success = 0.0;    ///< mean fraction of trials held (0 for an empty answer)
  double satisfied = 0.0;  ///< teacher: 1 = the task constraint holds
  double both = 0.0;       ///< held (success >= threshold) and satisfied
};

struct Pair {
  std::string task;
  std::string object;
};

std::optional<Json> ReadReport(const std::string& path, std::ostream& err) {
  std::filesystem::path p(path);
  if (std::filesystem::is_directory(p)) p /= "report.json";
  std::ifstream in(p);
  if (!in) {
    err << "graspctl eval-diff: cannot read " << p.string() << "\n";
    return std::nullopt;
  }
  Json j = Json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object() || !j.contains("clouds") || !j["clouds"].is_array()) {
    err << "graspctl eval-diff: " << p.string() << " is not a graspctl eval report (no \"clouds\" array)\n";
    return std::nullopt;
  }
  return j;
}

// key "object/v<view>/task" -> top-1 outcome, for every pair the report answered `method` for.
std::map<std::string, Top1> Top1Of(const Json& report, const std::string& method, std::map<std::string, Pair>* pairs) {
  double threshold = 0.5;
  if (report.contains("config") && report["config"].contains("success_threshold")) {
    threshold = report["config"]["success_threshold"].get<double>();
  }
  std::map<std::string, Top1> out;
  for (const Json& cloud : report["clouds"]) {
    if (!cloud.contains("tasks") || !cloud["tasks"].is_object()) continue;
    const std::string object = cloud.value("object", std::string("?"));
    const std::string view = cloud.contains("view") ? cloud["view"].dump() : std::string("?");
    for (const auto& [task, methods] : cloud["tasks"].items()) {
      if (!methods.contains(method) || !methods[method].is_array()) continue;
      const Json& grasps = methods[method];
      Top1 t;
      if (!grasps.empty()) {
        t.success = grasps.front().value("success_rate", 0.0);
        t.satisfied = grasps.front().value("satisfied", false) ? 1.0 : 0.0;
        t.both = t.satisfied > 0.0 && t.success >= threshold ? 1.0 : 0.0;
      }
      const std::string key = absl::StrCat(object, "/v", view, "/", task);
      out[key] = t;
      (*pairs)[key] = Pair{task, object};
    }
  }
  return out;
}

struct Measure {
  const char* name;
  double Top1::*field;
};
constexpr Measure kMeasures[] = {{"top1_success", &Top1::success},
                                 {"top1_satisfied", &Top1::satisfied},
                                 {"top1_success_and_satisfied", &Top1::both}};

// A's and B's means and the bootstrap interval of B - A over `keys`.
Json Compare(const std::vector<std::string>& keys, const std::map<std::string, Top1>& a,
             const std::map<std::string, Top1>& b, const std::map<std::string, Pair>& pairs,
             const models::BootstrapOptions& options) {
  std::map<std::string, int> object_ids;
  std::vector<int> groups;
  for (const std::string& k : keys) {
    groups.push_back(object_ids.emplace(pairs.at(k).object, static_cast<int>(object_ids.size())).first->second);
  }
  Json j = {{"pairs", keys.size()}, {"objects", object_ids.size()}};
  for (const Measure& m : kMeasures) {
    std::vector<double> difference;
    double sum_a = 0.0, sum_b = 0.0;
    for (const std::string& k : keys) {
      const double va = a.at(k).*m.field, vb = b.at(k).*m.field;
      sum_a += va;
      sum_b += vb;
      difference.push_back(vb - va);
    }
    const double n = static_cast<double>(keys.size());
    absl::StatusOr<models::MeanInterval> ci = models::ClusterBootstrapMean(difference, groups, options);
    j[m.name] = {{"a", sum_a / n}, {"b", sum_b / n}};
    if (ci.ok()) j[m.name]["b_minus_a"] = {{"mean", ci->mean}, {"lo", ci->lo}, {"hi", ci->hi}};
  }
  return j;
}

std::string Cells(const Json& m) {
  return absl::StrFormat("%.1f %% | %.1f %% | ", 100.0 * m["a"].get<double>(), 100.0 * m["b"].get<double>()) +
         PointsWithInterval(m["b_minus_a"]);
}

}  // namespace

int RunEvalDiff(const EvalDiffArgs& args, std::ostream& out, std::ostream& err) {
  const std::optional<Json> a = ReadReport(args.a, err);
  if (!a) return kLocalError;
  const std::optional<Json> b = ReadReport(args.b, err);
  if (!b) return kLocalError;
  const std::string& method_b = args.method_b.empty() ? args.method : args.method_b;
  std::map<std::string, Pair> pairs;
  const std::map<std::string, Top1> top_a = Top1Of(*a, args.method, &pairs);
  const std::map<std::string, Top1> top_b = Top1Of(*b, method_b, &pairs);
  if (top_a.empty() || top_b.empty()) {
    err << "graspctl eval-diff: method '" << (top_a.empty() ? args.method : method_b) << "' has no answers in "
        << (top_a.empty() ? args.a : args.b) << " (see its config.methods)\n";
    return kLocalError;
  }
  std::vector<std::string> only;
  for (const auto& [key, t] : top_a) {
    if (!top_b.count(key)) only.push_back(absl::StrCat(key, " (only in A)"));
  }
  for (const auto& [key, t] : top_b) {
    if (!top_a.count(key)) only.push_back(absl::StrCat(key, " (only in B)"));
  }
  if (!only.empty()) {
    err << "graspctl eval-diff: the reports cover different (cloud, task) pairs, e.g. " << only.front() << " ("
        << only.size() << " in all): compare evaluations of the same data and tasks\n";
    return kLocalError;
  }

  models::BootstrapOptions options;
  options.seed = args.seed;
  std::map<std::string, std::vector<std::string>> by_task;
  std::vector<std::string> all;
  for (const auto& [key, t] : top_a) {
    by_task[pairs.at(key).task].push_back(key);
    all.push_back(key);
  }
  Json result = {{"method", args.method}, {"method_b", method_b}, {"a", args.a}, {"b", args.b},
                 {"bootstrap_resamples", options.num_resamples}, {"seed", args.seed}};
  for (const auto& [task, keys] : by_task) result["tasks"][task] = Compare(keys, top_a, top_b, pairs, options);
  result["pooled"] = Compare(all, top_a, top_b, pairs, options);
  if (args.json) {
    out << result.dump(2) << "\n";
    return kOk;
  }
  out << "eval-diff: B - A for " << (method_b == args.method ? args.method : absl::StrCat(method_b, " (B) - ", args.method, " (A)")) << " over " << all.size() << " (cloud, task) pairs on "
      << result["pooled"]["objects"] << " objects\n  A: " << args.a << "\n  B: " << args.b
      << "\nIn brackets: 95 % interval of the cluster bootstrap over objects (" << options.num_resamples
      << " resamples); an interval that contains 0 is no measured difference.\n\n"
      << "| task | pairs | success A | success B | B - A (pp) | satisfied A | satisfied B | B - A (pp) | held and "
         "satisfied A | held and satisfied B | B - A (pp) |\n"
      << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  const auto row = [&](const std::string& name, const Json& j) {
    out << "| " << name << " | " << j["pairs"] << " | " << Cells(j["top1_success"]) << " | "
        << Cells(j["top1_satisfied"]) << " | " << Cells(j["top1_success_and_satisfied"]) << " |\n";
  };
  for (const auto& [task, j] : result["tasks"].items()) row(task, j);
  row("pooled", result["pooled"]);
  return kOk;
}

}  // namespace graspd::client
