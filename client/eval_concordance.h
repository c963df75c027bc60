#pragma once
// Does a score order the grasps of one cloud the way the shake test does?
//
// The held-out GP AUC of report section 2b pools the grasps of every object, so it also rewards
// telling an easy object from a hard one, which no ranking of one cloud's candidates can use.
// Top-1 success depends only on the order within a cloud. For each (cloud, task) pair of an eval
// report's clouds[] records this takes the distinct grasps of its task-aware answers (methods
// "task:..."), and for each score they carry, every two grasps with different shake-test success
// rates: concordant when the score ranks the better-held grasp higher, discordant when lower,
// tied when equal. Concordance = (concordant + ties / 2) / pairs, Harrell's C within strata (a
// stratified AUC): the chance that of two grasps of one cloud the one that held more often has
// the higher score; 0.5 is a coin.
#include <nlohmann/json.hpp>

namespace graspd::client {

/// Scores read from each grasp record, when present.
inline constexpr const char* kConcordanceScores[] = {"p_success", "success_rank", "kde_log_likelihood",
                                                     "geometric_score", "validated_success_rate"};

/// clouds: report["clouds"]. Per score with at least one pair: {"pairs", "concordant",
/// "discordant", "ties", "concordance", "groups"} (groups = (cloud, task) pairs that gave one).
nlohmann::json WithinCloudConcordance(const nlohmann::json& clouds);

}  // namespace graspd::client
