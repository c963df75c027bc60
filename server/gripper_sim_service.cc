#include "server/gripper_sim_service.h"

#include <chrono>
#include <memory>

#include <spdlog/spdlog.h>

#include "server/convert.h"
#include "server/sim_calls.h"

namespace graspd::server {

GripperSimService::GripperSimService(ServerOptions options, WorkerPool* pool, RequestTracker* tracker)
    : options_(std::move(options)), pool_(pool), tracker_(tracker) {}

grpc::ServerUnaryReactor* GripperSimService::ShakeTest(grpc::CallbackServerContext* context,
                                                       const grasp::v1::ShakeTestRequest* request,
                                                       grasp::v1::ShakeTestResponse* response) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (!tracker_->TryBegin()) {
    reactor->Finish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "server is shutting down"));
    return reactor;
  }
  auto finish = [this, reactor, context](const absl::Status& status) {
    if (!status.ok()) spdlog::info("ShakeTest {} peer={}: {}", absl::StatusCodeToString(status.code()),
                                   context->peer(), std::string(status.message()));
    reactor->Finish(ToGrpcStatus(status));
    tracker_->End();
  };
  absl::StatusOr<ValidatedShakeRequest> validated = ValidateShakeRequest(*request, options_);
  if (!validated.ok()) {
    finish(validated.status());
    return reactor;
  }
  auto shared = std::make_shared<ValidatedShakeRequest>(*std::move(validated));
  absl::Status submitted = pool_->TrySubmit([=]() {
    const std::chrono::system_clock::time_point deadline = context->deadline();
    bool deadline_passed = false;
    const std::function<bool()> cancelled = [&]() {
      deadline_passed = deadline_passed || std::chrono::system_clock::now() > deadline;
      return deadline_passed || context->IsCancelled();
    };
    absl::Status status = cancelled() ? absl::CancelledError("cancelled before it started")
                                      : RunShakeTests(*request, *shared, cancelled, response);
    if (status.code() == absl::StatusCode::kCancelled && deadline_passed) {
      status = absl::DeadlineExceededError("the call's deadline passed during the shake test");
    }
    if (status.ok()) {
      spdlog::debug("ShakeTest ok peer={} grasps={} total_ms={:.1f}", context->peer(), response->results_size(),
                    response->total_ms());
    }
    finish(status);
  });
  if (!submitted.ok()) finish(submitted);
  return reactor;
}

}  // namespace graspd::server
