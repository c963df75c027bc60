#include "client/eval_served.h"

#include <algorithm>
#include <filesystem>
#include <optional>
#include <vector>

#include "absl/strings/str_cat.h"
#include "models/eval/bootstrap.h"
#include "models/eval/roc.h"
#include "models/task/task_predictor.h"
#include "server/task_model_file.h"

namespace graspd::client {
namespace {

using Json = nlohmann::json;

// The columns of `table` in the order of `names`; nullopt (and *missing) when one is absent.
std::optional<Eigen::MatrixXd> Columns(const Eigen::MatrixXd& table, const std::vector<std::string>& table_names,
                                       const std::vector<std::string>& names, std::string* missing) {
  Eigen::MatrixXd out(table.rows(), static_cast<Eigen::Index>(names.size()));
  for (std::size_t j = 0; j < names.size(); ++j) {
    const auto it = std::find(table_names.begin(), table_names.end(), names[j]);
    if (it == table_names.end()) {
      *missing = names[j];
      return std::nullopt;
    }
    out.col(static_cast<Eigen::Index>(j)) = table.col(it - table_names.begin());
  }
  return out;
}

Json OneTask(const EvalDataset& data, const std::string& task, const Json& served, const std::string& models_dir,
             std::uint64_t seed) {
  const std::string version = served.value("version", std::string());
  const std::string path = (std::filesystem::path(models_dir) / task / version / "model.pb").string();
  Json j = {{"version", version}, {"model", path}};
  absl::StatusOr<models::TrainedTaskModel> model = server::LoadTaskModel(path);
  if (!model.ok()) return j.update({{"error", std::string(model.status().message())}}), j;
  const std::string served_hash = served.value("data_hash", std::string());
  if (!served_hash.empty() && model->data_hash != served_hash) {
    return j.update({{"error", absl::StrCat("the file's data_hash ", model->data_hash, " is not the served model's ",
                                            served_hash)}}),
           j;
  }
  absl::StatusOr<models::TaskPredictor> predictor = models::TaskPredictor::Create(*model);
  if (!predictor.ok()) return j.update({{"error", std::string(predictor.status().message())}}), j;
  const EvalGraspTable& t = data.grasps;
  std::string missing;
  const std::optional<Eigen::MatrixXd> features = Columns(t.features, t.feature_names, model->feature_names, &missing);
  if (!features) return j.update({{"error", absl::StrCat("held-out data have no feature '", missing, "'")}}), j;
  std::optional<Eigen::MatrixXd> metrics;
  if (model->has_gp()) {
    metrics = Columns(t.metrics, t.metric_names, model->metric_names, &missing);
    if (!metrics) return j.update({{"error", absl::StrCat("held-out data have no metric '", missing, "'")}}), j;
  }
  models::PredictOptions every_row;
  every_row.score_rejected = true;
  absl::StatusOr<models::TaskPredictionBatch> batch =
      predictor->Predict(*features, metrics ? *metrics : Eigen::MatrixXd(), every_row);
  if (!batch.ok()) return j.update({{"error", std::string(batch.status().message())}}), j;

  // The filter on the rows where the task applies.
  const auto labels = t.task_labels.find(task);
  if (labels != t.task_labels.end()) {
    int rows = 0, correct = 0, accepted = 0, accepted_positive = 0;
    for (Eigen::Index r = 0; r < labels->second.size(); ++r) {
      const int label = labels->second[r];
      if (label < 0) continue;
      ++rows;
      const int predicted = batch->knn_label[r];
      correct += predicted == label;
      accepted += predicted == 1;
      accepted_positive += predicted == 1 && label == 1;
    }
    j["rows"] = rows;
    if (rows > 0) j["filter_accuracy"] = static_cast<double>(correct) / rows;
    j["accepted"] = accepted;
    if (accepted > 0) j["accepted_positive_share"] = static_cast<double>(accepted_positive) / accepted;
  }
  // The GP on every labelled grasp, grouped by object for the interval.
  if (batch->has_gp) {
    std::vector<int> groups(static_cast<std::size_t>(t.object.size()));
    for (std::size_t i = 0; i < groups.size(); ++i) groups[i] = t.object[static_cast<Eigen::Index>(i)];
    models::BootstrapOptions options;
    options.seed = seed;
    // One AUC per resample of objects; `within`: only pairs of grasps on the same object
    // (models/eval/roc.h), the ranking a ScoreGrasps answer needs (resampled objects that
    // repeat form one stratum).
    const auto interval = [&](const Eigen::VectorXd& score, bool within) -> Json {
      absl::StatusOr<models::MeanInterval> auc = models::ClusterBootstrap(
          groups,
          [&](const std::vector<int>& items) -> std::optional<double> {
            Eigen::VectorXd scores(static_cast<Eigen::Index>(items.size()));
            Eigen::VectorXi y(static_cast<Eigen::Index>(items.size()));
            std::vector<int> strata(items.size());
            for (std::size_t k = 0; k < items.size(); ++k) {
              scores[static_cast<Eigen::Index>(k)] = score[items[k]];
              y[static_cast<Eigen::Index>(k)] = t.success[items[k]];
              strata[k] = groups[static_cast<std::size_t>(items[k])];
            }
            absl::StatusOr<double> a =
                within ? models::StratifiedMannWhitneyAuc(scores, y, strata) : models::MannWhitneyAuc(scores, y);
            return a.ok() ? std::optional<double>(*a) : std::nullopt;
          },
          options);
      if (!auc.ok()) return nullptr;
      return {{"mean", auc->mean}, {"lo", auc->lo}, {"hi", auc->hi}};
    };
    if (Json a = interval(batch->p_success, false); !a.is_null()) j["gp_auc"] = a;
    if (Json a = interval(batch->p_success, true); !a.is_null()) j["gp_auc_within_object"] = a;
    // The model's within-object success ranker (models/stats/pairwise_ranker.h): only its
    // within-object AUC means anything (its score has no common scale across objects).
    if (predictor->has_ranker()) {
      if (Json a = interval(batch->success_rank, true); !a.is_null()) j["rank_auc_within_object"] = a;
    }
  }
  return j;
}

}  // namespace

Json ServedModelsOnHeldOut(const EvalDataset& data, const Json& served_models, const std::string& models_dir,
                           std::uint64_t seed) {
  Json out = Json::object();
  for (const auto& [task, served] : served_models.items()) out[task] = OneTask(data, task, served, models_dir, seed);
  return out;
}

}  // namespace graspd::client
