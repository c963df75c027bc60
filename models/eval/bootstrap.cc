#include "models/eval/bootstrap.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "absl/strings/str_cat.h"

namespace graspd::models {

namespace {

absl::Status CheckOptions(const BootstrapOptions& options) {
  if (options.num_resamples < 1) {
    return absl::InvalidArgumentError(absl::StrCat("bootstrap: num_resamples must be >= 1, got ", options.num_resamples));
  }
  if (!(options.confidence > 0.0 && options.confidence < 1.0)) {
    return absl::InvalidArgumentError(absl::StrCat("bootstrap: confidence must be in (0, 1), got ", options.confidence));
  }
  return absl::OkStatus();
}

// Percentiles (tail, 1 - tail) of `values` (sorted here): the value at rank ceil(r * B), 1-based, clamped.
void PercentileInterval(std::vector<double> values, double confidence, MeanInterval* out) {
  std::sort(values.begin(), values.end());
  const double tail = 0.5 * (1.0 - confidence);
  const auto at = [&](double r) {
    const double rank = std::ceil(r * static_cast<double>(values.size()));
    const std::size_t i = static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(values.size()))) - 1;
    return values[i];
  };
  out->lo = at(tail);
  out->hi = at(1.0 - tail);
}

}  // namespace

absl::StatusOr<MeanInterval> ClusterBootstrap(
    const std::vector<int>& groups, const std::function<std::optional<double>(const std::vector<int>& items)>& statistic,
    const BootstrapOptions& options) {
  if (groups.empty()) return absl::InvalidArgumentError("bootstrap: no items");
  if (absl::Status s = CheckOptions(options); !s.ok()) return s;
  std::map<int, std::vector<int>> by_group;
  std::vector<int> all(groups.size());
  for (std::size_t i = 0; i < groups.size(); ++i) {
    by_group[groups[i]].push_back(static_cast<int>(i));
    all[i] = static_cast<int>(i);
  }
  const std::optional<double> whole = statistic(all);
  if (!whole || !std::isfinite(*whole)) return absl::InvalidArgumentError("bootstrap: the statistic is undefined on the items");
  std::vector<const std::vector<int>*> clusters;
  for (const auto& [g, items] : by_group) clusters.push_back(&items);
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<std::size_t> pick(0, clusters.size() - 1);
  std::vector<double> values;
  values.reserve(static_cast<std::size_t>(options.num_resamples));
  std::vector<int> items;
  for (int b = 0; b < options.num_resamples; ++b) {
    items.clear();
    for (std::size_t k = 0; k < clusters.size(); ++k) {
      const std::vector<int>& c = *clusters[pick(rng)];
      items.insert(items.end(), c.begin(), c.end());
    }
    if (const std::optional<double> v = statistic(items); v && std::isfinite(*v)) values.push_back(*v);
  }
  if (values.empty()) return absl::InvalidArgumentError("bootstrap: the statistic is undefined on every resample");
  MeanInterval out;
  out.mean = *whole;
  PercentileInterval(std::move(values), options.confidence, &out);
  return out;
}

absl::StatusOr<MeanInterval> ClusterBootstrapMean(const std::vector<double>& values, const std::vector<int>& groups,
                                                  const BootstrapOptions& options) {
  if (values.empty()) return absl::InvalidArgumentError("bootstrap: no values");
  if (values.size() != groups.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("bootstrap: ", values.size(), " values but ", groups.size(), " group ids"));
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return absl::InvalidArgumentError(absl::StrCat("bootstrap: value ", i, " is ", values[i]));
    }
  }
  return ClusterBootstrap(
      groups,
      [&](const std::vector<int>& items) -> std::optional<double> {
        double sum = 0.0;
        for (int i : items) sum += values[static_cast<std::size_t>(i)];
        return sum / static_cast<double>(items.size());
      },
      options);
}

}  // namespace graspd::models
