#pragma once
// A ModelRegistry over a model directory (DESIGN.md "Model repository"):
//   <root>/<task>/<version>/model.pb     version = a non-negative integer directory name
// Every task directory is loaded; the highest version that loads and validates is served.
// Validation: the file parses (server/task_model_file.h), its numbers are consistent
// (models::TaskPredictor::Create), its task name equals the directory name, its feature names,
// metric names and FPFH codebook size equal the running feature extractor's
// (ModelRepositoryOptions), and a warm-up prediction gives finite scores.
// A version that fails is logged (spdlog warn) with the reason and skipped:
//   - a lower version that loads is served instead; status_message names the rejected version;
//   - no version loads: the task is listed with state kFailed and the reason, Find() = nullptr.
// Other tasks are unaffected. ReloadAll / LoadTask swap in a new model only after it has been
// validated and warmed; a failed reload keeps the serving model (status_message says why).
//
// Thread safety: every method may be called from many threads; Find() returns a shared_ptr so
// a swapped-out model lives until its last request finishes.

#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/task/task_predictor.h"
#include "server/model_registry.h"

namespace graspd::server {

struct ModelRepositoryOptions {
  std::string root = "models/zoo";
  /// What the running feature extractor produces; a model must match exactly. Defaults:
  /// grasp::FeatureNames(), grasp::QualityMetricNames(), grasp::layout::kFpfhWords.
  /// Empty vectors / fpfh_words = 0 disable the respective check (tests only).
  std::vector<std::string> feature_names;
  std::vector<std::string> metric_names;
  int fpfh_words = 0;
  /// true: the GP scores every candidate; false: only those the k-NN filter accepts (rejected
  /// grasps then have no p_success). DESIGN.md orders filter -> rank -> score.
  bool gp_scores_rejected = false;
  /// > 0: the GP scores at most this many grasps per request, the best by KDE rank (the GP
  /// variance costs O(g^2) per grasp for g GP training points); others have no p_success.
  int gp_max_scored = 0;

  /// Options with the extractor's names and codebook size filled in.
  static ModelRepositoryOptions ForFeatureExtractor(const std::string& root);
};

/// One validated, immutable task model.
class RepositoryTaskModel final : public TaskModel {
 public:
  /// `without_colour`: the restriction used for clouds without colour (null: this model);
  /// `ignored_groups`: the feature groups this model leaves out (for a restriction).
  RepositoryTaskModel(TaskInfo info, models::TaskPredictor predictor, const models::PredictOptions& predict_options,
                      std::shared_ptr<const RepositoryTaskModel> without_colour = nullptr,
                      std::vector<std::string> ignored_groups = {});

  const TaskInfo& info() const override { return info_; }
  /// accepted = k-NN label 1; rank_key = KDE log-likelihood (Eq. 1); p_success / variance
  /// absent for rejected grasps unless gp_scores_rejected, beyond gp_max_scored, and when the
  /// plan has no metrics.
  /// FAILED_PRECONDITION when the plan has grasps but no feature matrix.
  absl::StatusOr<std::vector<TaskScores>> Score(const grasp::PlanResult& plan) const override;
  absl::StatusOr<std::vector<TaskScores>> Score(const grasp::EvaluateResult& result) const override;
  /// The k-NN filter and KDE on the features alone, then the rows the GP will score
  /// (models::TaskPredictor::GpRows with this model's prediction options); none without a GP.
  absl::StatusOr<std::vector<int>> MetricRows(const Eigen::MatrixXd& features) const override;
  /// models::ExplainGrasps on the given feature rows.
  absl::StatusOr<std::vector<models::GraspExplanation>> Explain(const Eigen::MatrixXd& features,
                                                                const std::vector<int>& rows,
                                                                int top_features) const override;

  /// The restriction of this model without its rgb-derived feature columns (built at load).
  const TaskModel& ForCloudWithoutColour() const override { return without_colour_ ? *without_colour_ : *this; }
  const std::vector<std::string>& IgnoredFeatureGroups() const override { return ignored_groups_; }

  const models::TaskPredictor& predictor() const { return predictor_; }
  /// words x 33 FPFH codebook the model's features were computed with; 0 rows = the default
  /// codebook (grasp::FpfhCodebook::Default()). The caller plans with it for this task.
  const Eigen::MatrixXd& fpfh_codebook() const { return predictor_.model().fpfh_codebook; }

 private:
  absl::StatusOr<std::vector<TaskScores>> ScoreRows(const Eigen::MatrixXd& features, const Eigen::MatrixXd& metrics,
                                                    const std::vector<int>& rows) const;
  TaskInfo info_;
  models::TaskPredictor predictor_;
  models::PredictOptions predict_options_;
  std::shared_ptr<const RepositoryTaskModel> without_colour_;
  std::vector<std::string> ignored_groups_;
};

/// Loads, validates and warms one model file as `task` / `version` (see the header comment).
absl::StatusOr<std::shared_ptr<const RepositoryTaskModel>> LoadRepositoryTaskModel(
    const std::string& path, const std::string& task, const std::string& version,
    const ModelRepositoryOptions& options);

class ModelRepository final : public ModelRegistry {
 public:
  /// Loads every task under options.root. NOT_FOUND if the root is not a directory; per-task
  /// failures do not fail Open (they show in ListTasks).
  static absl::StatusOr<std::unique_ptr<ModelRepository>> Open(const ModelRepositoryOptions& options);

  std::vector<TaskInfo> ListTasks() const override;
  std::shared_ptr<const TaskModel> Find(const std::string& task) const override;
  /// Same as Find, with the concrete type (FPFH codebook, predictor).
  std::shared_ptr<const RepositoryTaskModel> FindModel(const std::string& task) const;

  /// Rescans the root: loads tasks that are new or whose highest version / file changed; drops
  /// tasks whose directory is gone. OK when every task serves; otherwise the failures, joined.
  absl::Status ReloadAll();
  /// (Re)loads one task: `version` empty = highest that loads, else exactly that version.
  absl::Status LoadTask(const std::string& task, const std::string& version = "");
  /// Stops serving `task`; NOT_FOUND if it is not known.
  absl::Status UnloadTask(const std::string& task);

  const ModelRepositoryOptions& options() const { return options_; }

 private:
  struct Entry {
    TaskInfo info;
    std::shared_ptr<const RepositoryTaskModel> model;  // nullptr when FAILED
    std::filesystem::file_time_type mtime{};
  };
  explicit ModelRepository(ModelRepositoryOptions options) : options_(std::move(options)) {}
  // Loads `task` (all versions, highest first, or only `version`) into *entry. `previous` is
  // the current entry (kept serving on failure) or nullptr. Returns the load error, if any.
  absl::Status LoadEntry(const std::string& task, const std::string& version, const Entry* previous,
                         Entry* entry) const;
  void Store(const std::string& task, Entry entry);

  ModelRepositoryOptions options_;
  mutable std::mutex mutex_;   // guards entries_
  std::mutex reload_mutex_;    // serializes ReloadAll / LoadTask / UnloadTask
  std::map<std::string, Entry> entries_;
};

}  // namespace graspd::server
