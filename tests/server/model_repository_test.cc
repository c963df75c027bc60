#include "server/model_repository.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "grasp/features/feature_extractor.h"
#include "grasp/v1/task_model.pb.h"
#include "grasp/features/feature_layout.h"
#include "grasp/io/cloud_io.h"
#include "grasp/metrics/quality_metrics.h"
#include "grasp/pipeline.h"
#include "models/stats/pairwise_ranker.h"
#include "models/task/trainer.h"
#include "server/task_model_file.h"
#include "tests/models/task_data.h"

namespace graspd::server {
namespace {

namespace fs = std::filesystem;
using models::testing::FastTrainOptions;
using models::testing::MakeTaskTrainingSet;

const models::TrainedTaskModel& TrainedModel() {
  static const models::TrainedTaskModel* model = [] {
    auto r = models::Train(MakeTaskTrainingSet(120, 21), FastTrainOptions("pouring"));
    EXPECT_TRUE(r.ok()) << r.status();
    return new models::TrainedTaskModel(r->model);
  }();
  return *model;
}

models::TrainedTaskModel ModelFor(const std::string& task, double marker) {
  models::TrainedTaskModel m = TrainedModel();
  m.task = task;
  m.training_metrics["marker"] = marker;
  return m;
}

// A fresh directory per test.
std::string TempRoot(const std::string& name) {
  const fs::path root = fs::path(::testing::TempDir()) / ("model_repository_test_" + name);
  fs::remove_all(root);
  fs::create_directories(root);
  return root.string();
}

ModelRepositoryOptions SyntheticOptions(const std::string& root) {
  const models::TrainingSet data = MakeTaskTrainingSet(1, 0);
  ModelRepositoryOptions o;
  o.root = root;
  o.feature_names = data.feature_names;
  o.metric_names = data.metric_names;
  o.fpfh_words = 30;
  return o;
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

TEST(TaskModelFileTest, SaveLoadRoundTripGivesIdenticalPredictions) {
  const std::string root = TempRoot("round_trip");
  const std::string path = root + "/pouring/1/model.pb";
  const models::TrainedTaskModel& m = TrainedModel();
  ASSERT_TRUE(SaveTaskModel(m, path).ok());
  auto loaded = LoadTaskModel(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->task, m.task);
  EXPECT_EQ(loaded->gripper, m.gripper);
  EXPECT_EQ(loaded->created_time, m.created_time);
  EXPECT_EQ(loaded->data_hash, m.data_hash);
  EXPECT_EQ(loaded->training_options, m.training_options);
  EXPECT_EQ(loaded->training_metrics, m.training_metrics);
  EXPECT_EQ(loaded->feature_names, m.feature_names);
  EXPECT_EQ(loaded->histogram_mask, m.histogram_mask);
  EXPECT_EQ(loaded->demonstrations, m.demonstrations);
  EXPECT_EQ(loaded->demonstration_labels, m.demonstration_labels);
  EXPECT_EQ(loaded->metric_diagonal, m.metric_diagonal);
  EXPECT_EQ(loaded->kde_bandwidths, m.kde_bandwidths);
  EXPECT_EQ(loaded->fpfh_codebook.cols(), 33);
  EXPECT_EQ(loaded->selected_metrics, m.selected_metrics);
  EXPECT_EQ(loaded->pca_components, m.pca_components);
  EXPECT_EQ(loaded->gp_cholesky, m.gp_cholesky);
  EXPECT_EQ(loaded->gp_grad_log_lik, m.gp_grad_log_lik);
  EXPECT_EQ(loaded->knn_min_positive, m.knn_min_positive);
  // The vote threshold travels with the file.
  models::TrainedTaskModel two_of_five = m;
  two_of_five.knn_min_positive = 2;
  ASSERT_TRUE(SaveTaskModel(two_of_five, root + "/pouring/2/model.pb").ok());
  auto loaded_two = LoadTaskModel(root + "/pouring/2/model.pb");
  ASSERT_TRUE(loaded_two.ok()) << loaded_two.status();
  EXPECT_EQ(loaded_two->knn_min_positive, 2);
  EXPECT_FALSE(loaded->has_ranker());
  // The success ranker travels with the file, bit for bit.
  models::TrainedTaskModel ranked = m;
  const Eigen::Index M = static_cast<Eigen::Index>(m.metric_names.size());
  ranked.rank_mean = Eigen::VectorXd::LinSpaced(M, 0.1, 0.7);
  ranked.rank_scale = Eigen::VectorXd::LinSpaced(M, 0.5, 2.0);
  ranked.rank_weights = Eigen::VectorXd::LinSpaced(M, -1.3, 0.9);
  ranked.rank_kde_weight = 0.25;
  ASSERT_TRUE(SaveTaskModel(ranked, root + "/pouring/3/model.pb").ok());
  auto loaded_ranked = LoadTaskModel(root + "/pouring/3/model.pb");
  ASSERT_TRUE(loaded_ranked.ok()) << loaded_ranked.status();
  EXPECT_EQ(loaded_ranked->rank_mean, ranked.rank_mean);
  EXPECT_EQ(loaded_ranked->rank_scale, ranked.rank_scale);
  EXPECT_EQ(loaded_ranked->rank_weights, ranked.rank_weights);
  EXPECT_EQ(loaded_ranked->rank_kde_weight, 0.25);
  // A file written before the weight (no kde_weight in its ranker) means the plain Borda count.
  {
    grasp::v1::TaskModel proto;
    std::ifstream in(root + "/pouring/3/model.pb", std::ios::binary);
    ASSERT_TRUE(proto.ParseFromIstream(&in));
    ASSERT_TRUE(proto.ranker().has_kde_weight());
    proto.mutable_ranker()->clear_kde_weight();
    fs::create_directories(root + "/pouring/4");
    std::ofstream out(root + "/pouring/4/model.pb", std::ios::binary);
    ASSERT_TRUE(proto.SerializeToOstream(&out));
  }
  auto loaded_old = LoadTaskModel(root + "/pouring/4/model.pb");
  ASSERT_TRUE(loaded_old.ok()) << loaded_old.status();
  EXPECT_EQ(loaded_old->rank_weights, ranked.rank_weights);
  EXPECT_EQ(loaded_old->rank_kde_weight, 0.5);
  EXPECT_FALSE(loaded_old->rank_quadratic);  // files before the quadratic form are linear
  // The quadratic form and its clip travel too.
  models::TrainedTaskModel quadratic = ranked;
  quadratic.rank_quadratic = true;
  quadratic.rank_clip = 4.5;
  quadratic.rank_weights = Eigen::VectorXd::LinSpaced(models::QuadraticColumns(static_cast<int>(M)), -0.4, 0.6);
  ASSERT_TRUE(SaveTaskModel(quadratic, root + "/pouring/5/model.pb").ok());
  auto loaded_quadratic = LoadTaskModel(root + "/pouring/5/model.pb");
  ASSERT_TRUE(loaded_quadratic.ok()) << loaded_quadratic.status();
  EXPECT_TRUE(loaded_quadratic->rank_quadratic);
  EXPECT_EQ(loaded_quadratic->rank_clip, 4.5);
  EXPECT_EQ(loaded_quadratic->rank_weights, quadratic.rank_weights);
  EXPECT_EQ(loaded_quadratic->rank_mean, quadratic.rank_mean);

  auto before = models::TaskPredictor::Create(m);
  auto after = models::TaskPredictor::Create(*loaded);
  ASSERT_TRUE(before.ok() && after.ok()) << after.status();
  const models::TrainingSet q = MakeTaskTrainingSet(40, 77);
  auto a = before->Predict(q.features, q.metrics);
  auto b = after->Predict(q.features, q.metrics);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->knn_label, b->knn_label);
  EXPECT_EQ(a->knn_vote, b->knn_vote);
  EXPECT_EQ(a->kde_log_likelihood, b->kde_log_likelihood);
  EXPECT_EQ(a->p_success, b->p_success);
  EXPECT_EQ(a->latent_variance, b->latent_variance);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(TaskModelFileTest, CorruptFilesAreRejectedWithReasons) {
  const std::string root = TempRoot("corrupt");
  EXPECT_EQ(LoadTaskModel(root + "/missing.pb").status().code(), absl::StatusCode::kNotFound);
  WriteBytes(root + "/garbage.pb", std::string("\xff\xff\xff\xff not a protobuf", 20));
  EXPECT_EQ(LoadTaskModel(root + "/garbage.pb").status().code(), absl::StatusCode::kDataLoss);
  // Truncated: half of a real file.
  std::string bytes;
  ASSERT_TRUE(TaskModelToProto(TrainedModel()).SerializeToString(&bytes));
  WriteBytes(root + "/truncated.pb", bytes.substr(0, bytes.size() / 2));
  EXPECT_FALSE(LoadTaskModel(root + "/truncated.pb").ok());
  // Empty file = empty message: format version 0.
  WriteBytes(root + "/empty.pb", "");
  auto empty = LoadTaskModel(root + "/empty.pb");
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("format_version 0"), std::string::npos) << empty.status();
  // Shape lies: a matrix whose data does not match rows x cols.
  grasp::v1::TaskModel proto = TaskModelToProto(TrainedModel());
  proto.mutable_features()->mutable_demonstrations()->set_rows(7);
  EXPECT_FALSE(TaskModelFromProto(proto).ok());
  // A vote threshold above k can accept nothing.
  proto = TaskModelToProto(TrainedModel());
  proto.mutable_features()->set_knn_min_positive(proto.features().knn_k() + 1);
  auto threshold = TaskModelFromProto(proto);
  ASSERT_FALSE(threshold.ok());
  EXPECT_NE(threshold.status().message().find("knn_min_positive 6 exceeds knn_k 5"), std::string::npos)
      << threshold.status();
  // Parseable, well-shaped, numerically inconsistent: edited GP length scale.
  proto = TaskModelToProto(TrainedModel());
  proto.mutable_gp()->set_length_scales(0, proto.gp().length_scales(0) * 3.0);
  auto edited = TaskModelFromProto(proto);
  ASSERT_TRUE(edited.ok());
  auto predictor = models::TaskPredictor::Create(*edited);
  ASSERT_FALSE(predictor.ok());
  EXPECT_NE(predictor.status().message().find("Laplace mode"), std::string::npos) << predictor.status();
}

TEST(ModelRepositoryTest, ServesHighestVersionAndIsolatesFailedTasks) {
  const std::string root = TempRoot("repo");
  ASSERT_TRUE(SaveTaskModel(ModelFor("pouring", 1), root + "/pouring/1/model.pb").ok());
  ASSERT_TRUE(SaveTaskModel(ModelFor("pouring", 10), root + "/pouring/10/model.pb").ok());
  ASSERT_TRUE(SaveTaskModel(ModelFor("pouring", 2), root + "/pouring/2/model.pb").ok());
  ASSERT_TRUE(SaveTaskModel(ModelFor("handover", 1), root + "/handover/3/model.pb").ok());
  WriteBytes(root + "/broken/1/model.pb", "garbage");
  // Highest version corrupt, a lower one valid: the lower one serves.
  ASSERT_TRUE(SaveTaskModel(ModelFor("tooluse", 4), root + "/tooluse/4/model.pb").ok());
  WriteBytes(root + "/tooluse/5/model.pb", "garbage");
  // A file whose task name disagrees with its directory.
  ASSERT_TRUE(SaveTaskModel(ModelFor("pouring", 1), root + "/cork/1/model.pb").ok());
  fs::create_directories(root + "/pouring/notes");  // non-integer directories are ignored

  auto repo = ModelRepository::Open(SyntheticOptions(root));
  ASSERT_TRUE(repo.ok()) << repo.status();
  const std::vector<TaskInfo> tasks = (*repo)->ListTasks();
  ASSERT_EQ(tasks.size(), 5u);
  EXPECT_EQ(tasks[0].task, "broken");  // sorted by name
  EXPECT_EQ(tasks[0].state, TaskModelState::kFailed);
  EXPECT_FALSE(tasks[0].status_message.empty());
  EXPECT_EQ((*repo)->Find("broken"), nullptr);
  EXPECT_EQ(tasks[1].task, "cork");
  EXPECT_EQ(tasks[1].state, TaskModelState::kFailed);
  EXPECT_NE(tasks[1].status_message.find("for task 'pouring'"), std::string::npos) << tasks[1].status_message;
  EXPECT_EQ(tasks[2].task, "handover");
  EXPECT_EQ(tasks[2].state, TaskModelState::kServing);
  EXPECT_EQ(tasks[2].version, "3");
  EXPECT_EQ(tasks[3].task, "pouring");
  EXPECT_EQ(tasks[3].version, "10");  // integer order, not string order
  EXPECT_EQ(tasks[3].training_metrics.at("marker"), 10.0);
  EXPECT_EQ(tasks[3].gripper, "parallel_jaw_85");
  EXPECT_EQ(tasks[3].metadata.at("has_gp"), "true");
  EXPECT_EQ(tasks[3].feature_names.size(), 16u);
  EXPECT_EQ(tasks[4].task, "tooluse");
  EXPECT_EQ(tasks[4].state, TaskModelState::kServing);
  EXPECT_EQ(tasks[4].version, "4");
  EXPECT_NE(tasks[4].status_message.find("version 5 rejected"), std::string::npos) << tasks[4].status_message;
  auto pouring = (*repo)->FindModel("pouring");
  ASSERT_NE(pouring, nullptr);
  EXPECT_EQ(pouring->info().version, "10");
  EXPECT_EQ(pouring->fpfh_codebook().rows(), 0);
  EXPECT_EQ((*repo)->Find("unknown"), nullptr);

  // Reload: a new valid version replaces the served one; a bad newer one keeps it serving.
  ASSERT_TRUE(SaveTaskModel(ModelFor("handover", 4), root + "/handover/4/model.pb").ok());
  WriteBytes(root + "/pouring/11/model.pb", "garbage");
  EXPECT_FALSE((*repo)->ReloadAll().ok());  // broken + cork + pouring/11 fail
  EXPECT_EQ((*repo)->FindModel("handover")->info().version, "4");
  EXPECT_EQ((*repo)->FindModel("pouring")->info().version, "10");
  const std::vector<TaskInfo> after = (*repo)->ListTasks();
  EXPECT_NE(after[3].status_message.find("version 11 rejected"), std::string::npos) << after[3].status_message;
  // A handle from before a swap stays usable.
  EXPECT_EQ(pouring->info().version, "10");
  // Explicit load of an older version, then unload.
  EXPECT_TRUE((*repo)->LoadTask("pouring", "2").ok());
  EXPECT_EQ((*repo)->FindModel("pouring")->info().training_metrics.at("marker"), 2.0);
  EXPECT_FALSE((*repo)->LoadTask("../etc").ok());
  EXPECT_TRUE((*repo)->UnloadTask("pouring").ok());
  EXPECT_EQ((*repo)->Find("pouring"), nullptr);
  EXPECT_EQ((*repo)->UnloadTask("pouring").code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(ModelRepository::Open(SyntheticOptions(root + "/nope")).status().code(), absl::StatusCode::kNotFound);
}

TEST(ModelRepositoryTest, ModelWhoseDimensionsDisagreeWithTheExtractorIsRejected) {
  const std::string root = TempRoot("dims");
  ASSERT_TRUE(SaveTaskModel(ModelFor("pouring", 1), root + "/pouring/1/model.pb").ok());
  // The real extractor: 104 features, 12 metrics; the synthetic model has 16 features.
  auto repo = ModelRepository::Open(ModelRepositoryOptions::ForFeatureExtractor(root));
  ASSERT_TRUE(repo.ok());
  const std::vector<TaskInfo> tasks = (*repo)->ListTasks();
  ASSERT_EQ(tasks.size(), 1u);
  EXPECT_EQ(tasks[0].state, TaskModelState::kFailed);
  EXPECT_NE(tasks[0].status_message.find("the model has 16 features, the feature extractor produces " +
                                         std::to_string(grasp::FeatureNames().size())),
            std::string::npos)
      << tasks[0].status_message;
  // Same count, different name.
  ModelRepositoryOptions renamed = SyntheticOptions(root);
  renamed.feature_names[4] = "elongatedness_0";
  auto repo2 = ModelRepository::Open(renamed);
  ASSERT_TRUE(repo2.ok());
  EXPECT_NE((*repo2)->ListTasks()[0].status_message.find("column 4 is 'f4' in the model"), std::string::npos);
  // Codebook with the wrong number of words.
  models::TrainedTaskModel m = ModelFor("pouring", 1);
  m.fpfh_codebook = Eigen::MatrixXd::Ones(12, 33);
  ASSERT_TRUE(SaveTaskModel(m, root + "/pouring/1/model.pb").ok());
  auto repo3 = ModelRepository::Open(SyntheticOptions(root));
  EXPECT_NE((*repo3)->ListTasks()[0].status_message.find("12 words"), std::string::npos);
}

TEST(ModelRepositoryTest, ScoreMapsPlanRowsAndEvaluateRows) {
  const std::string root = TempRoot("score");
  ASSERT_TRUE(SaveTaskModel(ModelFor("pouring", 1), root + "/pouring/1/model.pb").ok());
  auto repo = ModelRepository::Open(SyntheticOptions(root));
  ASSERT_TRUE(repo.ok());
  auto model = (*repo)->FindModel("pouring");
  ASSERT_NE(model, nullptr);
  const models::TrainingSet q = MakeTaskTrainingSet(12, 5);
  models::PredictOptions all;
  auto direct = model->predictor().Predict(q.features, q.metrics, all);
  ASSERT_TRUE(direct.ok());

  grasp::PlanResult plan;
  plan.features = q.features;
  plan.metrics = q.metrics;
  for (int i = 0; i < 12; ++i) {
    grasp::PlannedGrasp g;
    g.row = 11 - i;  // reversed: score i must come from row 11 - i
    plan.grasps.push_back(g);
  }
  auto scores = model->Score(plan);
  ASSERT_TRUE(scores.ok()) << scores.status();
  ASSERT_EQ(scores->size(), 12u);
  int accepted = 0;
  for (int i = 0; i < 12; ++i) {
    const TaskScores& s = (*scores)[i];
    const int r = 11 - i;
    EXPECT_EQ(*s.knn_vote, direct->knn_vote[r]);
    EXPECT_EQ(*s.kde_log_likelihood, direct->kde_log_likelihood[r]);
    EXPECT_EQ(s.rank_key, direct->kde_log_likelihood[r]);
    EXPECT_EQ(s.accepted, direct->knn_label[r] == 1);
    if (s.accepted) {
      ++accepted;
      ASSERT_TRUE(s.p_success.has_value());
      EXPECT_EQ(*s.p_success, direct->p_success[r]);
      EXPECT_EQ(*s.p_success_variance, direct->latent_variance[r]);
    } else {
      EXPECT_FALSE(s.p_success.has_value());  // filter first (gp_scores_rejected = false)
    }
  }
  EXPECT_GT(accepted, 0);

  grasp::EvaluateResult eval;
  eval.features = q.features;
  eval.metrics = q.metrics;
  eval.reasons.resize(12);
  auto eval_scores = model->Score(eval);
  ASSERT_TRUE(eval_scores.ok());
  EXPECT_EQ(*(*eval_scores)[3].knn_vote, direct->knn_vote[3]);
  // Features missing: clear error, not a crash.
  plan.features.resize(0, 0);
  EXPECT_EQ(model->Score(plan).status().code(), absl::StatusCode::kFailedPrecondition);
  // Wrong column count.
  eval.features = q.features.leftCols(10);
  EXPECT_EQ(model->Score(eval).status().code(), absl::StatusCode::kInvalidArgument);
}

// End to end on a real sensor cloud: plan grasps on krylon.pcd (104 features, 12 metrics from
// the real extractor), label them by a task rule ("hold the upper half": relative grasp
// position along the major axis > 0.5) and a success rule (grasp_energy below its median),
// train, save into a zoo, load through the repository with the extractor's dimension checks,
// and score a plan with a different seed: the k-NN filter must follow the task rule.
TEST(ModelRepositoryTest, RealCloudTrainSaveLoadScore) {
  auto cloud = grasp::ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/krylon.pcd");
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  const grasp::GripperSpec spec;
  auto plan_with_seed = [&](std::uint64_t seed) {
    grasp::PlanOptions o;
    o.synthesis.seed = o.preprocess.seed = o.features.seed = seed;
    o.synthesis.num_candidates = 1000;
    o.max_grasps = 0;
    auto plan = grasp::PlanGrasps(*cloud, grasp::Scene{}, spec, o);
    EXPECT_TRUE(plan.ok()) << plan.status();
    return *std::move(plan);
  };
  const grasp::PlanResult train_plan = plan_with_seed(1);
  const Eigen::Index n = train_plan.features.rows();
  ASSERT_GT(n, 100);
  const int position = grasp::layout::kGraspPosition;  // major-axis coordinate, 0..1
  const auto& metric_names = grasp::QualityMetricNames();
  const int energy = static_cast<int>(std::find(metric_names.begin(), metric_names.end(), "grasp_energy") -
                                      metric_names.begin());
  ASSERT_LT(energy, 12);
  Eigen::VectorXd e = train_plan.metrics.col(energy);
  std::vector<double> sorted(e.data(), e.data() + e.size());
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];

  models::TrainingSet data;
  data.features = train_plan.features;
  data.metrics = train_plan.metrics;
  data.task_labels.resize(n);
  data.success_labels.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    data.task_labels[i] = train_plan.features(i, position) > 0.5 ? 1 : 0;
    data.success_labels[i] = train_plan.metrics(i, energy) < median ? 1 : 0;
  }
  data.feature_names = grasp::FeatureNames();
  data.metric_names = metric_names;
  data.histogram_mask.assign(data.feature_names.size(), false);
  for (const grasp::FeatureGroup& g : grasp::FeatureGroups()) {
    for (int c = g.offset; c < g.offset + g.size; ++c) data.histogram_mask[c] = g.is_histogram;
  }
  models::TrainOptions options = FastTrainOptions("upper_half");
  options.fpfh_codebook = grasp::FeatureOptions().codebook.words;
  auto trained = models::Train(data, options);
  ASSERT_TRUE(trained.ok()) << trained.status();

  const std::string root = TempRoot("real_cloud");
  ASSERT_TRUE(SaveTaskModel(trained->model, root + "/upper_half/1/model.pb").ok());
  auto repo = ModelRepository::Open(ModelRepositoryOptions::ForFeatureExtractor(root));
  ASSERT_TRUE(repo.ok());
  const std::vector<TaskInfo> tasks = (*repo)->ListTasks();
  ASSERT_EQ(tasks.size(), 1u);
  ASSERT_EQ(tasks[0].state, TaskModelState::kServing) << tasks[0].status_message;
  auto model = (*repo)->FindModel("upper_half");
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->fpfh_codebook().rows(), grasp::layout::kFpfhWords);

  const grasp::PlanResult test_plan = plan_with_seed(2);
  auto scores = model->Score(test_plan);
  ASSERT_TRUE(scores.ok()) << scores.status();
  ASSERT_EQ(scores->size(), test_plan.grasps.size());
  int agree = 0, scored = 0;
  for (std::size_t i = 0; i < scores->size(); ++i) {
    const int row = test_plan.grasps[i].row;
    const bool upper = test_plan.features(row, position) > 0.5;
    agree += (*scores)[i].accepted == upper;
    if ((*scores)[i].p_success) {
      ++scored;
      EXPECT_GE(*(*scores)[i].p_success, 0.0);
      EXPECT_LE(*(*scores)[i].p_success, 1.0);
      EXPECT_GE(*(*scores)[i].p_success_variance, 0.0);
    }
    EXPECT_TRUE(std::isfinite(*(*scores)[i].kde_log_likelihood));
  }
  EXPECT_GT(agree, 0.8 * static_cast<double>(scores->size())) << agree << " of " << scores->size();
  EXPECT_GT(scored, 0);
}

}  // namespace
}  // namespace graspd::server
