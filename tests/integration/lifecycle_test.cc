// Server lifecycle over gRPC: health, reflection, the bounded worker pool, draining, deadlines,
// and the task-model seam (a fake registry).

#include <future>
#include <thread>

#include <grpcpp/generic/generic_stub.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/worker_pool.h"
#include "tests/integration/test_server.h"

namespace graspd::testing {
namespace {

using ::testing::HasSubstr;
using HealthResponse = grpc::health::v1::HealthCheckResponse;

// Occupies pool workers / queue slots until Release().
class Blocker {
 public:
  Blocker() : released_(promise_.get_future().share()) {}
  ~Blocker() { Release(); }
  std::function<void()> Task() {
    auto f = released_;
    return [f] { f.wait(); };
  }
  void Release() {
    if (!done_) promise_.set_value();
    done_ = true;
  }

 private:
  std::promise<void> promise_;
  std::shared_future<void> released_;
  bool done_ = false;
};

grasp::v1::ScoreGraspsRequest SmallRequest() {
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(LoadCoreCloud("krylon.pcd"));
  request.set_num_candidates(50);
  return request;
}

// Polls `condition` (not a timing assertion: it bounds a wait for a state change).
template <typename F>
bool Eventually(F condition) {
  for (int i = 0; i < 2000; ++i) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return condition();
}

TEST(LifecycleTest, HealthServingThenNotServingOnShutdown) {
  TestServer t = TestServer::Start();
  ASSERT_NE(t.server, nullptr);
  EXPECT_GT(t.server->port(), 0);
  EXPECT_EQ(Health(t.health.get(), ""), HealthResponse::SERVING);
  EXPECT_EQ(Health(t.health.get(), "grasp.v1.GraspPlanner"), HealthResponse::SERVING);

  t.server->EnterDraining();
  EXPECT_EQ(Health(t.health.get(), ""), HealthResponse::NOT_SERVING);
  EXPECT_EQ(Health(t.health.get(), "grasp.v1.GraspPlanner"), HealthResponse::NOT_SERVING);
  // New work is refused while draining.
  grasp::v1::ScoreGraspsResponse response;
  auto context = Context();
  const grpc::Status status = t.planner->ScoreGrasps(context.get(), SmallRequest(), &response);
  EXPECT_EQ(status.error_code(), grpc::UNAVAILABLE);
  EXPECT_THAT(status.error_message(), HasSubstr("shutting down"));
  EXPECT_TRUE(t.server->Shutdown(absl::Seconds(5)));
}

TEST(LifecycleTest, UnknownHealthServiceIsNotFound) {
  TestServer t = TestServer::Start();
  ASSERT_NE(t.server, nullptr);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service("no.such.Service");
  grpc::health::v1::HealthCheckResponse response;
  auto context = Context();
  EXPECT_EQ(t.health->Check(context.get(), request, &response).error_code(), grpc::NOT_FOUND);
}

// Asks the reflection service to list services; returns the call status and the raw reply.
// grpc.reflection.v1alpha.ServerReflectionRequest{list_services: ""} is field 7 (string):
// tag 7 << 3 | 2 = 0x3a, length 0. Sent over a generic bidi call (no reflection stubs ship).
grpc::Status ListServicesViaReflection(const std::shared_ptr<grpc::Channel>& channel, std::string* reply_bytes) {
  grpc::GenericStub stub(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  auto call = stub.PrepareCall(&context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  void* tag = nullptr;
  bool ok = false;
  auto step = [&](std::intptr_t expected) {
    EXPECT_TRUE(cq.Next(&tag, &ok));
    EXPECT_EQ(tag, reinterpret_cast<void*>(expected));
    return ok;
  };
  call->StartCall(reinterpret_cast<void*>(1));
  if (step(1)) {
    const char request_bytes[] = {0x3a, 0x00};
    grpc::Slice slice(request_bytes, sizeof request_bytes);
    grpc::ByteBuffer request(&slice, 1);
    call->Write(request, reinterpret_cast<void*>(2));
    if (step(2)) {
      call->WritesDone(reinterpret_cast<void*>(3));
      step(3);
      grpc::ByteBuffer reply;
      call->Read(&reply, reinterpret_cast<void*>(4));
      if (step(4)) {
        std::vector<grpc::Slice> slices;
        if (reply.Dump(&slices).ok()) {
          for (const grpc::Slice& s : slices) reply_bytes->append(reinterpret_cast<const char*>(s.begin()), s.size());
        }
      }
    }
  }
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(5));
  step(5);
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  return status;
}

TEST(LifecycleTest, ReflectionListsTheServices) {
  TestServer t = TestServer::Start();
  ASSERT_NE(t.server, nullptr);
  std::string bytes;
  const grpc::Status status = ListServicesViaReflection(t.channel, &bytes);
  EXPECT_TRUE(status.ok()) << status.error_message();
  EXPECT_THAT(bytes, HasSubstr("grasp.v1.GraspPlanner"));
  EXPECT_THAT(bytes, HasSubstr("grpc.health.v1.Health"));
}

TEST(LifecycleTest, ReflectionCanBeDisabled) {
  server::ServerOptions options = TestOptions();
  options.enable_reflection = false;
  TestServer t = TestServer::Start(options);
  ASSERT_NE(t.server, nullptr);
  std::string bytes;
  EXPECT_EQ(ListServicesViaReflection(t.channel, &bytes).error_code(), grpc::UNIMPLEMENTED);
}

TEST(LifecycleTest, FullWorkerQueueIsResourceExhausted) {
  server::ServerOptions options = TestOptions();
  options.worker_threads = 1;
  options.queue_capacity = 1;
  TestServer t = TestServer::Start(options);
  ASSERT_NE(t.server, nullptr);
  server::WorkerPool* pool = t.server->worker_pool_for_testing();
  Blocker blocker;
  ASSERT_TRUE(pool->TrySubmit(blocker.Task()).ok());  // occupies the only worker
  ASSERT_TRUE(pool->TrySubmit(blocker.Task()).ok());  // fills the queue

  grasp::v1::ScoreGraspsResponse response;
  auto context = Context();
  const grpc::Status status = t.planner->ScoreGrasps(context.get(), SmallRequest(), &response);
  EXPECT_EQ(status.error_code(), grpc::RESOURCE_EXHAUSTED);
  EXPECT_THAT(status.error_message(), HasSubstr("all 1 workers are busy and the queue is full (capacity 1)"));
  EXPECT_EQ(t.server->in_flight(), 0);

  blocker.Release();
  ASSERT_TRUE(Eventually([&] { return pool->pending() == 0; }));
  auto retry = Context();
  EXPECT_TRUE(t.planner->ScoreGrasps(retry.get(), SmallRequest(), &response).ok());
}

TEST(LifecycleTest, ShutdownDrainsAnInFlightRequest) {
  server::ServerOptions options = TestOptions();
  options.worker_threads = 1;
  TestServer t = TestServer::Start(options);
  ASSERT_NE(t.server, nullptr);
  Blocker blocker;
  ASSERT_TRUE(t.server->worker_pool_for_testing()->TrySubmit(blocker.Task()).ok());

  // The request is accepted and queued behind the blocker.
  grasp::v1::ScoreGraspsResponse response;
  grpc::Status status;
  std::promise<void> done;
  auto context = Context();
  const grasp::v1::ScoreGraspsRequest request = SmallRequest();
  t.planner->async()->ScoreGrasps(context.get(), &request, &response,
                                  [&](grpc::Status s) {
                                    status = s;
                                    done.set_value();
                                  });
  ASSERT_TRUE(Eventually([&] { return t.server->in_flight() == 1; }));

  std::future<bool> drained = std::async(std::launch::async, [&] { return t.server->Shutdown(absl::Seconds(60)); });
  ASSERT_TRUE(Eventually([&] { return Health(t.health.get(), "") == HealthResponse::NOT_SERVING; }));
  blocker.Release();
  done.get_future().wait();
  EXPECT_TRUE(status.ok()) << status.error_message();
  EXPECT_GT(response.grasps_size(), 0);
  EXPECT_TRUE(drained.get());
}

TEST(LifecycleTest, DeadlinePassedInTheQueueIsNotWorkedOn) {
  server::ServerOptions options = TestOptions();
  options.worker_threads = 1;
  TestServer t = TestServer::Start(options);
  ASSERT_NE(t.server, nullptr);
  Blocker blocker;
  ASSERT_TRUE(t.server->worker_pool_for_testing()->TrySubmit(blocker.Task()).ok());
  grasp::v1::ScoreGraspsResponse response;
  auto context = Context(std::chrono::milliseconds(300));
  const grpc::Status status = t.planner->ScoreGrasps(context.get(), SmallRequest(), &response);
  EXPECT_EQ(status.error_code(), grpc::DEADLINE_EXCEEDED);
  blocker.Release();
  // The worker sees the passed deadline, finishes the call without running the pipeline.
  EXPECT_TRUE(Eventually([&] { return t.server->in_flight() == 0; }));
}

TEST(LifecycleTest, ListTasksIsEmptyWithoutModels) {
  TestServer t = TestServer::Start();
  ASSERT_NE(t.server, nullptr);
  grasp::v1::ListTasksResponse response;
  auto context = Context();
  ASSERT_TRUE(t.planner->ListTasks(context.get(), grasp::v1::ListTasksRequest(), &response).ok());
  EXPECT_EQ(response.tasks_size(), 0);
}

// ---- the task-model seam ----

// Accepts every other grasp; knn_vote = row / n, p_success = 1 - knn_vote, rank by p_success.
class FakeModel final : public server::TaskModel {
 public:
  FakeModel() {
    info_.task = "pouring";
    info_.version = "3";
    info_.training_metrics = {{"cv_accuracy", 0.9}};
    info_.gripper = "parallel_jaw_85";
  }
  const server::TaskInfo& info() const override { return info_; }
  absl::StatusOr<std::vector<server::TaskScores>> Score(const grasp::PlanResult& plan) const override {
    return Make(plan.grasps.size());
  }
  absl::StatusOr<std::vector<server::TaskScores>> Score(const grasp::EvaluateResult& r) const override {
    return Make(r.reasons.size());
  }

 private:
  static std::vector<server::TaskScores> Make(std::size_t n) {
    std::vector<server::TaskScores> out(n);
    for (std::size_t i = 0; i < n; ++i) {
      out[i].knn_vote = static_cast<double>(i) / n;
      out[i].p_success = 1.0 - *out[i].knn_vote;
      out[i].accepted = i % 2 == 0;
      out[i].rank_key = *out[i].knn_vote;  // reverses the geometric order
    }
    return out;
  }
  server::TaskInfo info_;
};

class FakeRegistry final : public server::ModelRegistry {
 public:
  std::vector<server::TaskInfo> ListTasks() const override { return {model_->info()}; }
  std::shared_ptr<const server::TaskModel> Find(const std::string& task) const override {
    return task == "pouring" ? model_ : nullptr;
  }

 private:
  std::shared_ptr<const server::TaskModel> model_ = std::make_shared<FakeModel>();
};

TEST(LifecycleTest, TaskModelScoresFilterAndOrderTheAnswer) {
  TestServer t = TestServer::Start(TestOptions(), std::make_shared<FakeRegistry>());
  ASSERT_NE(t.server, nullptr);
  grasp::v1::ListTasksResponse tasks;
  auto list_context = Context();
  ASSERT_TRUE(t.planner->ListTasks(list_context.get(), grasp::v1::ListTasksRequest(), &tasks).ok());
  ASSERT_EQ(tasks.tasks_size(), 1);
  EXPECT_EQ(tasks.tasks(0).task(), "pouring");
  EXPECT_EQ(tasks.tasks(0).status(), grasp::v1::SERVING);
  EXPECT_DOUBLE_EQ(tasks.tasks(0).training_metrics().at("cv_accuracy"), 0.9);

  grasp::v1::ScoreGraspsRequest request = SmallRequest();
  request.set_task("pouring");
  request.set_max_grasps(1000);
  grasp::v1::ScoreGraspsResponse r;
  auto context = Context();
  ASSERT_TRUE(t.planner->ScoreGrasps(context.get(), request, &r).ok());
  ASSERT_GT(r.grasps_size(), 1);
  EXPECT_EQ(r.task_model_version(), "3");
  // knn_vote and p_success are set; kde and the variance are not, and are reported absent.
  std::set<std::string> absent;
  for (const auto& a : r.absent_scores()) {
    absent.insert(a.score());
    EXPECT_THAT(a.reason(), HasSubstr("task model 'pouring' version 3 does not compute"));
  }
  EXPECT_EQ(absent, (std::set<std::string>{"kde_log_likelihood", "p_success_variance", "success_rank"}));
  const std::uint32_t collision_free = r.counts().returned() + r.counts().rejected_by_task();
  EXPECT_EQ(r.counts().rejected_by_task(), collision_free / 2);
  for (int i = 0; i + 1 < r.grasps_size(); ++i) {
    ASSERT_TRUE(r.grasps(i).scores().has_knn_vote());
    EXPECT_GT(r.grasps(i).scores().knn_vote(), r.grasps(i + 1).scores().knn_vote());
    EXPECT_NEAR(r.grasps(i).scores().p_success(), 1.0 - r.grasps(i).scores().knn_vote(), 1e-12);
  }

  // Another task is still NOT_FOUND, and the message lists the loaded ones.
  request.set_task("handover");
  auto context2 = Context();
  const grpc::Status status = t.planner->ScoreGrasps(context2.get(), request, &r);
  EXPECT_EQ(status.error_code(), grpc::NOT_FOUND);
  EXPECT_THAT(status.error_message(), HasSubstr("loaded: pouring"));
}

}  // namespace
}  // namespace graspd::testing
