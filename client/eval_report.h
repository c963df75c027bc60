#pragma once
// The report of `graspctl eval` (client/eval_command.h): report.json (everything measured, per
// grasp), report.md (the tables and the targets of issue 5) and PNG plots (OpenCV):
//   knn.png              LMNN vs Euclidean 5-NN accuracy per task (held-out objects)
//   gp_roc.png           ROC curves of the GP variants (pooled held-out predictions)
//   shake_top1.png       top-1 shake-test success per task: task-aware vs geometric vs random
//   satisfaction_top1.png  top-1 teacher-judged task-constraint satisfaction, same grouping
#include <string>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"

namespace graspd::client {

/// Signed percentage points of a {mean, lo, hi} interval of fractions, e.g. "+2.3 (-4.1 to +8.0)";
/// "—" when `ci` is not an object (no interval was measured).
std::string PointsWithInterval(const nlohmann::json& ci);

/// The markdown tables of a report (what report.md holds).
std::string EvalSummaryMarkdown(const nlohmann::json& report);

/// Creates `dir` and writes report.json, report.md and the plots.
absl::Status WriteEvalReport(const nlohmann::json& report, const std::string& dir);

}  // namespace graspd::client
