// The task models shipped in models/zoo/ (scripts/make-models.sh) load with the running feature
// extractor and give task-aware answers on the bundled real clouds.

#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/model_repository.h"
#include "tests/integration/test_server.h"

namespace graspd::testing {
namespace {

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
  request.set_task("pouring");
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
  }
}

}  // namespace
}  // namespace graspd::testing
