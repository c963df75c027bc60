#pragma once
// The seam between graspd and the learned task models (models/, next issue). The service asks
// a ModelRegistry for the model of a task; a TaskModel turns the geometric pipeline's result
// (features and metrics of every collision-free candidate) into task-aware scores.
//
// For now only EmptyModelRegistry exists: no task is loaded, ListTasks is empty, a request for
// any non-empty task is NOT_FOUND, and responses list the task-aware scores as absent.
//
// Thread safety: every method is const and must be safe to call from many threads at once;
// a registry may swap models internally (hence shared_ptr handles).

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "grasp/pipeline.h"
#include "models/task/explanation.h"

namespace graspd::server {

/// Lifecycle state of a task model (mirrors grasp.v1.TaskModelStatus).
enum class TaskModelState { kLoading, kServing, kFailed, kUnloading };

/// What ListTasks reports about one task. Copyable value.
struct TaskInfo {
  std::string task;
  std::string version;
  TaskModelState state = TaskModelState::kServing;
  std::string status_message;
  std::map<std::string, std::string> metadata;
  std::map<std::string, double> training_metrics;
  std::vector<std::string> feature_names;
  std::string gripper;
  std::string model_path;
  /// The task filter (models/task/task_predictor.h step 6): accepted iff at least
  /// knn_min_positive of the knn_k nearest demonstrations are positive (0 = a majority).
  /// knn_k = 0: not a k-NN filter, or unknown.
  int knn_k = 0;
  int knn_min_positive = 0;
  /// GRASP_ORDER_COMBINED_RANK: weight of the KDE rank against the ranker's rank, in [0, 1]
  /// (models/task/task_model.h). 0.5 = the plain Borda count.
  double rank_kde_weight = 0.5;
};

/// Task-aware scores of one candidate; unset = not computed by this model.
struct TaskScores {
  std::optional<double> knn_vote;
  std::optional<double> kde_log_likelihood;
  std::optional<double> p_success;
  std::optional<double> p_success_variance;
  std::optional<double> success_rank;  ///< within-object ranker score (models with a ranker)
  bool accepted = true;   ///< passed the task filter (k-NN vote)
  double rank_key = 0.0;  ///< order of the answer among accepted grasps, higher first
};

/// One loaded, immutable task model.
class TaskModel {
 public:
  virtual ~TaskModel() = default;
  virtual const TaskInfo& info() const = 0;
  /// Scores every grasp of `plan` (rows of plan.features / plan.metrics). The service plans
  /// with max_grasps = 0 and features + metrics on, so every collision-free candidate is here.
  /// Returns one entry per plan.grasps element.
  virtual absl::StatusOr<std::vector<TaskScores>> Score(const grasp::PlanResult& plan) const = 0;
  /// Same for EvaluateGrasps (rows of result.features / result.metrics).
  virtual absl::StatusOr<std::vector<TaskScores>> Score(const grasp::EvaluateResult& result) const = 0;
  /// The rows of `features` (ascending) whose quality metrics Score will read; the service
  /// computes metrics only for those (grasp::PlanOptions::metric_rows). Default: every row.
  virtual absl::StatusOr<std::vector<int>> MetricRows(const Eigen::MatrixXd& features) const {
    std::vector<int> rows(static_cast<std::size_t>(features.rows()));
    for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<int>(i);
    return rows;
  }
  /// The model to score a cloud without colour with. Its rgb-derived feature columns
  /// (grasp::FeatureGroup::from_rgb) are all zeros then, which a model trained on coloured clouds
  /// reads as evidence (models/task/feature_subset.h). Default: this model.
  virtual const TaskModel& ForCloudWithoutColour() const { return *this; }
  /// The feature groups this model leaves out of its distances; empty for a full model.
  virtual const std::vector<std::string>& IgnoredFeatureGroups() const {
    static const std::vector<std::string> kNone;
    return kNone;
  }
  /// Explanations (models/task/explanation.h) of the feature rows `rows` of `features`, with
  /// `top_features` contributions each. Default: UNIMPLEMENTED (a model without demonstrations).
  virtual absl::StatusOr<std::vector<models::GraspExplanation>> Explain(const Eigen::MatrixXd& features,
                                                                        const std::vector<int>& rows,
                                                                        int top_features) const {
    (void)features, (void)rows, (void)top_features;
    return absl::UnimplementedError(absl::StrCat("task model '", info().task, "' cannot explain its scores"));
  }
};

class ModelRegistry {
 public:
  virtual ~ModelRegistry() = default;
  /// Every known task (serving or not), sorted by name.
  virtual std::vector<TaskInfo> ListTasks() const = 0;
  /// The serving model of `task`, or nullptr when it is not loaded.
  virtual std::shared_ptr<const TaskModel> Find(const std::string& task) const = 0;
};

/// No task models. Used until models/ provides a repository-backed registry.
class EmptyModelRegistry final : public ModelRegistry {
 public:
  std::vector<TaskInfo> ListTasks() const override { return {}; }
  std::shared_ptr<const TaskModel> Find(const std::string&) const override { return nullptr; }
};

}  // namespace graspd::server
