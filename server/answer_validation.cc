#include "server/answer_validation.h"

#include <algorithm>
#include <atomic>
#include <numeric>
#include <optional>

#include "absl/strings/str_cat.h"
#include "grasp/parallel_for.h"
#include "sim/prepared_object.h"
#include "sim/shake_simulator.h"

namespace graspd::server {

std::vector<std::size_t> OrderByRate(const std::vector<double>& rates) {
  std::vector<std::size_t> order(rates.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return rates[a] > rates[b]; });
  return order;
}

absl::StatusOr<AnswerValidation> ValidateAnswer(const grasp::PreparedCloud& cloud,
                                                const std::vector<grasp::Grasp>& grasps,
                                                const grasp::GripperSpec& spec,
                                                const AnswerValidationOptions& options,
                                                const std::function<bool()>& cancelled) {
  AnswerValidation out;
  const std::size_t k = std::min(grasps.size(), static_cast<std::size_t>(std::max(0, options.top_k)));
  if (k == 0) return out;

  std::vector<Eigen::Vector3d> points;
  points.reserve(cloud.cloud.points.size());
  for (const Eigen::Vector3f& p : cloud.cloud.points) points.push_back(p.cast<double>());
  const sim::SimObject object = sim::SimObject::Cloud(std::move(points), options.cloud_model);
  // PrepareObject validates the object too (sizes, degenerate hulls).
  absl::StatusOr<sim::PreparedObject> prepared = sim::PrepareObject(object, options.shake.limits);
  if (!prepared.ok()) {
    out.skipped_reason = absl::StrCat("the ", cloud.cloud.points.size(),
                                      " prepared points could not be reconstructed: ", prepared.status().message());
    return out;
  }

  // Trial t of grasp g is item g * trials + t, dealt round-robin to the threads (held trials run
  // the whole protocol, failing ones stop early, so contiguous chunks would be uneven). Each
  // thread has its own simulator; a trial's result does not depend on which thread runs it.
  const int trials = options.shake.num_trials;
  const std::size_t items = k * static_cast<std::size_t>(trials);
  const int threads = static_cast<int>(std::min<std::size_t>(items, static_cast<std::size_t>(std::max(1, options.threads))));
  std::vector<char> held(items, 0);
  std::vector<std::optional<absl::Status>> failure(static_cast<std::size_t>(threads));  // first per thread
  std::vector<std::size_t> failed_at(static_cast<std::size_t>(threads), items);
  std::atomic<bool> stop{false};
  grasp::ParallelFor(
      static_cast<std::size_t>(threads), threads,
      [&](std::size_t, std::size_t, int worker) {
        sim::ShakeSimulator simulator;
        for (std::size_t i = static_cast<std::size_t>(worker); i < items; i += static_cast<std::size_t>(threads)) {
          if (stop.load(std::memory_order_relaxed)) return;
          const grasp::Grasp& g = grasps[i / static_cast<std::size_t>(trials)];
          absl::StatusOr<sim::TrialResult> trial = simulator.RunTrial(
              *prepared, g, spec, options.shake, static_cast<int>(i % static_cast<std::size_t>(trials)), cancelled);
          if (!trial.ok()) {
            failure[static_cast<std::size_t>(worker)] = trial.status();
            failed_at[static_cast<std::size_t>(worker)] = i;
            stop = true;
            return;
          }
          held[i] = trial->success ? 1 : 0;
        }
      },
      /*min_per_thread=*/1);
  // The failure of the lowest item among those that ran (a grasp the simulator refuses fails on
  // its first trial), and a cancellation before anything else.
  std::size_t first = items;
  const absl::Status* first_failure = nullptr;
  for (std::size_t w = 0; w < failure.size(); ++w) {
    if (failure[w] && failed_at[w] < first) {
      first = failed_at[w];
      first_failure = &*failure[w];
    }
  }
  if (first_failure != nullptr) {
    for (const auto& f : failure) {
      if (f && f->code() == absl::StatusCode::kCancelled) return *f;
    }
    const std::size_t g = first / static_cast<std::size_t>(trials);
    out.skipped_reason = absl::StrCat("the shake test of grasp ", g, " (id ", grasps[g].id, ") failed: ",
                                      first_failure->message());
    return out;
  }
  std::vector<double> rates(k, 0.0);
  for (std::size_t i = 0; i < items; ++i) rates[i / static_cast<std::size_t>(trials)] += held[i];
  for (double& r : rates) r /= static_cast<double>(trials);
  out.order = OrderByRate(rates);
  out.success_rates = std::move(rates);
  out.object_mass_kg = prepared->mass.mass_kg;
  return out;
}

}  // namespace graspd::server
