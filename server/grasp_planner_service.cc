#include "server/grasp_planner_service.h"

#include <chrono>
#include <utility>

#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "server/convert.h"
#include "server/planner_calls.h"
#include "server/validate.h"

namespace graspd::server {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Stops the pipeline between stages once the call's deadline has passed or it was cancelled.
grasp::StopCheck MakeStopCheck(grpc::CallbackServerContext* context) {
  const std::chrono::system_clock::time_point deadline = context->deadline();
  return [context, deadline]() -> absl::Status {
    if (std::chrono::system_clock::now() > deadline) {
      return absl::DeadlineExceededError("the call's deadline passed before the request finished");
    }
    if (context->IsCancelled()) return absl::CancelledError("the call was cancelled");
    return absl::OkStatus();
  };
}

void LogOutcome(const char* method, const grpc::CallbackServerContext* context, const absl::Status& status,
                double total_ms, std::size_t results) {
  if (status.ok()) {
    spdlog::debug("{} ok peer={} results={} total_ms={:.2f}", method, context->peer(), results, total_ms);
  } else if (status.code() == absl::StatusCode::kInternal || status.code() == absl::StatusCode::kUnknown) {
    spdlog::error("{} {} peer={}: {}", method, absl::StatusCodeToString(status.code()), context->peer(),
                  std::string(status.message()));
  } else {
    spdlog::info("{} {} peer={}: {}", method, absl::StatusCodeToString(status.code()), context->peer(),
                 std::string(status.message()));
  }
}

std::size_t ResultCount(const grasp::v1::ScoreGraspsResponse& r) { return r.grasps_size(); }
std::size_t ResultCount(const grasp::v1::EvaluateGraspsResponse& r) { return r.results_size(); }

}  // namespace

GraspPlannerService::GraspPlannerService(ServerOptions options, std::shared_ptr<const ModelRegistry> registry,
                                         WorkerPool* pool, RequestTracker* tracker)
    : options_(std::move(options)), registry_(std::move(registry)), pool_(pool), tracker_(tracker) {}

namespace {

// The shared shape of ScoreGrasps and EvaluateGrasps: the validated request goes to the pool;
// the worker runs `run(validated, stop)`, which fills the response, and calls Finish.
// The caller has done tracker->TryBegin(); every path ends it exactly once, after Finish.
template <typename Validated, typename Response, typename Run>
grpc::ServerUnaryReactor* StartCall(const char* method, grpc::CallbackServerContext* context, WorkerPool* pool,
                                    RequestTracker* tracker, absl::StatusOr<Validated> validated,
                                    Response* response, Run run) {
  const Clock::time_point arrival = Clock::now();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (!validated.ok()) {
    LogOutcome(method, context, validated.status(), MsSince(arrival), 0);
    reactor->Finish(ToGrpcStatus(validated.status()));
    tracker->End();
    return reactor;
  }
  auto shared = std::make_shared<Validated>(*std::move(validated));
  absl::Status submitted = pool->TrySubmit([=]() {
    const double queue_ms = MsSince(arrival);
    spdlog::debug("{} started on a worker peer={} queue_ms={:.2f}", method, context->peer(), queue_ms);
    const grasp::StopCheck stop = MakeStopCheck(context);
    absl::Status status = stop();  // the deadline may have passed in the queue
    if (status.ok()) status = run(*shared, stop);
    if (status.ok()) {
      response->mutable_timings()->set_queue_ms(queue_ms);
      response->mutable_timings()->set_total_ms(MsSince(arrival));
    }
    LogOutcome(method, context, status, MsSince(arrival), status.ok() ? ResultCount(*response) : 0);
    reactor->Finish(ToGrpcStatus(status));
    tracker->End();
  });
  if (!submitted.ok()) {
    LogOutcome(method, context, submitted, MsSince(arrival), 0);
    reactor->Finish(ToGrpcStatus(submitted));
    tracker->End();
  }
  return reactor;
}

grpc::ServerUnaryReactor* Refuse(grpc::CallbackServerContext* context) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "graspd is shutting down"));
  return reactor;
}

}  // namespace

grpc::ServerUnaryReactor* GraspPlannerService::ScoreGrasps(grpc::CallbackServerContext* context,
                                                           const grasp::v1::ScoreGraspsRequest* request,
                                                           grasp::v1::ScoreGraspsResponse* response) {
  if (!tracker_->TryBegin()) return Refuse(context);
  const bool registry_empty = registry_->ListTasks().empty();
  return StartCall("ScoreGrasps", context, pool_, tracker_, ValidateScoreRequest(*request, options_, *registry_),
                   response, [=](const ValidatedScoreRequest& v, const grasp::StopCheck& stop) {
                     return RunScoreGrasps(*request, v, registry_empty, stop, response);
                   });
}

grpc::ServerUnaryReactor* GraspPlannerService::EvaluateGrasps(grpc::CallbackServerContext* context,
                                                              const grasp::v1::EvaluateGraspsRequest* request,
                                                              grasp::v1::EvaluateGraspsResponse* response) {
  if (!tracker_->TryBegin()) return Refuse(context);
  const bool registry_empty = registry_->ListTasks().empty();
  return StartCall("EvaluateGrasps", context, pool_, tracker_,
                   ValidateEvaluateRequest(*request, options_, *registry_), response,
                   [=](const ValidatedEvaluateRequest& v, const grasp::StopCheck& stop) {
                     return RunEvaluateGrasps(*request, v, registry_empty, stop, response);
                   });
}

grpc::ServerUnaryReactor* GraspPlannerService::ListTasks(grpc::CallbackServerContext* context,
                                                         const grasp::v1::ListTasksRequest* /*request*/,
                                                         grasp::v1::ListTasksResponse* response) {
  // Copies the registry's summaries: cheap, so it runs on the gRPC thread.
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  for (const TaskInfo& info : registry_->ListTasks()) ToProto(info, response->add_tasks());
  reactor->Finish(grpc::Status::OK);
  return reactor;
}

}  // namespace graspd::server
