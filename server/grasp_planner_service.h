#pragma once
// grasp.v1.GraspPlanner on gRPC's callback API. A handler validates the request on the gRPC
// thread (cheap, O(fields)), then hands the work to the application's WorkerPool; the worker
// runs planner_calls.h and calls Finish. A full pool → RESOURCE_EXHAUSTED; while draining for
// shutdown → UNAVAILABLE. The deadline and cancellation are checked between pipeline stages.
// Not copyable; outlives the grpc::Server it is registered with.

#include <memory>

#include "grasp/v1/grasp_planner.grpc.pb.h"
#include "server/model_registry.h"
#include "server/request_tracker.h"
#include "server/server_options.h"
#include "server/worker_pool.h"

namespace graspd::server {

class GraspPlannerService final : public grasp::v1::GraspPlanner::CallbackService {
 public:
  /// `pool` and `tracker` must outlive this service.
  GraspPlannerService(ServerOptions options, std::shared_ptr<const ModelRegistry> registry, WorkerPool* pool,
                      RequestTracker* tracker);

  grpc::ServerUnaryReactor* ScoreGrasps(grpc::CallbackServerContext* context,
                                        const grasp::v1::ScoreGraspsRequest* request,
                                        grasp::v1::ScoreGraspsResponse* response) override;
  grpc::ServerUnaryReactor* EvaluateGrasps(grpc::CallbackServerContext* context,
                                           const grasp::v1::EvaluateGraspsRequest* request,
                                           grasp::v1::EvaluateGraspsResponse* response) override;
  grpc::ServerUnaryReactor* ListTasks(grpc::CallbackServerContext* context,
                                      const grasp::v1::ListTasksRequest* request,
                                      grasp::v1::ListTasksResponse* response) override;

 private:
  const ServerOptions options_;
  const std::shared_ptr<const ModelRegistry> registry_;
  WorkerPool* const pool_;
  RequestTracker* const tracker_;
};

}  // namespace graspd::server
