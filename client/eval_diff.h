#pragma once
// graspctl eval-diff: is one evaluation's answer better than another's, or within the noise?
//
//   graspctl eval-diff --a REPORT_A --b REPORT_B [--method task:combined] [--method-b M] [--seed 1] [--json]
//
// REPORT_A / REPORT_B are graspctl eval report directories (or their report.json), run on the
// same held-out clouds (e.g. the shipped zoo and a regenerated one, or two builds). For every
// (cloud, task) pair both answered the method for, it takes the top-1 grasp's shake-test success
// rate, teacher satisfaction and held-and-satisfied (0 for an empty answer, as the report does),
// and prints per task and pooled: A's and B's means and the paired difference B - A with its
// 95 % interval of the cluster bootstrap over objects (models/eval/bootstrap.h). Pairs that one
// report has and the other lacks are refused (different data or tasks): a paired comparison
// needs the same pairs. --method-b compares another method of B (B may be A: e.g. a validated
// order against the same order unvalidated, task:combined+validated vs task:combined).

#include <cstdint>
#include <ostream>
#include <string>

namespace graspd::client {

struct EvalDiffArgs {
  std::string a, b;                       ///< report directories or report.json files
  std::string method = "task:combined";   ///< a method of both reports (config.methods)
  std::string method_b;                   ///< non-empty: B's method (else `method`)
  std::uint64_t seed = 1;                 ///< bootstrap seed
  bool json = false;                      ///< print JSON instead of markdown
};

/// kOk, or kLocalError with the reason on `err` (unreadable report, missing method, pairs that differ).
int RunEvalDiff(const EvalDiffArgs& args, std::ostream& out, std::ostream& err);

}  // namespace graspd::client
