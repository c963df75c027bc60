#pragma once
// Opt-in validation of a ScoreGrasps answer (grasp.v1.ValidationOptions): the best grasps are
// shake-tested (sim/shake_simulator.h) on a reconstruction of the cloud they were planned on and
// reordered by how often they held. Core types only: planner_calls.cc converts at the edge.
//
// Why: on 42 held-out objects the order of the task model's top 5 by 10 trials on a convex-pieces
// reconstruction beat the served order's top-1 shake-test success on the true meshes by 3.0
// percentage points (bench/README "Reranking the top 5"); the reconstruction's rate alone
// separates holding from slipping grasps with AUC 0.65-0.70, so it reorders, it does not filter.

#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "grasp/cloud/prepared_cloud.h"
#include "grasp/types.h"
#include "sim/shake_options.h"
#include "sim/sim_object.h"

namespace graspd::server {

struct AnswerValidationOptions {
  int top_k = 0;                        ///< grasps to shake-test (the first top_k given)
  sim::CloudModel cloud_model = sim::CloudModel::kConvexPieces;
  sim::ShakeOptions shake;              ///< num_trials, seed, protocol, limits
};

struct AnswerValidation {
  /// Held fraction of each validated grasp, in the order the grasps were given.
  std::vector<double> success_rates;
  /// The validated grasps by success rate, most first, ties in the given order: indices into
  /// success_rates (a permutation of 0..success_rates.size()-1).
  std::vector<std::size_t> order;
  double object_mass_kg = 0.0;          ///< the reconstruction's (guessed) mass
  /// Non-empty when the reconstruction or a shake test could not run (then success_rates and
  /// order are empty): for a person, naming the reason.
  std::string skipped_reason;
};

/// Shake-tests the first min(top_k, grasps.size()) of `grasps` on `cloud`'s points as the
/// collision model options.cloud_model. A cloud or grasp the simulator refuses is not an error
/// of the request: it gives skipped_reason. Returns CANCELLED when `cancelled` says so (checked
/// every 100 simulated steps).
absl::StatusOr<AnswerValidation> ValidateAnswer(const grasp::PreparedCloud& cloud,
                                                const std::vector<grasp::Grasp>& grasps,
                                                const grasp::GripperSpec& spec,
                                                const AnswerValidationOptions& options,
                                                const std::function<bool()>& cancelled);

/// The permutation that sorts `rates` descending, equal rates in their given order.
std::vector<std::size_t> OrderByRate(const std::vector<double>& rates);

}  // namespace graspd::server
