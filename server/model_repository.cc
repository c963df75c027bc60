#include "server/model_repository.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "grasp/features/feature_extractor.h"
#include "grasp/features/feature_layout.h"
#include "grasp/metrics/quality_metrics.h"
#include "models/task/feature_subset.h"
#include "server/task_model_file.h"
#include "spdlog/spdlog.h"

namespace graspd::server {
namespace fs = std::filesystem;
namespace {

constexpr char kModelFile[] = "model.pb";

bool IsVersionName(const std::string& name) {
  return !name.empty() && name.size() <= 18 && std::all_of(name.begin(), name.end(), [](char c) {
    return c >= '0' && c <= '9';
  });
}

// Integer-named subdirectories of `task_dir`, highest version first.
std::vector<std::string> Versions(const fs::path& task_dir) {
  std::vector<std::pair<long long, std::string>> found;
  std::error_code ec;
  for (fs::directory_iterator it(task_dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (it->is_directory(ec) && IsVersionName(name)) found.push_back({std::stoll(name), name});
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<std::string> out;
  for (auto& [v, name] : found) out.push_back(std::move(name));
  return out;
}

absl::Status CheckNames(const std::vector<std::string>& model, const std::vector<std::string>& extractor,
                        const char* what) {
  if (extractor.empty()) return absl::OkStatus();
  if (model.size() != extractor.size()) {
    return absl::FailedPreconditionError(absl::StrCat("the model has ", model.size(), " ", what,
                                                      ", the feature extractor produces ", extractor.size()));
  }
  for (std::size_t i = 0; i < model.size(); ++i) {
    if (model[i] != extractor[i]) {
      return absl::FailedPreconditionError(absl::StrCat(what, " column ", i, " is '", model[i],
                                                        "' in the model, '", extractor[i], "' in the extractor"));
    }
  }
  return absl::OkStatus();
}

TaskInfo InfoFor(const models::TrainedTaskModel& m, const std::string& task, const std::string& version,
                 const std::string& path) {
  TaskInfo info;
  info.task = task;
  info.version = version;
  info.state = TaskModelState::kServing;
  info.feature_names = m.feature_names;
  info.gripper = m.gripper;
  info.model_path = path;
  info.knn_k = m.knn_k;
  info.knn_min_positive = m.knn_min_positive;
  info.training_metrics = m.training_metrics;
  info.metadata["created_time"] = m.created_time;
  info.metadata["data_hash"] = m.data_hash;
  info.metadata["format_version"] = absl::StrCat(m.format_version);
  info.metadata["num_demonstrations"] = absl::StrCat(m.demonstrations.rows());
  info.metadata["has_gp"] = m.has_gp() ? "true" : "false";
  info.metadata["has_ranker"] = m.has_ranker() ? "true" : "false";
  if (m.has_ranker()) {
    info.rank_kde_weight = m.rank_kde_weight;
    info.metadata["rank_kde_weight"] = absl::StrCat(m.rank_kde_weight);
  }
  for (const auto& [k, v] : m.training_options) info.metadata["option." + k] = v;
  return info;
}

// The restriction of `model` for clouds without colour (models/task/feature_subset.h): every
// column of an rgb-derived group (grasp::FeatureGroup::from_rgb) leaves the metric. Null when the
// model has no such column, or (logged) when nothing would be left to compare.
std::shared_ptr<const RepositoryTaskModel> WithoutColourVariant(const models::TrainedTaskModel& model,
                                                                const TaskInfo& info,
                                                                const models::PredictOptions& predict_options) {
  std::vector<int> columns;
  std::vector<std::string> groups;
  for (std::size_t d = 0; d < model.feature_names.size(); ++d) {
    const grasp::FeatureGroup* g = grasp::FeatureGroupOf(model.feature_names[d]);
    if (g == nullptr || !g->from_rgb) continue;
    columns.push_back(static_cast<int>(d));
    if (groups.empty() || groups.back() != g->name) groups.push_back(g->name);
  }
  if (columns.empty()) return nullptr;
  absl::StatusOr<models::TrainedTaskModel> restricted = models::WithoutFeatureColumns(model, columns);
  absl::StatusOr<models::TaskPredictor> predictor =
      restricted.ok() ? models::TaskPredictor::Create(*restricted) : absl::StatusOr<models::TaskPredictor>(restricted.status());
  if (!predictor.ok()) {
    spdlog::warn("task '{}' version {}: clouds without colour use the full model: {}", info.task, info.version,
                 predictor.status().ToString());
    return nullptr;
  }
  return std::make_shared<const RepositoryTaskModel>(info, *std::move(predictor), predict_options, nullptr,
                                                     std::move(groups));
}

}  // namespace

ModelRepositoryOptions ModelRepositoryOptions::ForFeatureExtractor(const std::string& root) {
  ModelRepositoryOptions o;
  o.root = root;
  o.feature_names = grasp::FeatureNames();
  o.metric_names = grasp::QualityMetricNames();
  o.fpfh_words = grasp::layout::kFpfhWords;
  return o;
}

// ---- RepositoryTaskModel ----

RepositoryTaskModel::RepositoryTaskModel(TaskInfo info, models::TaskPredictor predictor,
                                         const models::PredictOptions& predict_options,
                                         std::shared_ptr<const RepositoryTaskModel> without_colour,
                                         std::vector<std::string> ignored_groups)
    : info_(std::move(info)),
      predictor_(std::move(predictor)),
      predict_options_(predict_options),
      without_colour_(std::move(without_colour)),
      ignored_groups_(std::move(ignored_groups)) {}

absl::StatusOr<std::vector<TaskScores>> RepositoryTaskModel::ScoreRows(const Eigen::MatrixXd& features,
                                                                       const Eigen::MatrixXd& metrics,
                                                                       const std::vector<int>& rows) const {
  std::vector<TaskScores> out(rows.size());
  if (rows.empty()) return out;
  if (features.rows() == 0) {
    return absl::FailedPreconditionError(absl::StrCat("task '", info_.task, "': ", rows.size(),
                                                      " grasps but no feature rows (features were not computed)"));
  }
  absl::StatusOr<models::TaskPredictionBatch> batch = predictor_.Predict(features, metrics, predict_options_);
  if (!batch.ok()) return batch.status();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const int r = rows[i];
    if (r < 0 || r >= features.rows()) {
      return absl::InternalError(absl::StrCat("task '", info_.task, "': grasp ", i, " refers to feature row ", r,
                                              " of ", features.rows()));
    }
    TaskScores& s = out[i];
    s.knn_vote = batch->knn_vote[r];
    s.kde_log_likelihood = batch->kde_log_likelihood[r];
    s.accepted = batch->knn_label[r] == 1;
    s.rank_key = batch->kde_log_likelihood[r];
    if (batch->has_gp && !std::isnan(batch->p_success[r])) {
      s.p_success = batch->p_success[r];
      s.p_success_variance = batch->latent_variance[r];
      if (!std::isnan(batch->success_rank[r])) s.success_rank = batch->success_rank[r];
    }
  }
  return out;
}

absl::StatusOr<std::vector<int>> RepositoryTaskModel::MetricRows(const Eigen::MatrixXd& features) const {
  if (!predictor_.has_gp()) return std::vector<int>();
  absl::StatusOr<models::TaskPredictionBatch> filtered = predictor_.Predict(features, Eigen::MatrixXd(), predict_options_);
  if (!filtered.ok()) return filtered.status();
  return predictor_.GpRows(*filtered, predict_options_);
}

absl::StatusOr<std::vector<TaskScores>> RepositoryTaskModel::Score(const grasp::PlanResult& plan) const {
  std::vector<int> rows;
  rows.reserve(plan.grasps.size());
  for (const grasp::PlannedGrasp& g : plan.grasps) rows.push_back(g.row);
  return ScoreRows(plan.features, plan.metrics, rows);
}

absl::StatusOr<std::vector<TaskScores>> RepositoryTaskModel::Score(const grasp::EvaluateResult& result) const {
  std::vector<int> rows(static_cast<std::size_t>(result.features.rows()));
  for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<int>(i);
  if (rows.empty() && !result.reasons.empty()) {
    return ScoreRows(result.features, result.metrics, std::vector<int>(result.reasons.size(), 0));
  }
  return ScoreRows(result.features, result.metrics, rows);
}

absl::StatusOr<std::vector<models::GraspExplanation>> RepositoryTaskModel::Explain(const Eigen::MatrixXd& features,
                                                                                 const std::vector<int>& rows,
                                                                                 int top_features) const {
  Eigen::MatrixXd selected(static_cast<Eigen::Index>(rows.size()), features.cols());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (rows[i] < 0 || rows[i] >= features.rows()) {
      return absl::InternalError(absl::StrCat("task '", info_.task, "': explanation of feature row ", rows[i], " of ",
                                              features.rows()));
    }
    selected.row(static_cast<Eigen::Index>(i)) = features.row(rows[i]);
  }
  return models::ExplainGrasps(predictor_, selected, top_features);
}

// ---- loading ----

absl::StatusOr<std::shared_ptr<const RepositoryTaskModel>> LoadRepositoryTaskModel(
    const std::string& path, const std::string& task, const std::string& version,
    const ModelRepositoryOptions& options) {
  absl::StatusOr<models::TrainedTaskModel> model = LoadTaskModel(path);
  if (!model.ok()) return model.status();
  const auto fail = [&](const absl::Status& s) {
    return absl::Status(s.code(), absl::StrCat(path, ": ", s.message()));
  };
  if (model->task != task) {
    return fail(absl::FailedPreconditionError(
        absl::StrCat("the file is for task '", model->task, "', its directory says '", task, "'")));
  }
  if (absl::Status s = CheckNames(model->feature_names, options.feature_names, "features"); !s.ok()) return fail(s);
  if (model->has_gp()) {
    if (absl::Status s = CheckNames(model->metric_names, options.metric_names, "metrics"); !s.ok()) return fail(s);
  }
  if (options.fpfh_words > 0 && model->fpfh_codebook.rows() > 0 && model->fpfh_codebook.rows() != options.fpfh_words) {
    return fail(absl::FailedPreconditionError(absl::StrCat("the FPFH codebook has ", model->fpfh_codebook.rows(),
                                                           " words, the feature layout has ", options.fpfh_words)));
  }
  absl::StatusOr<models::TaskPredictor> predictor = models::TaskPredictor::Create(*model);
  if (!predictor.ok()) return fail(predictor.status());

  // Warm-up: one demonstration (un-standardized) and metrics at the PCA centre must give finite
  // scores; this also touches every buffer once before the model serves.
  Eigen::MatrixXd x = model->demonstrations.topRows(1);
  x.array() = x.array() * model->feature_sd.transpose().array() + model->feature_mean.transpose().array();
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(1, static_cast<Eigen::Index>(model->metric_names.size()));
  for (std::size_t j = 0; j < model->selected_metrics.size(); ++j) q(0, model->selected_metrics[j]) = model->pca_mean[j];
  models::PredictOptions all;
  all.score_rejected = true;
  absl::StatusOr<models::TaskPredictionBatch> warm =
      predictor->Predict(x, model->has_gp() ? q : Eigen::MatrixXd(), all);
  if (!warm.ok()) return fail(warm.status());
  if (!std::isfinite(warm->knn_vote[0]) || !std::isfinite(warm->kde_log_likelihood[0]) ||
      (warm->has_gp && !std::isfinite(warm->p_success[0]))) {
    return fail(absl::FailedPreconditionError("warm-up prediction is not finite"));
  }
  models::PredictOptions predict_options;
  predict_options.score_rejected = options.gp_scores_rejected;
  predict_options.max_scored = options.gp_max_scored;
  TaskInfo info = InfoFor(*model, task, version, path);
  std::shared_ptr<const RepositoryTaskModel> without_colour = WithoutColourVariant(*model, info, predict_options);
  return std::make_shared<const RepositoryTaskModel>(std::move(info), *std::move(predictor), predict_options,
                                                     std::move(without_colour));
}

// ---- ModelRepository ----

absl::StatusOr<std::unique_ptr<ModelRepository>> ModelRepository::Open(const ModelRepositoryOptions& options) {
  std::error_code ec;
  if (!fs::is_directory(options.root, ec)) {
    return absl::NotFoundError(absl::StrCat("model repository '", options.root, "' is not a directory"));
  }
  std::unique_ptr<ModelRepository> repo(new ModelRepository(options));
  (void)repo->ReloadAll();  // per-task failures are in ListTasks and the log
  return repo;
}

absl::Status ModelRepository::LoadEntry(const std::string& task, const std::string& version, const Entry* previous,
                                        Entry* entry) const {
  const fs::path task_dir = fs::path(options_.root) / task;
  const std::vector<std::string> versions = version.empty() ? Versions(task_dir) : std::vector<std::string>{version};
  std::vector<std::string> rejected;
  absl::Status first_error;
  for (const std::string& v : versions) {
    const fs::path file = task_dir / v / kModelFile;
    absl::StatusOr<std::shared_ptr<const RepositoryTaskModel>> model =
        LoadRepositoryTaskModel(file.string(), task, v, options_);
    if (!model.ok()) {
      spdlog::warn("task model {} version {} rejected: {}", task, v, std::string(model.status().message()));
      rejected.push_back(absl::StrCat("version ", v, " rejected: ", model.status().message()));
      if (first_error.ok()) first_error = model.status();
      continue;
    }
    std::error_code ec;
    entry->mtime = fs::last_write_time(file, ec);
    entry->model = *std::move(model);
    entry->info = entry->model->info();
    entry->info.status_message = absl::StrJoin(rejected, "; ");
    spdlog::info("task model {} version {} serving ({} demonstrations{})", task, v,
                 entry->model->predictor().model().demonstrations.rows(),
                 entry->model->predictor().has_gp() ? ", GP" : "");
    return first_error;
  }
  if (first_error.ok()) {
    first_error = absl::NotFoundError(absl::StrCat(
        "no ", version.empty() ? "<integer version>" : version, "/", kModelFile, " under ", task_dir.string()));
    spdlog::warn("task model {}: {}", task, std::string(first_error.message()));
    rejected.push_back(std::string(first_error.message()));
  }
  if (previous != nullptr && previous->model != nullptr) {
    *entry = *previous;  // keep serving the old model
    entry->info.status_message = absl::StrCat("reload failed, still serving version ", previous->info.version, ": ",
                                              absl::StrJoin(rejected, "; "));
    return first_error;
  }
  entry->model = nullptr;
  entry->info = TaskInfo{};
  entry->info.task = task;
  entry->info.version = versions.empty() ? "" : versions.front();
  entry->info.state = TaskModelState::kFailed;
  entry->info.status_message = absl::StrJoin(rejected, "; ");
  entry->info.model_path = versions.empty() ? task_dir.string() : (task_dir / versions.front() / kModelFile).string();
  return first_error;
}

void ModelRepository::Store(const std::string& task, Entry entry) {
  std::lock_guard<std::mutex> lock(mutex_);
  entries_[task] = std::move(entry);
}

absl::Status ModelRepository::ReloadAll() {
  std::lock_guard<std::mutex> reload(reload_mutex_);
  std::vector<std::string> tasks;
  std::error_code ec;
  for (fs::directory_iterator it(options_.root, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_directory(ec)) tasks.push_back(it->path().filename().string());
  }
  if (ec) return absl::UnavailableError(absl::StrCat("cannot list ", options_.root, ": ", ec.message()));
  std::sort(tasks.begin(), tasks.end());
  {
    // Drop tasks whose directory is gone.
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = entries_.begin(); it != entries_.end();) {
      it = std::binary_search(tasks.begin(), tasks.end(), it->first) ? std::next(it) : entries_.erase(it);
    }
  }
  std::vector<std::string> failures;
  for (const std::string& task : tasks) {
    std::optional<Entry> previous;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = entries_.find(task);
      if (it != entries_.end()) previous = it->second;
    }
    // Unchanged: same highest version and file time as the serving model.
    if (previous && previous->model) {
      const std::vector<std::string> versions = Versions(fs::path(options_.root) / task);
      std::error_code tec;
      if (!versions.empty() && versions.front() == previous->info.version &&
          fs::last_write_time(fs::path(options_.root) / task / versions.front() / kModelFile, tec) == previous->mtime &&
          !tec) {
        continue;
      }
    }
    Entry entry;
    absl::Status s = LoadEntry(task, "", previous ? &*previous : nullptr, &entry);
    if (!s.ok()) failures.push_back(absl::StrCat(task, ": ", s.message()));
    Store(task, std::move(entry));
  }
  if (failures.empty()) return absl::OkStatus();
  return absl::FailedPreconditionError(absl::StrCat(failures.size(), " of ", tasks.size(),
                                                    " task model(s) failed to load: ", absl::StrJoin(failures, " | ")));
}

absl::Status ModelRepository::LoadTask(const std::string& task, const std::string& version) {
  if (task.empty() || task.find('/') != std::string::npos || task == "." || task == "..") {
    return absl::InvalidArgumentError(absl::StrCat("invalid task name '", task, "'"));
  }
  if (!version.empty() && !IsVersionName(version)) {
    return absl::InvalidArgumentError(absl::StrCat("invalid version '", version, "' (need an integer)"));
  }
  std::lock_guard<std::mutex> reload(reload_mutex_);
  std::optional<Entry> previous;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(task);
    if (it != entries_.end()) previous = it->second;
  }
  Entry entry;
  absl::Status s = LoadEntry(task, version, previous ? &*previous : nullptr, &entry);
  Store(task, std::move(entry));
  return s;
}

absl::Status ModelRepository::UnloadTask(const std::string& task) {
  std::lock_guard<std::mutex> reload(reload_mutex_);
  std::lock_guard<std::mutex> lock(mutex_);
  if (entries_.erase(task) == 0) return absl::NotFoundError(absl::StrCat("task '", task, "' is not loaded"));
  spdlog::info("task model {} unloaded", task);
  return absl::OkStatus();
}

std::vector<TaskInfo> ModelRepository::ListTasks() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<TaskInfo> out;
  out.reserve(entries_.size());
  for (const auto& [task, entry] : entries_) out.push_back(entry.info);  // std::map: sorted by name
  return out;
}

std::shared_ptr<const TaskModel> ModelRepository::Find(const std::string& task) const { return FindModel(task); }

std::shared_ptr<const RepositoryTaskModel> ModelRepository::FindModel(const std::string& task) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = entries_.find(task);
  return it == entries_.end() ? nullptr : it->second.model;
}

}  // namespace graspd::server
