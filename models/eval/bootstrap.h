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

/// @param values one score per item
/// @param groups the item's group (any integers; same size as values)
/// @return INVALID_ARGUMENT for no items, sizes that differ, non-finite values, or bad options.
absl::StatusOr<MeanInterval> ClusterBootstrapMean(const std::vector<double>& values, const std::vector<int>& groups,
                                                  const BootstrapOptions& options = {});

}  // namespace graspd::models
