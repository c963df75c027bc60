#include "models/eval/split_rows.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace graspd::models {

Eigen::MatrixXd SelectRows(const Eigen::MatrixXd& X, const std::vector<int>& rows) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows.size()), X.cols());
  for (std::size_t i = 0; i < rows.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = X.row(rows[i]);
  return out;
}

Eigen::VectorXi SelectEntries(const Eigen::VectorXi& v, const std::vector<int>& rows) {
  Eigen::VectorXi out(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) out[static_cast<Eigen::Index>(i)] = v[rows[i]];
  return out;
}

Eigen::MatrixXd SelectColumns(const Eigen::MatrixXd& X, const std::vector<int>& cols) {
  Eigen::MatrixXd out(X.rows(), static_cast<Eigen::Index>(cols.size()));
  for (std::size_t c = 0; c < cols.size(); ++c) out.col(static_cast<Eigen::Index>(c)) = X.col(cols[c]);
  return out;
}

MeanSd MeanAndSd(const std::vector<double>& v) {
  MeanSd out;
  if (v.empty()) return out;
  const double n = static_cast<double>(v.size());
  double s = 0.0;
  for (double x : v) s += x;
  out.mean = s / n;
  if (v.size() < 2) return out;
  double q = 0.0;
  for (double x : v) q += (x - out.mean) * (x - out.mean);
  out.sd = std::sqrt(q / (n - 1.0));
  return out;
}

absl::Status ValidateSplits(const std::vector<TrainTestSplit>& splits, int num_rows) {
  if (splits.empty()) return absl::InvalidArgumentError("splits: none given");
  for (std::size_t s = 0; s < splits.size(); ++s) {
    if (splits[s].train.empty() || splits[s].test.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("split ", s, ": ", splits[s].train.size(), " train and ",
                                                     splits[s].test.size(), " test rows (need both non-empty)"));
    }
    for (const std::vector<int>* part : {&splits[s].train, &splits[s].test}) {
      for (int i : *part) {
        if (i < 0 || i >= num_rows) {
          return absl::InvalidArgumentError(
              absl::StrCat("split ", s, ": row index ", i, " outside [0, ", num_rows, ")"));
        }
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace graspd::models
