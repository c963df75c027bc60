#pragma once
// Confidence intervals for the mean of per-item scores by the cluster (group) bootstrap: the
// items of one group (the grasps of one object) are correlated, so groups, not items, are
// resampled. Each of num_resamples draws picks as many groups as there are, uniformly with
// replacement, and takes the mean over every item of the picked groups (a group picked twice
// counts twice); the interval is the (alpha/2, 1 - alpha/2) percentiles of those means (Efron
// and Tibshirani 1993, §13.3, the percentile interval; Davison and Hinkley 1997, §3.8, resampling
// clusters). All draws come from one std::mt19937_64(seed), so an interval is reproducible.
//
// Paired differences (method A - method B on the same items) are the mean of the per-item
// differences: pass a[i] - b[i] as the values.

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"

namespace graspd::models {

struct BootstrapOptions {
  int num_resamples = 2000;
  double confidence = 0.95;  ///< in (0, 1)
  std::uint64_t seed = 1;
};

struct MeanInterval {
  double mean = 0.0;  ///< over every item (each group weighted by its size)
  double lo = 0.0;    ///< percentile interval of the resampled means
  double hi = 0.0;
};

/// Any statistic of a set of items (e.g. an AUC), by the same resampling of groups. `statistic`
/// gets the item indices of a resample (a group picked twice appears twice) and may return
/// nullopt where it is undefined (an AUC of a one-class resample); those resamples are left out
/// of the percentiles. mean = statistic(every item).
/// @return INVALID_ARGUMENT for no items, bad options, a statistic undefined on every item or
///         on every resample.
absl::StatusOr<MeanInterval> ClusterBootstrap(
    const std::vector<int>& groups, const std::function<std::optional<double>(const std::vector<int>& items)>& statistic,
    const BootstrapOptions& options = {});

/// @param values one score per item
/// @param groups the item's group (any integers; same size as values)
/// @return INVALID_ARGUMENT for no items, sizes that differ, non-finite values, or bad options.
absl::StatusOr<MeanInterval> ClusterBootstrapMean(const std::vector<double>& values, const std::vector<int>& groups,
                                                  const BootstrapOptions& options = {});

}  // namespace graspd::models
