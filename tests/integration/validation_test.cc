// ScoreGraspsRequest.validation: the server shake-tests the best grasps of its answer on a
// reconstruction of the cloud it planned on and reorders them by how often they held. Checked
// against the real GripperSim.ShakeTest of the same grasps on the same points, on the real mug
// with the shipped handover model.

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/v1/gripper_sim.grpc.pb.h"
#include "server/answer_validation.h"
#include "server/convert.h"
#include "server/model_repository.h"
#include "server/validate.h"
#include "tests/integration/test_server.h"

namespace graspd::testing {
namespace {

using ::testing::HasSubstr;

constexpr int kTrials = 4;

// The grasps of an answer, poses and scores, as bytes (for exact comparisons).
std::string Serialized(const google::protobuf::RepeatedPtrField<grasp::v1::Grasp>& grasps) {
  std::string out;
  for (const auto& g : grasps) out += g.SerializeAsString();
  return out;
}

class ValidationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto repository = server::ModelRepository::Open(
        server::ModelRepositoryOptions::ForFeatureExtractor(std::string(GRASPD_SOURCE_DIR) + "/models/zoo"));
    ASSERT_TRUE(repository.ok()) << repository.status();
    registry_ = new std::shared_ptr<const server::ModelRegistry>(std::move(*repository));
    server_ = new TestServer(TestServer::Start(TestOptions(), *registry_));
  }
  static void TearDownTestSuite() {
    delete server_;
    delete registry_;
    server_ = nullptr;
    registry_ = nullptr;
  }

  // The README demo's request: handover on the real mug, table plane removed.
  static grasp::v1::ScoreGraspsRequest MugRequest(int max_grasps, int top_k) {
    grasp::v1::ScoreGraspsRequest request;
    *request.mutable_cloud() = PackedCloud(LoadCoreCloud("table_mug.pcd"));
    request.set_task("handover");
    request.set_max_grasps(max_grasps);
    request.set_seed(3);
    request.mutable_preprocessing()->set_remove_table_plane(true);
    request.mutable_validation()->set_top_k(top_k);
    request.mutable_validation()->set_num_trials(kTrials);
    return request;
  }

  static grasp::v1::ScoreGraspsResponse Score(const grasp::v1::ScoreGraspsRequest& request) {
    grasp::v1::ScoreGraspsResponse response;
    auto context = Context();
    const grpc::Status status = server_->planner->ScoreGrasps(context.get(), request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response;
  }

  // GripperSim.ShakeTest of `grasps` on the points the server plans `request` on (its own
  // preprocessing, redone here with the options it resolves), as convex pieces, seeded as the
  // server seeds validation: held fraction by grasp id.
  static std::map<std::uint32_t, double> ShakeOnPreparedCloud(const grasp::v1::ScoreGraspsRequest& request,
                                                              const grasp::v1::ScoreGraspsResponse& answer) {
    std::map<std::uint32_t, double> rates;
    const server::ServerOptions options = TestOptions();
    auto checked = server::ValidateScoreRequest(request, options, **registry_);
    EXPECT_TRUE(checked.ok()) << checked.status();
    if (!checked.ok()) return rates;
    std::size_t dropped = 0;
    auto cloud = server::DecodeCloud(request.cloud(), checked->layout, &dropped);
    EXPECT_TRUE(cloud.ok()) << cloud.status();
    auto prepared = grasp::Preprocess(*cloud, checked->plan.preprocess);
    EXPECT_TRUE(prepared.ok()) << prepared.status();
    if (!cloud.ok() || !prepared.ok()) return rates;

    grasp::v1::ShakeTestRequest shake;
    grasp::PointCloud points;
    points.points = (*prepared)->cloud.points;
    client::EncodePacked(points, shake.mutable_object()->mutable_cloud());
    shake.mutable_object()->set_cloud_model(grasp::v1::CONVEX_PIECES);
    shake.set_num_trials(request.validation().num_trials());
    shake.set_seed(request.seed());
    for (const auto& g : answer.grasps()) *shake.add_grasps() = g;
    auto sim = grasp::v1::GripperSim::NewStub(server_->channel);
    grasp::v1::ShakeTestResponse response;
    auto context = Context();
    const grpc::Status status = sim->ShakeTest(context.get(), shake, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    for (const auto& r : response.results()) rates[r.grasp_id()] = r.success_rate();
    return rates;
  }

  static std::vector<std::uint32_t> Ids(const grasp::v1::ScoreGraspsResponse& r) {
    std::vector<std::uint32_t> ids;
    for (const auto& g : r.grasps()) ids.push_back(g.id());
    return ids;
  }

  static std::shared_ptr<const server::ModelRegistry>* registry_;
  static TestServer* server_;
};

std::shared_ptr<const server::ModelRegistry>* ValidationTest::registry_ = nullptr;
TestServer* ValidationTest::server_ = nullptr;

TEST_F(ValidationTest, ReordersTheTopGraspsByTheirShakeTestsOnThePreparedCloud) {
  const grasp::v1::ScoreGraspsRequest plain_request = MugRequest(5, 0);
  const grasp::v1::ScoreGraspsResponse plain = Score(plain_request);
  ASSERT_EQ(plain.grasps_size(), 5) << plain.empty_reason();
  EXPECT_FALSE(plain.has_validation());
  EXPECT_EQ(plain.timings().validation_ms(), 0.0);
  for (const auto& g : plain.grasps()) EXPECT_FALSE(g.scores().has_validated_success_rate());

  const grasp::v1::ScoreGraspsRequest request = MugRequest(5, 5);
  const grasp::v1::ScoreGraspsResponse validated = Score(request);
  ASSERT_EQ(validated.grasps_size(), 5);
  ASSERT_TRUE(validated.has_validation());
  EXPECT_EQ(validated.validation().grasps_validated(), 5);
  EXPECT_EQ(validated.validation().trials_per_grasp(), kTrials);
  EXPECT_EQ(validated.validation().cloud_model(), grasp::v1::CONVEX_PIECES);
  EXPECT_TRUE(validated.validation().skipped_reason().empty()) << validated.validation().skipped_reason();
  EXPECT_GT(validated.validation().object_mass_kg(), 0.0);
  EXPECT_GT(validated.timings().validation_ms(), 0.0);

  // The same five grasps, reordered: by rate, most first; equal rates keep the task order.
  std::vector<std::uint32_t> plain_ids = Ids(plain), validated_ids = Ids(validated);
  std::map<std::uint32_t, int> task_rank;
  for (int i = 0; i < plain.grasps_size(); ++i) task_rank[plain.grasps(i).id()] = i;
  std::sort(plain_ids.begin(), plain_ids.end());
  std::sort(validated_ids.begin(), validated_ids.end());
  EXPECT_EQ(validated_ids, plain_ids);
  for (int i = 0; i + 1 < validated.grasps_size(); ++i) {
    const auto& a = validated.grasps(i);
    const auto& b = validated.grasps(i + 1);
    ASSERT_TRUE(a.scores().has_validated_success_rate());
    ASSERT_TRUE(b.scores().has_validated_success_rate());
    EXPECT_GE(a.scores().validated_success_rate(), b.scores().validated_success_rate());
    if (a.scores().validated_success_rate() == b.scores().validated_success_rate()) {
      EXPECT_LT(task_rank[a.id()], task_rank[b.id()]) << "tie between ids " << a.id() << " and " << b.id();
    }
  }

  // Each rate is the simulator's own shake test of that grasp on the points planned on.
  const std::map<std::uint32_t, double> expected = ShakeOnPreparedCloud(request, validated);
  ASSERT_EQ(expected.size(), 5u);
  for (const auto& g : validated.grasps()) {
    EXPECT_EQ(g.scores().validated_success_rate(), expected.at(g.id())) << "grasp id " << g.id();
    EXPECT_EQ(g.scores().validated_success_rate() * kTrials, std::round(g.scores().validated_success_rate() * kTrials));
  }

  // Same request, same answer.
  EXPECT_EQ(Ids(Score(request)), Ids(validated));
}

TEST_F(ValidationTest, ChoosesAmongTopKBeforeMaxGraspsAndLeavesTheRestInTaskOrder) {
  const grasp::v1::ScoreGraspsResponse five = Score(MugRequest(5, 5));
  ASSERT_EQ(five.grasps_size(), 5);

  // Two returned of five validated: the two best validated.
  const grasp::v1::ScoreGraspsResponse two = Score(MugRequest(2, 5));
  ASSERT_EQ(two.grasps_size(), 2);
  EXPECT_EQ(two.validation().grasps_validated(), 5);
  const std::vector<std::uint32_t> five_ids = Ids(five);
  EXPECT_EQ(Ids(two), std::vector<std::uint32_t>(five_ids.begin(), five_ids.begin() + 2));

  // Two validated of five returned: grasps 3 to 5 are the task order's, without a rate.
  const grasp::v1::ScoreGraspsResponse plain = Score(MugRequest(5, 0));
  const grasp::v1::ScoreGraspsResponse first_two = Score(MugRequest(5, 2));
  ASSERT_EQ(first_two.grasps_size(), 5);
  EXPECT_EQ(first_two.validation().grasps_validated(), 2);
  for (int i = 2; i < 5; ++i) {
    EXPECT_EQ(first_two.grasps(i).id(), plain.grasps(i).id());
    EXPECT_FALSE(first_two.grasps(i).scores().has_validated_success_rate());
  }
  std::vector<std::uint32_t> head = {first_two.grasps(0).id(), first_two.grasps(1).id()};
  std::sort(head.begin(), head.end());
  std::vector<std::uint32_t> plain_head = {plain.grasps(0).id(), plain.grasps(1).id()};
  std::sort(plain_head.begin(), plain_head.end());
  EXPECT_EQ(head, plain_head);
}

TEST_F(ValidationTest, TaskAgnosticAnswersAreValidatedToo) {
  grasp::v1::ScoreGraspsRequest request = MugRequest(1, 3);
  request.set_task("");
  const grasp::v1::ScoreGraspsResponse one = Score(request);
  ASSERT_EQ(one.grasps_size(), 1);
  EXPECT_EQ(one.validation().grasps_validated(), 3);
  ASSERT_TRUE(one.grasps(0).scores().has_validated_success_rate());

  request.set_max_grasps(3);
  const grasp::v1::ScoreGraspsResponse three = Score(request);
  ASSERT_EQ(three.grasps_size(), 3);
  EXPECT_EQ(three.grasps(0).id(), one.grasps(0).id());
  for (const auto& g : three.grasps()) {
    EXPECT_LE(g.scores().validated_success_rate(), one.grasps(0).scores().validated_success_rate());
  }
}

TEST_F(ValidationTest, BadOptionsNameTheValueAndTheServerKeepsServing) {
  struct Case {
    int top_k, trials, cloud_model;
    grpc::StatusCode code;
    const char* says;
  };
  const Case cases[] = {
      {-1, 4, 0, grpc::StatusCode::INVALID_ARGUMENT, "validation.top_k must be >= 0 (0 = no validation), got -1"},
      {2, -3, 0, grpc::StatusCode::INVALID_ARGUMENT, "validation.num_trials must be >= 0 (0 = 10), got -3"},
      {60, 0, 0, grpc::StatusCode::RESOURCE_EXHAUSTED,
       "validation.top_k 60 x num_trials 10 = 600 trials, over the server cap max_sim_trials 500"},
      {2, 4, 42, grpc::StatusCode::INVALID_ARGUMENT, "validation.cloud_model 42 is not a grasp.v1.CloudModel value"},
  };
  for (const Case& c : cases) {
    grasp::v1::ScoreGraspsRequest request = MugRequest(5, c.top_k);
    request.mutable_validation()->set_num_trials(c.trials);
    request.mutable_validation()->set_cloud_model(static_cast<grasp::v1::CloudModel>(c.cloud_model));
    grasp::v1::ScoreGraspsResponse response;
    auto context = Context();
    const grpc::Status status = server_->planner->ScoreGrasps(context.get(), request, &response);
    EXPECT_EQ(status.error_code(), c.code) << c.says;
    EXPECT_THAT(status.error_message(), HasSubstr(c.says));
  }
  EXPECT_EQ(Score(MugRequest(5, 0)).grasps_size(), 5);
}

TEST_F(ValidationTest, ADeadlineStopsTheShakeTestsAndTheServerKeepsServing) {
  // 50 x 10 trials take many seconds; the deadline passes during them (or earlier on a slow
  // build). Two such calls would hold both workers of the test server that long unless the
  // shake tests stop at the deadline; then the third call, with a 15 s deadline, could not run.
  grasp::v1::ScoreGraspsRequest request = MugRequest(50, 50);
  request.mutable_validation()->set_num_trials(10);
  for (int call = 0; call < 2; ++call) {
    grasp::v1::ScoreGraspsResponse response;
    auto context = Context(std::chrono::milliseconds(400));
    const grpc::Status status = server_->planner->ScoreGrasps(context.get(), request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
  }
  grasp::v1::ScoreGraspsResponse after;
  auto context = Context(std::chrono::seconds(15));
  const grpc::Status status = server_->planner->ScoreGrasps(context.get(), MugRequest(5, 1), &after);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(after.validation().grasps_validated(), 1);
}

TEST(ValidationSkippedTest, ACloudTheSimulatorRefusesIsReturnedInTaskOrderWithTheReason) {
  server::ServerOptions options = TestOptions();
  options.limits.max_sim_cloud_points = 50;  // the prepared mug has hundreds of points
  TestServer t = TestServer::Start(options);
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(LoadCoreCloud("table_mug.pcd"));
  request.set_max_grasps(4);
  request.set_seed(3);
  request.mutable_preprocessing()->set_remove_table_plane(true);
  grasp::v1::ScoreGraspsResponse plain;
  auto plain_context = Context();
  ASSERT_TRUE(t.planner->ScoreGrasps(plain_context.get(), request, &plain).ok());
  ASSERT_EQ(plain.grasps_size(), 4);

  request.mutable_validation()->set_top_k(4);
  grasp::v1::ScoreGraspsResponse skipped;
  auto context = Context();
  ASSERT_TRUE(t.planner->ScoreGrasps(context.get(), request, &skipped).ok());
  EXPECT_THAT(skipped.validation().skipped_reason(), HasSubstr("over the cap of 50"));
  EXPECT_EQ(skipped.validation().grasps_validated(), 0);
  ASSERT_EQ(skipped.grasps_size(), 4);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(skipped.grasps(i).id(), plain.grasps(i).id());
    EXPECT_FALSE(skipped.grasps(i).scores().has_validated_success_rate());
  }
}

// The trials of one validation are spread over ServerOptions::validation_threads threads; the
// answer is the same for any count (each trial is a pure function of its index).
TEST(ValidationThreadsTest, TheAnswerDoesNotDependOnTheThreadCount) {
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(LoadCoreCloud("table_mug.pcd"));
  request.set_max_grasps(4);
  request.set_seed(8);
  request.mutable_preprocessing()->set_remove_table_plane(true);
  request.mutable_validation()->set_top_k(4);
  request.mutable_validation()->set_num_trials(3);
  std::vector<std::string> answers;
  for (int threads : {1, 2, 5}) {
    server::ServerOptions options = TestOptions();
    options.validation_threads = threads;
    TestServer t = TestServer::Start(options);
    grasp::v1::ScoreGraspsResponse response;
    auto context = Context();
    ASSERT_TRUE(t.planner->ScoreGrasps(context.get(), request, &response).ok());
    ASSERT_EQ(response.validation().grasps_validated(), 4) << threads;
    for (const auto& g : response.grasps()) ASSERT_TRUE(g.scores().has_validated_success_rate()) << threads;
    answers.push_back(Serialized(response.grasps()));
  }
  EXPECT_EQ(answers[1], answers[0]);
  EXPECT_EQ(answers[2], answers[0]);
}

TEST(OrderByRateTest, MostHeldFirstAndTiesInTheGivenOrder) {
  EXPECT_EQ(server::OrderByRate({0.2, 0.9, 0.2, 1.0, 0.9}), (std::vector<std::size_t>{3, 1, 4, 0, 2}));
  EXPECT_EQ(server::OrderByRate({}), std::vector<std::size_t>{});
  EXPECT_EQ(server::OrderByRate({0.5, 0.5, 0.5}), (std::vector<std::size_t>{0, 1, 2}));
}

}  // namespace
}  // namespace graspd::testing
