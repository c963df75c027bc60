#pragma once
// grasp.v1.GripperSim on gRPC's callback API, the same shape as GraspPlannerService: validate
// on the gRPC thread, simulate on the application's WorkerPool (one ODE world per call, so calls
// on different workers run in parallel), poll the deadline and cancellation inside the
// simulation, UNAVAILABLE while draining, RESOURCE_EXHAUSTED when the pool is full.

#include "grasp/v1/gripper_sim.grpc.pb.h"
#include "server/request_tracker.h"
#include "server/server_options.h"
#include "server/worker_pool.h"

namespace graspd::server {

class GripperSimService final : public grasp::v1::GripperSim::CallbackService {
 public:
  /// `pool` and `tracker` must outlive this service.
  GripperSimService(ServerOptions options, WorkerPool* pool, RequestTracker* tracker);

  grpc::ServerUnaryReactor* ShakeTest(grpc::CallbackServerContext* context, const grasp::v1::ShakeTestRequest* request,
                                      grasp::v1::ShakeTestResponse* response) override;

 private:
  const ServerOptions options_;
  WorkerPool* const pool_;
  RequestTracker* const tracker_;
};

}  // namespace graspd::server
