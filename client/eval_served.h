#pragma once
// graspctl eval --models DIR: the served models themselves on the held-out labelled grasps.
// Sections 1 and 2 of the report refit LMNN and the GP on splits of the held-out objects (the
// papers' protocol); this one reads each served task's model file from DIR/<task>/<version>/
// (the version ListTasks reports; the file's data_hash must equal the served one) and predicts
// every labelled grasp of the held-out set (grasps.csv's features and metrics), so it measures
// the models graspd answers with on objects they never saw:
//   - the k-NN filter against the teacher's task labels (rows where the task applies):
//     accuracy, how many it accepts, and the share of the accepted that are task-positive;
//   - the GP's P(success) against the shake-test labels (every row): AUC, with a 95 % interval
//     of the cluster bootstrap over objects (models/eval/bootstrap.h).
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "client/eval_data.h"

namespace graspd::client {

/// Per task: {"version", "rows", "filter_accuracy", "accepted", "accepted_positive_share",
/// "gp_auc": {"mean", "lo", "hi"}} or {"error": reason} (file missing, different data_hash,
/// columns that do not match).
nlohmann::json ServedModelsOnHeldOut(const EvalDataset& data, const nlohmann::json& served_models,
                                     const std::string& models_dir, std::uint64_t seed);

}  // namespace graspd::client
