#include "models/stats/welch_t_test.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "models/stats/incomplete_beta.h"

namespace graspd::models {

absl::StatusOr<WelchTTestResult> WelchTTest(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  if (a.size() < 2 || b.size() < 2) {
    return absl::InvalidArgumentError(absl::StrCat("WelchTTest: need >= 2 values per group, got ",
                                                   a.size(), " and ", b.size()));
  }
  if (!a.allFinite() || !b.allFinite()) return absl::InvalidArgumentError("WelchTTest: non-finite values");
  WelchTTestResult r;
  r.mean_a = a.mean();
  r.mean_b = b.mean();
  r.variance_a = (a.array() - r.mean_a).square().sum() / (na - 1.0);
  r.variance_b = (b.array() - r.mean_b).square().sum() / (nb - 1.0);
  // se^2 = s_a^2 / n_a + s_b^2 / n_b
  const double qa = r.variance_a / na, qb = r.variance_b / nb;
  const double se2 = qa + qb;
  const double diff = r.mean_a - r.mean_b;
  if (!(se2 > 0.0)) {
    r.df = na + nb - 2.0;
    r.t = diff == 0.0 ? 0.0 : std::copysign(std::numeric_limits<double>::infinity(), diff);
    r.p_value = diff == 0.0 ? 1.0 : 0.0;
    return r;
  }
  r.t = diff / std::sqrt(se2);
  // Welch–Satterthwaite degrees of freedom
  r.df = se2 * se2 / (qa * qa / (na - 1.0) + qb * qb / (nb - 1.0));
  r.p_value = StudentTTwoSidedPValue(r.t, r.df);
  return r;
}

absl::StatusOr<std::vector<WelchTTestResult>> WelchTTestPerColumn(const Eigen::MatrixXd& X,
                                                                  const Eigen::VectorXi& labels) {
  if (labels.size() != X.rows()) {
    return absl::InvalidArgumentError(absl::StrCat("WelchTTestPerColumn: ", X.rows(), " rows, ",
                                                   labels.size(), " labels"));
  }
  std::vector<int> ia, ib;
  for (int i = 0; i < labels.size(); ++i) (labels[i] > 0 ? ia : ib).push_back(i);
  std::vector<WelchTTestResult> out;
  out.reserve(X.cols());
  Eigen::VectorXd a(ia.size()), b(ib.size());
  for (int c = 0; c < X.cols(); ++c) {
    for (std::size_t i = 0; i < ia.size(); ++i) a[i] = X(ia[i], c);
    for (std::size_t i = 0; i < ib.size(); ++i) b[i] = X(ib[i], c);
    absl::StatusOr<WelchTTestResult> r = WelchTTest(a, b);
    if (!r.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("WelchTTestPerColumn: column ", c, ": ", r.status().message()));
    }
    out.push_back(*r);
  }
  return out;
}

std::vector<int> SelectSmallestP(const std::vector<WelchTTestResult>& tests, int m) {
  std::vector<int> idx(tests.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(),
                   [&](int x, int y) { return tests[x].p_value < tests[y].p_value; });
  idx.resize(std::max(0, std::min<int>(m, static_cast<int>(idx.size()))));
  return idx;
}

}  // namespace graspd::models
