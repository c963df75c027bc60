#include "models/eval/bootstrap.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "absl/strings/str_cat.h"

namespace graspd::models {

absl::StatusOr<MeanInterval> ClusterBootstrapMean(const std::vector<double>& values, const std::vector<int>& groups,
                                                  const BootstrapOptions& options) {
  if (values.empty()) return absl::InvalidArgumentError("bootstrap: no values");
  if (values.size() != groups.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("bootstrap: ", values.size(), " values but ", groups.size(), " group ids"));
  }
  if (options.num_resamples < 1) {
    return absl::InvalidArgumentError(absl::StrCat("bootstrap: num_resamples must be >= 1, got ", options.num_resamples));
  }
  if (!(options.confidence > 0.0 && options.confidence < 1.0)) {
    return absl::InvalidArgumentError(absl::StrCat("bootstrap: confidence must be in (0, 1), got ", options.confidence));
  }
  // Per group: the sum of its values and its size.
  std::map<int, std::pair<double, double>> by_group;
  double total = 0.0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return absl::InvalidArgumentError(absl::StrCat("bootstrap: value ", i, " is ", values[i]));
    }
    auto& [sum, count] = by_group[groups[i]];
    sum += values[i];
    count += 1.0;
    total += values[i];
  }
  std::vector<std::pair<double, double>> clusters;
  clusters.reserve(by_group.size());
  for (const auto& [group, sum_count] : by_group) clusters.push_back(sum_count);

  MeanInterval out;
  out.mean = total / static_cast<double>(values.size());
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<std::size_t> pick(0, clusters.size() - 1);
  std::vector<double> means(static_cast<std::size_t>(options.num_resamples));
  for (double& m : means) {
    double sum = 0.0, count = 0.0;
    for (std::size_t k = 0; k < clusters.size(); ++k) {
      const auto& [s, c] = clusters[pick(rng)];
      sum += s;
      count += c;
    }
    m = sum / count;
  }
  std::sort(means.begin(), means.end());
  // Percentile r of the sorted means: the value at rank ceil(r * B) (1-based), clamped.
  const double tail = 0.5 * (1.0 - options.confidence);
  const auto at = [&](double r) {
    const double rank = std::ceil(r * static_cast<double>(means.size()));
    const std::size_t i = static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(means.size()))) - 1;
    return means[i];
  };
  out.lo = at(tail);
  out.hi = at(1.0 - tail);
  return out;
}

}  // namespace graspd::models
