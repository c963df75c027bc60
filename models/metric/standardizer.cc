#include "models/metric/standardizer.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace graspd::models {

absl::StatusOr<Standardizer> Standardizer::Fit(const Eigen::MatrixXd& X,
                                               const std::vector<bool>& histogram_mask) {
  const int n = static_cast<int>(X.rows());
  const int D = static_cast<int>(X.cols());
  if (n == 0 || D == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("Standardizer::Fit: empty matrix (", n, " x ", D, ")"));
  }
  if (!histogram_mask.empty() && static_cast<int>(histogram_mask.size()) != D) {
    return absl::InvalidArgumentError(absl::StrCat("Standardizer::Fit: histogram_mask has ",
                                                   histogram_mask.size(), " entries, X has ", D,
                                                   " columns"));
  }
  if (!X.allFinite()) {
    return absl::InvalidArgumentError("Standardizer::Fit: X has non-finite entries");
  }
  Standardizer s;
  s.histogram_mask_ = histogram_mask.empty() ? std::vector<bool>(D, false) : histogram_mask;
  s.mean_ = Eigen::VectorXd::Zero(D);
  s.sd_ = Eigen::VectorXd::Ones(D);
  for (int d = 0; d < D; ++d) {
    if (s.histogram_mask_[d]) continue;
    // mean_d = (1/n) sum_i x_id ; var_d = (1/n) sum_i (x_id - mean_d)^2 (two-pass, stable)
    const double mean = X.col(d).mean();
    const double var = (X.col(d).array() - mean).square().sum() / n;
    const double sd = std::sqrt(var);
    s.mean_[d] = mean;
    // Constant column (up to rounding): keep sd = 1 so the column is only centred.
    s.sd_[d] = sd > 1e-12 * std::max(1.0, std::abs(mean)) ? sd : 1.0;
  }
  return s;
}

absl::StatusOr<Standardizer> Standardizer::FromParameters(const Eigen::VectorXd& mean,
                                                          const Eigen::VectorXd& sd,
                                                          const std::vector<bool>& histogram_mask) {
  const int D = static_cast<int>(mean.size());
  if (sd.size() != D || static_cast<int>(histogram_mask.size()) != D) {
    return absl::InvalidArgumentError(absl::StrCat(
        "Standardizer::FromParameters: sizes disagree (mean ", D, ", sd ", sd.size(), ", mask ",
        histogram_mask.size(), ")"));
  }
  for (int d = 0; d < D; ++d) {
    if (!std::isfinite(mean[d]) || !std::isfinite(sd[d]) || !(sd[d] > 0.0)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "Standardizer::FromParameters: column ", d, " has mean ", mean[d], ", sd ", sd[d],
          " (need finite mean and sd > 0)"));
    }
  }
  Standardizer s;
  s.mean_ = mean;
  s.sd_ = sd;
  s.histogram_mask_ = histogram_mask;
  for (int d = 0; d < D; ++d) {
    if (histogram_mask[d]) {
      s.mean_[d] = 0.0;
      s.sd_[d] = 1.0;
    }
  }
  return s;
}

Eigen::MatrixXd Standardizer::Transform(const Eigen::MatrixXd& X) const {
  // Z = (X - 1 mean^T) diag(1/sd); histogram columns have mean 0, sd 1 -> unchanged.
  Eigen::MatrixXd Z = X;
  Z.rowwise() -= mean_.transpose();
  Z.array().rowwise() /= sd_.transpose().array();
  return Z;
}

Eigen::MatrixXd Standardizer::TransformClipped(const Eigen::MatrixXd& X) const {
  return Transform(X).cwiseMax(-kStandardizedClip).cwiseMin(kStandardizedClip);
}

}  // namespace graspd::models
