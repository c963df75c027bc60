#pragma once
// Opt-in validation of a ScoreGrasps answer (grasp.v1.ValidationOptions): the best grasps are
// shake-tested (sim/shake_simulator.h) on a reconstruction of the cloud they were planned on and
// reordered by how often they held. Core types only: planner_calls.cc converts at the edge.
//
// Why: on 42 held-out objects, reordering the task model's top 5 by 10 trials each on a
// convex-pieces reconstruction raised top-1 shake-test success on the true meshes by 2.2
// percentage points (-0.0 to +4.3) and "held and satisfied" by 4.9 (+0.8 to +9.2) (bench/README
// "Validating the top grasps in ScoreGrasps"). The reconstruction's rate alone separates holding
// from slipping grasps with AUC 0.65-0.70 only, so it reorders the task model's best; it does not
// filter, and validating deeper into the ranking (top 10 for an answer of 5) gained nothing.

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
  /// Threads the trials are spread over (the caller's included); the result does not depend on
  /// it, since trial i of a grasp is a pure function of (object, grasp, options, i).
  int threads = 1;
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
/// every 100 simulated steps). `cancelled` may be called from options.threads threads at once.
absl::StatusOr<AnswerValidation> ValidateAnswer(const grasp::PreparedCloud& cloud,
                                                const std::vector<grasp::Grasp>& grasps,
                                                const grasp::GripperSpec& spec,
                                                const AnswerValidationOptions& options,
                                                const std::function<bool()>& cancelled);

/// The permutation that sorts `rates` descending, equal rates in their given order.
std::vector<std::size_t> OrderByRate(const std::vector<double>& rates);

}  // namespace graspd::server
