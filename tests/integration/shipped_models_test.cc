// The task models shipped in models/zoo/ (scripts/make-models.sh) load with the running feature
// extractor and give task-aware answers on the bundled real clouds.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "grasp/metrics/quality_metrics.h"
#include "server/model_repository.h"
#include "server/task_model_file.h"
#include "tests/integration/test_server.h"

namespace graspd::testing {
namespace {

// An empty task-aware answer says how close the filter came: the best k-NN vote among the
// rejected candidates, which EvaluateGrasps must reproduce on the same candidates (the
// task-agnostic answer of the same request), against the model's threshold.
void ExpectTheReasonNamesTheBestVote(TestServer& t, const grasp::v1::ScoreGraspsRequest& request,
                                     const grasp::v1::ScoreGraspsResponse& empty) {
  const std::string& reason = empty.empty_reason();
  const std::string key = "the best k-NN vote was ";
  const std::size_t at = reason.find(key);
  ASSERT_NE(at, std::string::npos) << reason;
  const double said = std::stod(reason.substr(at + key.size(), 4));
  EXPECT_THAT(reason, ::testing::HasSubstr(" of the 5 nearest demonstrations must be positive: a vote of 0.60"));
  EXPECT_THAT(reason, ::testing::HasSubstr(absl::StrCat(empty.counts().synthesized(), " candidates synthesized in ")));
  EXPECT_LT(said, 0.6);  // else a candidate would have passed

  grasp::v1::ScoreGraspsRequest all = request;
  all.set_task("");
  all.set_max_grasps(1000);
  grasp::v1::ScoreGraspsResponse candidates;
  auto context = Context();
  ASSERT_TRUE(t.planner->ScoreGrasps(context.get(), all, &candidates).ok());
  ASSERT_EQ(static_cast<std::uint32_t>(candidates.grasps_size()), empty.counts().rejected_by_task());
  grasp::v1::EvaluateGraspsRequest evaluate;
  *evaluate.mutable_cloud() = request.cloud();
  *evaluate.mutable_preprocessing() = request.preprocessing();
  evaluate.set_seed(request.seed());
  evaluate.set_task(request.task());
  for (const auto& g : candidates.grasps()) *evaluate.add_grasps() = g;
  grasp::v1::EvaluateGraspsResponse votes;
  auto evaluate_context = Context();
  ASSERT_TRUE(t.planner->EvaluateGrasps(evaluate_context.get(), evaluate, &votes).ok());
  double best = -1.0;
  for (const auto& r : votes.results()) {
    ASSERT_TRUE(r.grasp().scores().has_knn_vote());
    best = std::max(best, r.grasp().scores().knn_vote());
  }
  EXPECT_NEAR(said, best, 0.005) << reason;
}

TEST(ShippedModelsTest, EveryTaskServesAndScoresTheRealMug) {
  auto repository = server::ModelRepository::Open(
      server::ModelRepositoryOptions::ForFeatureExtractor(std::string(GRASPD_SOURCE_DIR) + "/models/zoo"));
  ASSERT_TRUE(repository.ok()) << repository.status();
  std::set<std::string> serving;
  for (const server::TaskInfo& info : (*repository)->ListTasks()) {
    EXPECT_EQ(info.state, server::TaskModelState::kServing) << info.task << ": " << info.status_message;
    if (info.state == server::TaskModelState::kServing) serving.insert(info.task);
  }
  EXPECT_EQ(serving, (std::set<std::string>{"cap", "handover", "lift_up", "pouring", "tool_use"}));

  TestServer t = TestServer::Start(TestOptions(), std::shared_ptr<const server::ModelRegistry>(std::move(*repository)));
  grasp::v1::ListTasksResponse tasks;
  auto list_context = Context();
  ASSERT_TRUE(t.planner->ListTasks(list_context.get(), grasp::v1::ListTasksRequest(), &tasks).ok());
  EXPECT_EQ(tasks.tasks_size(), 5);

  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(LoadCoreCloud("table_mug.pcd"));
  // handover, as the README's demo: the shipped pouring model rejects every candidate on this
  // real mug (bench/README.md, "Levelling"): an empty answer with its reason, checked below.
  request.set_task("handover");
  request.set_max_grasps(5);
  request.set_seed(1);
  request.mutable_preprocessing()->set_remove_table_plane(true);
  grasp::v1::ScoreGraspsResponse response;
  auto context = Context();
  ASSERT_TRUE(t.planner->ScoreGrasps(context.get(), request, &response).ok());
  ASSERT_GT(response.grasps_size(), 0) << response.empty_reason();
  EXPECT_EQ(response.task_model_version(), "1");
  for (const auto& g : response.grasps()) {
    EXPECT_TRUE(g.scores().has_knn_vote());
    EXPECT_GE(g.scores().knn_vote(), 0.5);  // accepted by the 5-NN filter
    EXPECT_TRUE(g.scores().has_kde_log_likelihood());
    EXPECT_TRUE(g.scores().has_p_success());
    EXPECT_FALSE(g.has_explanation());  // not asked for
  }

  request.set_task("pouring");
  grasp::v1::ScoreGraspsResponse pouring;
  auto pouring_context = Context();
  ASSERT_TRUE(t.planner->ScoreGrasps(pouring_context.get(), request, &pouring).ok());
  EXPECT_EQ(pouring.task_model_version(), "1");
  if (pouring.grasps_size() == 0) {
    EXPECT_NE(pouring.empty_reason().find("task filter of 'pouring'"), std::string::npos) << pouring.empty_reason();
    EXPECT_GT(pouring.counts().rejected_by_task(), 0);
    ExpectTheReasonNamesTheBestVote(t, request, pouring);
  }
}

// table_mug.pcd has no rgb, so its intensity, image-gradient and colour columns are all zeros,
// which the shipped models (trained on coloured clouds) would read as "black and textureless":
// 3 sd below the training mean on colour_uniformity/variance, the leading term of every
// explanation, and KDE log-likelihoods near -11,800. graspd scores such a cloud with the model
// restricted to the other columns (models/task/feature_subset.h) and says so; rgb that is zero on
// every point counts as no colour. A coloured cloud uses the full model.
// make-models trains with --kde-input-floor 0.25 (models/metric/kde_ranker.h): no kernel of a
// shipped KDE is narrower than 0.25 input units, so a feature value no demonstration had (a new
// colour) costs a bounded log-likelihood instead of thousands.
TEST(ShippedModelsTest, KdeKernelsAreAtLeastAQuarterInputUnitWide) {
  for (const char* task : {"cap", "handover", "lift_up", "pouring", "tool_use"}) {
    const auto model = server::LoadTaskModel(absl::StrCat(GRASPD_SOURCE_DIR, "/models/zoo/", task, "/1/model.pb"));
    ASSERT_TRUE(model.ok()) << task << ": " << model.status();
    EXPECT_EQ(model->training_options.at("kde_input_floor"), "0.25") << task;
    int active = 0;
    for (Eigen::Index d = 0; d < model->metric_diagonal.size(); ++d) {
      if (model->metric_diagonal[d] <= 0.0) continue;
      ++active;
      EXPECT_GE(model->kde_bandwidths[d], 0.25 * std::sqrt(model->metric_diagonal[d]) * (1 - 1e-12))
          << task << " feature " << model->feature_names[static_cast<std::size_t>(d)];
    }
    EXPECT_GT(active, 0) << task;
  }
}

TEST(ShippedModelsTest, ColourlessCloudsLeaveTheColourFeaturesOut) {
  auto repository = server::ModelRepository::Open(
      server::ModelRepositoryOptions::ForFeatureExtractor(std::string(GRASPD_SOURCE_DIR) + "/models/zoo"));
  ASSERT_TRUE(repository.ok()) << repository.status();
  TestServer t = TestServer::Start(TestOptions(), std::shared_ptr<const server::ModelRegistry>(std::move(*repository)));
  const std::vector<std::string> colour_groups = {"intensity_hist", "gradient1_hist", "gradient2_hist",
                                                  "gradient3_hist", "colour_cnh",     "colour_uniformity"};
  const grasp::PointCloud xyz = LoadCoreCloud("table_mug.pcd");
  grasp::PointCloud black = xyz, grey = xyz;
  black.rgb.assign(xyz.size(), {0, 0, 0});
  grey.rgb.assign(xyz.size(), {0, 0, 0});
  for (std::size_t i = 0; i < grey.size(); ++i) {  // a little texture, as a camera would give
    const auto v = static_cast<std::uint8_t>(110 + (i * 7919) % 40);
    grey.rgb[i] = {v, v, v};
  }
  auto score = [&](const grasp::PointCloud& cloud) {
    grasp::v1::ScoreGraspsRequest request;
    *request.mutable_cloud() = PackedCloud(cloud);
    request.set_task("handover");
    request.set_max_grasps(5);
    request.set_seed(1);
    request.set_explain_features(1000);  // every feature the metric uses, and no other
    request.mutable_preprocessing()->set_remove_table_plane(true);
    grasp::v1::ScoreGraspsResponse response;
    auto context = Context();
    EXPECT_TRUE(t.planner->ScoreGrasps(context.get(), request, &response).ok());
    return response;
  };
  const grasp::v1::ScoreGraspsResponse plain = score(xyz), zero = score(black), coloured = score(grey);
  EXPECT_THAT(plain.ignored_feature_groups(), ::testing::ElementsAreArray(colour_groups));
  EXPECT_THAT(zero.ignored_feature_groups(), ::testing::ElementsAreArray(colour_groups));
  EXPECT_EQ(coloured.ignored_feature_groups_size(), 0);
  ASSERT_GT(plain.grasps_size(), 0) << plain.empty_reason();
  ASSERT_EQ(zero.grasps_size(), plain.grasps_size());
  for (int i = 0; i < plain.grasps_size(); ++i) {
    const grasp::v1::Grasp& g = plain.grasps(i);
    EXPECT_EQ(zero.grasps(i).id(), g.id());
    EXPECT_EQ(zero.grasps(i).scores().kde_log_likelihood(), g.scores().kde_log_likelihood());
    EXPECT_GT(g.scores().kde_log_likelihood(), -1000.0) << "grasp " << g.id();
    ASSERT_TRUE(g.has_explanation());
    // 42 of the 104 columns are not derived from rgb; zero-weight features are never listed.
    EXPECT_GT(g.explanation().features_size(), 0);
    EXPECT_LE(g.explanation().features_size(), 42) << "grasp " << g.id();
    for (const grasp::v1::FeatureContribution& f : g.explanation().features()) {
      EXPECT_GT(f.lmnn_weight(), 0.0) << "grasp " << g.id() << ": " << f.feature();
      const std::string group = f.feature().substr(0, f.feature().find('/'));
      EXPECT_THAT(colour_groups, ::testing::Not(::testing::Contains(group))) << "grasp " << g.id() << ": " << f.feature();
    }
  }
  // The coloured cloud is scored on every column: its colour feature leads some explanation.
  bool colour_counts = false;
  for (const grasp::v1::Grasp& g : coloured.grasps()) {
    for (const grasp::v1::FeatureContribution& f : g.explanation().features()) {
      colour_counts = colour_counts || std::count(colour_groups.begin(), colour_groups.end(),
                                                  f.feature().substr(0, f.feature().find('/'))) > 0;
    }
  }
  EXPECT_TRUE(colour_counts);
}

// With a task, graspd computes the (hull) quality metrics only for the grasps the model's GP
// scores (RepositoryTaskModel::MetricRows), unless the client asks for metrics. Both ways give
// the same grasps, order and scores, on every shipped task and both real clouds.
TEST(ShippedModelsTest, MetricsOnlyForScoredGraspsGiveTheSameAnswer) {
  auto repository = server::ModelRepository::Open(
      server::ModelRepositoryOptions::ForFeatureExtractor(std::string(GRASPD_SOURCE_DIR) + "/models/zoo"));
  ASSERT_TRUE(repository.ok()) << repository.status();
  TestServer t = TestServer::Start(TestOptions(), std::shared_ptr<const server::ModelRegistry>(std::move(*repository)));
  int compared = 0;
  for (const std::string cloud : {"table_mug.pcd", "krylon.pcd"}) {
    for (const std::string task : {"pouring", "handover", "tool_use", "lift_up", "cap"}) {
      grasp::v1::ScoreGraspsRequest request;
      *request.mutable_cloud() = PackedCloud(LoadCoreCloud(cloud));
      request.set_task(task);
      request.set_max_grasps(20);
      request.set_seed(3);
      request.set_order(grasp::v1::GRASP_ORDER_COMBINED);
      request.mutable_preprocessing()->set_remove_table_plane(true);
      grasp::v1::ScoreGraspsResponse lazy, full;
      auto c1 = Context();
      ASSERT_TRUE(t.planner->ScoreGrasps(c1.get(), request, &lazy).ok()) << cloud << " " << task;
      request.set_return_metrics(true);
      auto c2 = Context();
      ASSERT_TRUE(t.planner->ScoreGrasps(c2.get(), request, &full).ok()) << cloud << " " << task;
      ASSERT_EQ(lazy.grasps_size(), full.grasps_size()) << cloud << " " << task;
      EXPECT_EQ(lazy.counts().rejected_by_task(), full.counts().rejected_by_task());
      for (int i = 0; i < lazy.grasps_size(); ++i) {
        const auto& a = lazy.grasps(i);
        const auto& b = full.grasps(i);
        EXPECT_EQ(a.id(), b.id()) << cloud << " " << task << " rank " << i;
        EXPECT_EQ(a.scores().kde_log_likelihood(), b.scores().kde_log_likelihood());
        EXPECT_EQ(a.scores().has_p_success(), b.scores().has_p_success());
        EXPECT_EQ(a.scores().p_success(), b.scores().p_success()) << cloud << " " << task << " rank " << i;
        EXPECT_EQ(a.scores().p_success_variance(), b.scores().p_success_variance());
        EXPECT_EQ(a.metrics_size(), 0);
        EXPECT_EQ(b.metrics_size(), static_cast<int>(grasp::QualityMetricNames().size()));
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 20);
}

// gp_max_scored (graspd --gp-max-scored): the GP scores only the N best accepted grasps by KDE,
// they come first in every order, and their scores equal those of the unlimited server. (The
// model's own order: safe_approach_first off.)
TEST(ShippedModelsTest, GpMaxScoredScoresOnlyTheBestKdeRankedGrasps) {
  const std::string zoo = std::string(GRASPD_SOURCE_DIR) + "/models/zoo";
  auto limited_repo = server::ModelRepository::Open([&] {
    auto o = server::ModelRepositoryOptions::ForFeatureExtractor(zoo);
    o.gp_max_scored = 3;
    return o;
  }());
  auto full_repo = server::ModelRepository::Open(server::ModelRepositoryOptions::ForFeatureExtractor(zoo));
  ASSERT_TRUE(limited_repo.ok()) << limited_repo.status();
  ASSERT_TRUE(full_repo.ok()) << full_repo.status();
  server::ServerOptions options = TestOptions();
  options.defaults.safe_approach_first = false;
  TestServer limited = TestServer::Start(options, std::shared_ptr<const server::ModelRegistry>(std::move(*limited_repo)));
  TestServer full = TestServer::Start(options, std::shared_ptr<const server::ModelRegistry>(std::move(*full_repo)));
  int checked = 0, tasks_checked = 0;
  for (const std::string task : {"pouring", "handover", "tool_use", "lift_up", "cap"}) {
    for (const auto order : {grasp::v1::GRASP_ORDER_KDE, grasp::v1::GRASP_ORDER_COMBINED}) {
      grasp::v1::ScoreGraspsRequest request;
      *request.mutable_cloud() = PackedCloud(LoadCoreCloud("table_mug.pcd"));
      request.set_task(task);
      request.set_max_grasps(1000);  // every accepted grasp
      request.set_seed(3);
      request.set_order(order);
      request.mutable_preprocessing()->set_remove_table_plane(true);
      grasp::v1::ScoreGraspsResponse a, b;
      auto c1 = Context();
      ASSERT_TRUE(limited.planner->ScoreGrasps(c1.get(), request, &a).ok()) << task;
      auto c2 = Context();
      ASSERT_TRUE(full.planner->ScoreGrasps(c2.get(), request, &b).ok()) << task;
      ASSERT_EQ(a.grasps_size(), b.grasps_size()) << task;
      if (a.grasps_size() <= 3) continue;  // needs more accepted grasps than the limit
      ++tasks_checked;
      // The three scored grasps lead; the rest have no P(success) and follow in KDE order.
      for (int i = 0; i < a.grasps_size(); ++i) {
        EXPECT_EQ(a.grasps(i).scores().has_p_success(), i < 3) << task << " rank " << i;
        if (i > 3) {
          EXPECT_GE(a.grasps(i - 1).scores().kde_log_likelihood(), a.grasps(i).scores().kde_log_likelihood());
        }
      }
      // They are the three best by KDE of all accepted grasps, scored as the full server does.
      std::vector<double> kde;
      for (const auto& g : b.grasps()) kde.push_back(g.scores().kde_log_likelihood());
      std::sort(kde.rbegin(), kde.rend());
      for (int i = 0; i < 3; ++i) {
        EXPECT_GE(a.grasps(i).scores().kde_log_likelihood(), kde[2]) << task << " rank " << i;
        for (const auto& g : b.grasps()) {
          if (g.id() != a.grasps(i).id()) continue;
          // Same GP; the PCA product over 3 rows instead of all may round differently.
          EXPECT_NEAR(g.scores().p_success(), a.grasps(i).scores().p_success(), 1e-9);
          ++checked;
        }
      }
    }
  }
  EXPECT_GE(tasks_checked, 4);  // at least two tasks x two orders
  EXPECT_EQ(checked, 3 * tasks_checked);
}

// RequestDefaults::safe_approach_first with safe_approach_within N: among the first N of a task
// model's order, the grasps with more safe-approach points (unoccluded swept volume; at least
// safe_approach_clearance_m of room to the opened hand) come first, equal points keeping the
// model's order; beyond N the order is the model's. Every returned grasp says both values.
TEST(ShippedModelsTest, SafeApproachFirstReordersOnlyTheFirstNUnlessTheRequestKeepsTheOrder) {
  const std::string zoo = std::string(GRASPD_SOURCE_DIR) + "/models/zoo";
  auto plain_repo = server::ModelRepository::Open(server::ModelRepositoryOptions::ForFeatureExtractor(zoo));
  auto tiered_repo = server::ModelRepository::Open(server::ModelRepositoryOptions::ForFeatureExtractor(zoo));
  ASSERT_TRUE(plain_repo.ok()) << plain_repo.status();
  ASSERT_TRUE(tiered_repo.ok()) << tiered_repo.status();
  constexpr int kWithin = 8;
  constexpr double kClearance = 0.01;
  server::ServerOptions plain_options = TestOptions(), tiered_options = TestOptions();
  plain_options.defaults.safe_approach_first = false;
  tiered_options.defaults.safe_approach_first = true;
  tiered_options.defaults.safe_approach_within = kWithin;
  tiered_options.defaults.safe_approach_clearance_m = kClearance;
  TestServer plain = TestServer::Start(plain_options, std::shared_ptr<const server::ModelRegistry>(std::move(*plain_repo)));
  TestServer tiered = TestServer::Start(tiered_options, std::shared_ptr<const server::ModelRegistry>(std::move(*tiered_repo)));
  int reordered = 0, compared = 0, tight = 0, roomy = 0;
  for (const std::string cloud : {"table_mug.pcd", "krylon.pcd"}) {
    for (const std::string task : {"pouring", "handover", "tool_use", "lift_up", "cap"}) {
      grasp::v1::ScoreGraspsRequest request;
      *request.mutable_cloud() = PackedCloud(LoadCoreCloud(cloud));
      request.set_task(task);
      request.set_max_grasps(1000);  // every accepted grasp
      request.set_seed(3);
      request.mutable_preprocessing()->set_remove_table_plane(true);
      grasp::v1::ScoreGraspsResponse a, b;
      auto c1 = Context();
      ASSERT_TRUE(plain.planner->ScoreGrasps(c1.get(), request, &a).ok()) << cloud << " " << task;
      auto c2 = Context();
      ASSERT_TRUE(tiered.planner->ScoreGrasps(c2.get(), request, &b).ok()) << cloud << " " << task;
      ASSERT_EQ(a.grasps_size(), b.grasps_size()) << cloud << " " << task;
      // The expected order: the plain one with its first kWithin stably sorted by points.
      std::vector<std::uint32_t> by_points[3], rest;
      for (int i = 0; i < a.grasps_size(); ++i) {
        const grasp::v1::GraspScores& s = a.grasps(i).scores();
        ASSERT_TRUE(s.has_occluded_fraction() && s.has_approach_clearance_m());
        EXPECT_GE(s.occluded_fraction(), 0.0);
        EXPECT_LE(s.occluded_fraction(), 0.05 + 1e-12);  // the rejection rule's bound
        EXPECT_GE(s.approach_clearance_m(), 0.0);
        EXPECT_LE(s.approach_clearance_m(), 0.02);  // the cap
        ++(s.approach_clearance_m() < kClearance ? tight : roomy);
        const int points = (s.occluded_fraction() == 0.0 ? 1 : 0) + (s.approach_clearance_m() >= kClearance ? 1 : 0);
        (i >= kWithin ? rest : by_points[points]).push_back(a.grasps(i).id());
      }
      std::vector<std::uint32_t> expected;
      for (int p = 2; p >= 0; --p) expected.insert(expected.end(), by_points[p].begin(), by_points[p].end());
      expected.insert(expected.end(), rest.begin(), rest.end());
      std::vector<std::uint32_t> got, before;
      for (const auto& g : b.grasps()) got.push_back(g.id());
      for (const auto& g : a.grasps()) before.push_back(g.id());
      EXPECT_EQ(got, expected) << cloud << " " << task;
      // keep_task_order: the re-sorting server answers in the model's own order.
      request.set_keep_task_order(true);
      grasp::v1::ScoreGraspsResponse kept;
      auto c3 = Context();
      ASSERT_TRUE(tiered.planner->ScoreGrasps(c3.get(), request, &kept).ok()) << cloud << " " << task;
      std::vector<std::uint32_t> kept_ids;
      for (const auto& g : kept.grasps()) kept_ids.push_back(g.id());
      EXPECT_EQ(kept_ids, before) << cloud << " " << task;
      ++compared;
      if (got != before) ++reordered;
    }
  }
  EXPECT_EQ(compared, 10);
  EXPECT_GE(reordered, 1);  // at least one answer had a less safe grasp ahead of a safer one
  EXPECT_GT(tight, 0);
  EXPECT_GT(roomy, 0);
}

// Per-grasp explanations (issue 5): ScoreGrasps and EvaluateGrasps with explain_features name
// the nearest positive demonstration and the features that separate the grasp from it.
TEST(ShippedModelsTest, ExplanationsNameTheNearestDemonstrationAndTheLeadingFeatures) {
  auto repository = server::ModelRepository::Open(
      server::ModelRepositoryOptions::ForFeatureExtractor(std::string(GRASPD_SOURCE_DIR) + "/models/zoo"));
  ASSERT_TRUE(repository.ok()) << repository.status();
  const std::shared_ptr<const server::RepositoryTaskModel> model = (*repository)->FindModel("handover");
  ASSERT_NE(model, nullptr);
  const models::TrainedTaskModel& m = model->predictor().model();
  TestServer t = TestServer::Start(TestOptions(), std::shared_ptr<const server::ModelRegistry>(std::move(*repository)));

  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(LoadCoreCloud("table_mug.pcd"));
  request.set_task("handover");
  request.set_max_grasps(4);
  request.set_seed(3);
  request.set_explain_features(3);
  request.mutable_preprocessing()->set_remove_table_plane(true);
  grasp::v1::ScoreGraspsResponse response;
  auto context = Context();
  ASSERT_TRUE(t.planner->ScoreGrasps(context.get(), request, &response).ok());
  ASSERT_GT(response.grasps_size(), 0) << response.empty_reason();
  for (const auto& g : response.grasps()) {
    ASSERT_TRUE(g.has_explanation());
    const grasp::v1::GraspExplanation& e = g.explanation();
    ASSERT_LT(e.nearest_demonstration(), m.demonstrations.rows());
    EXPECT_EQ(m.demonstration_labels[e.nearest_demonstration()], 1);
    EXPECT_GE(e.distance(), 0.0);
    ASSERT_EQ(e.features_size(), 3);
    double squared = 0.0;
    for (int j = 0; j < e.features_size(); ++j) {
      const grasp::v1::FeatureContribution& f = e.features(j);
      EXPECT_THAT(m.feature_names, ::testing::Contains(f.feature()));
      EXPECT_NEAR(f.contribution(), f.lmnn_weight() * (f.value() - f.demonstration_value()), 1e-9);
      if (j > 0) EXPECT_GE(std::abs(e.features(j - 1).contribution()), std::abs(f.contribution()));
      squared += f.contribution() * (f.value() - f.demonstration_value());
    }
    EXPECT_LE(squared, e.distance() * e.distance() * (1 + 1e-9) + 1e-12);  // a part of D_M^2
  }

  // EvaluateGrasps on the returned poses gives the same explanations.
  grasp::v1::EvaluateGraspsRequest evaluate;
  *evaluate.mutable_cloud() = request.cloud();
  evaluate.set_task("handover");
  evaluate.set_explain_features(3);
  *evaluate.mutable_preprocessing() = request.preprocessing();
  evaluate.set_seed(3);
  for (const auto& g : response.grasps()) {
    grasp::v1::Grasp* in = evaluate.add_grasps();
    in->set_id(g.id());
    *in->mutable_position() = g.position();
    *in->mutable_orientation() = g.orientation();
    in->set_width_m(g.width_m());
  }
  grasp::v1::EvaluateGraspsResponse evaluated;
  auto evaluate_context = Context();
  ASSERT_TRUE(t.planner->EvaluateGrasps(evaluate_context.get(), evaluate, &evaluated).ok());
  ASSERT_EQ(evaluated.results_size(), response.grasps_size());
  for (int i = 0; i < evaluated.results_size(); ++i) {
    const auto& e = evaluated.results(i).grasp().explanation();
    EXPECT_EQ(e.nearest_demonstration(), response.grasps(i).explanation().nearest_demonstration());
    EXPECT_NEAR(e.distance(), response.grasps(i).explanation().distance(), 1e-6);
  }

  // Bad values: negative, too large, or without a task.
  for (const auto& [task, n, needle] : std::vector<std::tuple<std::string, int, std::string>>{
           {"handover", -1, "-1"}, {"handover", 5000, "5000"}, {"", 2, "needs a task"}}) {
    grasp::v1::ScoreGraspsRequest bad = request;
    bad.set_task(task);
    bad.set_explain_features(n);
    grasp::v1::ScoreGraspsResponse ignored;
    auto bad_context = Context();
    const grpc::Status status = t.planner->ScoreGrasps(bad_context.get(), bad, &ignored);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << n;
    EXPECT_THAT(status.error_message(), ::testing::HasSubstr(needle));
  }
}

}  // namespace
}  // namespace graspd::testing
