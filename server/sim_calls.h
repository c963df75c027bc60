#pragma once
// GripperSim.ShakeTest at the edge: validate and convert the request (on the gRPC thread, no
// geometry work), then run the shake tests of sim/ on a worker and fill the response.
// Every error names the offending field and value:
//   INVALID_ARGUMENT   empty/degenerate object, object over the size caps, NaN pose, width over
//                      the gripper's maximum, non-positive density, mass or friction, bad protocol;
//   NOT_FOUND          unknown gripper;
//   RESOURCE_EXHAUSTED grasps x trials over limits.max_sim_trials.

#include <functional>
#include <vector>

#include "absl/status/statusor.h"
#include "grasp/types.h"
#include "grasp/v1/gripper_sim.pb.h"
#include "server/server_options.h"
#include "sim/shake_options.h"
#include "sim/sim_object.h"

namespace graspd::server {

struct ValidatedShakeRequest {
  sim::SimObject object;
  std::vector<grasp::Grasp> grasps;
  std::vector<grasp::GripperSpec> specs;  ///< per grasp: the gripper with its pre-grasp distance
  grasp::GripperSpec gripper;
  sim::ShakeOptions options;
};

absl::StatusOr<ValidatedShakeRequest> ValidateShakeRequest(const grasp::v1::ShakeTestRequest& request,
                                                           const ServerOptions& options);

/// Runs every grasp's trials; `cancelled` is polled inside the simulation.
absl::Status RunShakeTests(const grasp::v1::ShakeTestRequest& request, const ValidatedShakeRequest& validated,
                           const std::function<bool()>& cancelled, grasp::v1::ShakeTestResponse* response);

}  // namespace graspd::server
