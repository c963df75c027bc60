// graspd as a child process: startup line with the bound port, health, SIGTERM with a request
// in flight (it completes, the process exits 0), JSON logs and a config file.

#include <signal.h>

#include <cstdio>
#include <fstream>
#include <future>
#include <regex>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/integration/test_server.h"

namespace graspd::testing {
namespace {

using ::testing::HasSubstr;

// Waits for the whole line "graspd listening on 127.0.0.1:PORT" and returns PORT (0 if none).
int WaitForPort(Child* child) {
  static const std::regex kLine(R"(graspd listening on 127\.0\.0\.1:(\d+)[^\d])");
  std::smatch m;
  const bool found = child->WaitUntil([&](const std::string& out) { return std::regex_search(out, m, kLine); },
                                      std::chrono::seconds(30));
  if (!found) return 0;
  std::regex_search(child->output(), m, kLine);
  return std::stoi(m[1].str());
}

std::unique_ptr<grasp::v1::GraspPlanner::Stub> Planner(int port) {
  grpc::ChannelArguments args;
  args.SetMaxSendMessageSize(64 << 20);
  auto channel = grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials(), args);
  return grasp::v1::GraspPlanner::NewStub(channel);
}

TEST(GraspdProcessTest, SigtermDrainsTheInFlightRequestAndExitsZero) {
  Child graspd({BinPath("graspd"), "--listen", "127.0.0.1:0", "--models", "/nonexistent-models",
                "--log-level", "debug", "--workers", "1"});
  const int port = WaitForPort(&graspd);
  ASSERT_GT(port, 0) << graspd.output();
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  auto health = grpc::health::v1::Health::NewStub(channel);
  EXPECT_EQ(Health(health.get(), ""), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(Health(health.get(), "grasp.v1.GraspPlanner"), grpc::health::v1::HealthCheckResponse::SERVING);

  // A heavy request: the large scene, all candidates the cap allows, metrics on.
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(LoadCoreCloud("table_mug.pcd"));
  request.set_num_candidates(5000);
  request.set_return_metrics(true);
  request.set_return_features(true);
  request.mutable_preprocessing()->set_voxel_size_m(0.002);
  auto planner = Planner(port);
  grasp::v1::ScoreGraspsResponse response;
  grpc::Status status;
  std::promise<void> done;
  auto context = Context();
  planner->async()->ScoreGrasps(context.get(), &request, &response, [&](grpc::Status s) {
    status = s;
    done.set_value();
  });
  ASSERT_TRUE(graspd.WaitForOutput("ScoreGrasps started on a worker", std::chrono::seconds(30))) << graspd.output();
  ASSERT_EQ(kill(graspd.pid(), SIGTERM), 0);

  EXPECT_EQ(graspd.Wait(std::chrono::seconds(120)), 0) << graspd.output();
  done.get_future().wait();
  EXPECT_TRUE(status.ok()) << status.error_code() << ": " << status.error_message();
  EXPECT_EQ(response.frame_id(), "camera");
  EXPECT_THAT(graspd.output(), HasSubstr("received signal 15"));
  EXPECT_THAT(graspd.output(), HasSubstr("draining: health NOT_SERVING, 1 request(s) in flight"));
  EXPECT_THAT(graspd.output(), HasSubstr("all requests drained"));
}

TEST(GraspdProcessTest, ConfigFileAddsGrippersAndJsonLogs) {
  const std::string path = ::testing::TempDir() + "/graspd-test-config.json";
  {
    std::ofstream out(path);
    out << R"({
      "listen": "127.0.0.1:0",
      "log": {"format": "json", "level": "info"},
      "limits": {"max_points": 100000, "max_candidates": 800},
      "grippers": [{"name": "wide_140", "max_width_m": 0.14, "finger_length_m": 0.05}]
    })";
  }
  Child graspd({BinPath("graspd"), "--config", path, "--models", "/nonexistent-models"});
  const int port = WaitForPort(&graspd);
  ASSERT_GT(port, 0) << graspd.output();
  // Every line is a JSON object; the listening line carries the message.
  bool found = false;
  std::istringstream lines(graspd.output());
  for (std::string line; std::getline(lines, line);) {
    if (line.empty()) continue;
    nlohmann::json j;
    ASSERT_NO_THROW(j = nlohmann::json::parse(line)) << line;
    EXPECT_TRUE(j.contains("level") && j.contains("ts")) << line;
    found = found || j.value("msg", "").find("graspd listening on 127.0.0.1:") == 0;
  }
  EXPECT_TRUE(found) << graspd.output();

  auto planner = Planner(port);
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(LoadCoreCloud("krylon.pcd"));
  request.set_gripper("wide_140");
  request.set_num_candidates(100);
  grasp::v1::ScoreGraspsResponse response;
  auto context = Context();
  ASSERT_TRUE(planner->ScoreGrasps(context.get(), request, &response).ok());
  EXPECT_EQ(response.gripper().name(), "wide_140");
  EXPECT_DOUBLE_EQ(response.gripper().max_width_m(), 0.14);
  EXPECT_DOUBLE_EQ(response.gripper().finger_length_m(), 0.05);
  EXPECT_DOUBLE_EQ(response.gripper().finger_width_m(), grasp::GripperSpec{}.finger_width_m);
  // The configured cap applies.
  request.set_num_candidates(801);
  auto context2 = Context();
  const grpc::Status capped = planner->ScoreGrasps(context2.get(), request, &response);
  EXPECT_EQ(capped.error_code(), grpc::RESOURCE_EXHAUSTED);
  EXPECT_THAT(capped.error_message(), HasSubstr("max_candidates 800"));

  ASSERT_EQ(kill(graspd.pid(), SIGINT), 0);
  EXPECT_EQ(graspd.Wait(std::chrono::seconds(30)), 0) << graspd.output();
  std::remove(path.c_str());
}

// --gp-max-scored reaches the model repository: with the shipped models the GP scores only the
// two best accepted grasps by KDE.
TEST(GraspdProcessTest, GpMaxScoredFlagLimitsTheScoredGrasps) {
  Child graspd({BinPath("graspd"), "--listen", "127.0.0.1:0", "--models", std::string(GRASPD_SOURCE_DIR) + "/models/zoo",
                "--gp-max-scored", "2"});
  const int port = WaitForPort(&graspd);
  ASSERT_GT(port, 0) << graspd.output();
  auto planner = Planner(port);
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(LoadCoreCloud("table_mug.pcd"));
  request.set_task("handover");
  request.set_max_grasps(1000);
  request.set_seed(3);
  request.mutable_preprocessing()->set_remove_table_plane(true);
  grasp::v1::ScoreGraspsResponse response;
  auto context = Context(std::chrono::seconds(60));
  ASSERT_TRUE(planner->ScoreGrasps(context.get(), request, &response).ok());
  ASSERT_GT(response.grasps_size(), 2);
  int scored = 0;
  for (const auto& g : response.grasps()) scored += g.scores().has_p_success() ? 1 : 0;
  EXPECT_EQ(scored, 2);
  ASSERT_EQ(kill(graspd.pid(), SIGINT), 0);
  EXPECT_EQ(graspd.Wait(std::chrono::seconds(30)), 0) << graspd.output();
}

TEST(GraspdProcessTest, BadConfigExitsWithTheReason) {
  const std::string path = ::testing::TempDir() + "/graspd-bad-config.json";
  {
    std::ofstream out(path);
    out << R"({"limits": {"max_point": 5}})";
  }
  Child graspd({BinPath("graspd"), "--config", path});
  EXPECT_EQ(graspd.Wait(std::chrono::seconds(30)), 2);
  EXPECT_THAT(graspd.output(), HasSubstr("unknown key 'limits.max_point'"));
  std::remove(path.c_str());
}

TEST(GraspdProcessTest, PortInUseFailsToStart) {
  TestServer t = TestServer::Start();
  ASSERT_NE(t.server, nullptr);
  Child graspd({BinPath("graspd"), "--listen", t.server->address(), "--models", "/nonexistent-models"});
  EXPECT_EQ(graspd.Wait(std::chrono::seconds(30)), 1);
  EXPECT_THAT(graspd.output(), HasSubstr("cannot listen on"));
}

}  // namespace
}  // namespace graspd::testing
