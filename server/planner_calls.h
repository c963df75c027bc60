#pragma once
// The work of each GraspPlanner RPC once it has been validated: decode the cloud, run the core
// pipeline (grasp/pipeline.h), score with the task model, fill the response. Runs on a worker
// thread; transport-free apart from the generated message types, so tests can call it directly.

#include "absl/status/status.h"
#include "grasp/pipeline.h"
#include "grasp/v1/grasp_planner.pb.h"
#include "server/model_registry.h"
#include "server/validate.h"

namespace graspd::server {

/// Reason put in `absent_scores` when the server has no task model at all.
inline constexpr char kNoTaskModelsReason[] =
    "no task models loaded: task-aware scores (knn_vote, kde_log_likelihood, p_success) are absent";

/// Fills `response` (except timings.queue_ms / total_ms, which the caller owns).
/// `registry_empty` picks the absent-score reason for task-agnostic requests.
absl::Status RunScoreGrasps(const grasp::v1::ScoreGraspsRequest& request, const ValidatedScoreRequest& validated,
                            bool registry_empty, const grasp::StopCheck& stop,
                            grasp::v1::ScoreGraspsResponse* response);

absl::Status RunEvaluateGrasps(const grasp::v1::EvaluateGraspsRequest& request,
                               const ValidatedEvaluateRequest& validated, bool registry_empty,
                               const grasp::StopCheck& stop, grasp::v1::EvaluateGraspsResponse* response);

}  // namespace graspd::server
