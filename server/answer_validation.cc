#include "server/answer_validation.h"

#include <algorithm>
#include <numeric>

#include "absl/strings/str_cat.h"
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

  sim::ShakeSimulator simulator;
  std::vector<double> rates;
  rates.reserve(k);
  for (std::size_t i = 0; i < k; ++i) {
    absl::StatusOr<sim::ShakeResult> result = simulator.Run(*prepared, grasps[i], spec, options.shake, cancelled);
    if (!result.ok()) {
      if (result.status().code() == absl::StatusCode::kCancelled) return result.status();
      out.skipped_reason = absl::StrCat("the shake test of grasp ", i, " (id ", grasps[i].id, ") failed: ",
                                        result.status().message());
      return out;
    }
    rates.push_back(result->success_rate);
  }
  out.order = OrderByRate(rates);
  out.success_rates = std::move(rates);
  out.object_mass_kg = prepared->mass.mass_kg;
  return out;
}

}  // namespace graspd::server
