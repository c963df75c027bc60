#include "models/eval/roc.h"

#include <algorithm>
#include <limits>
#include <map>
#include <numeric>

#include "absl/strings/str_cat.h"

namespace graspd::models {
namespace {

absl::Status CheckInputs(const Eigen::VectorXd& scores, const Eigen::VectorXi& labels, int* pos, int* neg) {
  if (scores.size() != labels.size()) {
    return absl::InvalidArgumentError(absl::StrCat("ROC: ", scores.size(), " scores, ", labels.size(), " labels"));
  }
  if (!scores.allFinite()) return absl::InvalidArgumentError("ROC: non-finite scores");
  *pos = static_cast<int>((labels.array() > 0).count());
  *neg = static_cast<int>(labels.size()) - *pos;
  if (*pos == 0 || *neg == 0) {
    return absl::InvalidArgumentError(absl::StrCat("ROC: need both classes, got ", *pos, " positive and ", *neg, " negative"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::vector<RocPoint>> RocCurve(const Eigen::VectorXd& scores, const Eigen::VectorXi& labels) {
  int pos = 0, neg = 0;
  if (absl::Status s = CheckInputs(scores, labels, &pos, &neg); !s.ok()) return s;
  std::vector<int> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return scores[a] > scores[b]; });
  std::vector<RocPoint> curve;
  curve.push_back({std::numeric_limits<double>::infinity(), 0.0, 0.0});
  int tp = 0, fp = 0;
  for (std::size_t i = 0; i < order.size();) {
    const double threshold = scores[order[i]];
    // Consume the whole group of tied scores.
    while (i < order.size() && scores[order[i]] == threshold) {
      (labels[order[i]] > 0 ? tp : fp) += 1;
      ++i;
    }
    curve.push_back({threshold, static_cast<double>(fp) / neg, static_cast<double>(tp) / pos});
  }
  return curve;
}

double AreaUnderCurve(const std::vector<RocPoint>& curve) {
  double area = 0.0;
  for (std::size_t i = 1; i < curve.size(); ++i) {
    // trapezoid: (x_i - x_{i-1}) (y_i + y_{i-1}) / 2
    area += (curve[i].false_positive_rate - curve[i - 1].false_positive_rate) *
            (curve[i].true_positive_rate + curve[i - 1].true_positive_rate) * 0.5;
  }
  return area;
}

absl::StatusOr<double> MannWhitneyAuc(const Eigen::VectorXd& scores, const Eigen::VectorXi& labels) {
  int pos = 0, neg = 0;
  if (absl::Status s = CheckInputs(scores, labels, &pos, &neg); !s.ok()) return s;
  const int n = static_cast<int>(scores.size());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return scores[a] < scores[b]; });
  // Mid-ranks (1-based): a tie group occupying ranks r..s gets (r + s) / 2.
  double rank_sum_pos = 0.0;
  for (int i = 0; i < n;) {
    int j = i;
    while (j < n && scores[order[j]] == scores[order[i]]) ++j;
    const double mid = 0.5 * ((i + 1) + j);
    for (int q = i; q < j; ++q) {
      if (labels[order[q]] > 0) rank_sum_pos += mid;
    }
    i = j;
  }
  return (rank_sum_pos - 0.5 * pos * (pos + 1.0)) / (static_cast<double>(pos) * neg);
}

absl::StatusOr<double> StratifiedMannWhitneyAuc(const Eigen::VectorXd& scores, const Eigen::VectorXi& labels,
                                                const std::vector<int>& strata) {
  if (static_cast<Eigen::Index>(strata.size()) != scores.size() || scores.size() != labels.size()) {
    return absl::InvalidArgumentError(absl::StrCat("stratified AUC: ", scores.size(), " scores, ", labels.size(),
                                                   " labels, ", strata.size(), " strata"));
  }
  if (!scores.allFinite()) return absl::InvalidArgumentError("stratified AUC: non-finite scores");
  std::map<int, std::vector<Eigen::Index>> rows;
  for (Eigen::Index i = 0; i < scores.size(); ++i) rows[strata[static_cast<std::size_t>(i)]].push_back(i);
  double u = 0.0, pairs = 0.0;
  for (const auto& [stratum, index] : rows) {
    Eigen::VectorXd s(static_cast<Eigen::Index>(index.size()));
    Eigen::VectorXi y(static_cast<Eigen::Index>(index.size()));
    for (std::size_t k = 0; k < index.size(); ++k) {
      s[static_cast<Eigen::Index>(k)] = scores[index[k]];
      y[static_cast<Eigen::Index>(k)] = labels[index[k]];
    }
    const double pos = static_cast<double>((y.array() > 0).count());
    const double neg = static_cast<double>(y.size()) - pos;
    if (pos == 0 || neg == 0) continue;
    absl::StatusOr<double> a = MannWhitneyAuc(s, y);
    if (!a.ok()) return a.status();
    u += *a * pos * neg;
    pairs += pos * neg;
  }
  if (pairs == 0) return absl::InvalidArgumentError("stratified AUC: no stratum has both classes");
  return u / pairs;
}

}  // namespace graspd::models
