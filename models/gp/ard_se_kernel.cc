#include "models/gp/ard_se_kernel.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "models/linalg/pairwise_distances.h"

namespace graspd::models {

absl::StatusOr<ArdSeKernel> ArdSeKernel::Create(const Eigen::VectorXd& length_scales, double signal_sd) {
  if (length_scales.size() < 1) return absl::InvalidArgumentError("ArdSeKernel: no length scales");
  for (int d = 0; d < length_scales.size(); ++d) {
    if (!std::isfinite(length_scales[d]) || !(length_scales[d] > 0.0)) {
      return absl::InvalidArgumentError(
          absl::StrCat("ArdSeKernel: length scale ", d, " is ", length_scales[d], " (need finite > 0)"));
    }
  }
  if (!std::isfinite(signal_sd) || !(signal_sd > 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat("ArdSeKernel: signal sd is ", signal_sd, " (need finite > 0)"));
  }
  ArdSeKernel k;
  k.length_scales_ = length_scales;
  k.signal_sd_ = signal_sd;
  return k;
}

absl::StatusOr<ArdSeKernel> ArdSeKernel::FromLogParameters(const Eigen::VectorXd& theta) {
  if (theta.size() < 2) {
    return absl::InvalidArgumentError(absl::StrCat("ArdSeKernel: theta has ", theta.size(), " entries (need D + 1 >= 2)"));
  }
  const int D = static_cast<int>(theta.size()) - 1;
  return Create(theta.head(D).array().exp().matrix(), std::exp(theta[D]));
}

Eigen::VectorXd ArdSeKernel::LogParameters() const {
  Eigen::VectorXd theta(num_parameters());
  theta.head(dimension()) = length_scales_.array().log().matrix();
  theta[dimension()] = std::log(signal_sd_);
  return theta;
}

Eigen::MatrixXd ArdSeKernel::Gram(const Eigen::MatrixXd& X) const {
  Eigen::MatrixXd K;
  GramInto(X, &K);
  return K;
}

void ArdSeKernel::GramInto(const Eigen::MatrixXd& X, Eigen::MatrixXd* K_out) const {
  // S = X diag(1/l); D2_ij = |s_i|^2 + |s_j|^2 - 2 s_i . s_j ; K = sigma_f^2 exp(-1/2 D2)
  const int n = static_cast<int>(X.rows());
  const Eigen::MatrixXd S = X * length_scales_.cwiseInverse().asDiagonal();
  const Eigen::VectorXd s2 = S.rowwise().squaredNorm();
  Eigen::MatrixXd& K = *K_out;
  K.resize(n, n);
  K.noalias() = S * S.transpose();
  // In place: K <- -1/2 max(0, s2_i + s2_j - 2 K_ij), then exp. Only the lower triangle is
  // computed; the upper is its mirror, so K is exactly symmetric with diagonal sigma_f^2.
  const double var = signal_variance();
  for (int j = 0; j < n; ++j) {
    K(j, j) = var;
    for (int i = j + 1; i < n; ++i) {
      K(i, j) = -0.5 * std::max(0.0, s2[i] + s2[j] - 2.0 * K(i, j));
    }
    K.col(j).tail(n - j - 1) = var * K.col(j).tail(n - j - 1).array().exp();
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < j; ++i) K(i, j) = K(j, i);
  }
}

Eigen::MatrixXd ArdSeKernel::Cross(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) const {
  const Eigen::VectorXd inv_l = length_scales_.cwiseInverse();
  const Eigen::MatrixXd D2 =
      PairwiseSquaredDistances<double>(A * inv_l.asDiagonal(), B * inv_l.asDiagonal());
  return signal_variance() * (-0.5 * D2.array()).exp().matrix();
}

Eigen::MatrixXd ArdSeKernel::GramDerivative(const Eigen::MatrixXd& X, const Eigen::MatrixXd& K, int p) const {
  const int D = dimension();
  if (p == D) return 2.0 * K;  // dK/d log sigma_f = 2 K
  // dK/d log l_p = K .* (x_ip - x_jp)^2 / l_p^2
  const Eigen::VectorXd s = X.col(p) / length_scales_[p];
  const int n = static_cast<int>(X.rows());
  Eigen::MatrixXd G(n, n);
  for (int j = 0; j < n; ++j) {
    G.col(j) = K.col(j).array() * (s.array() - s[j]).square();
  }
  return G;
}

}  // namespace graspd::models
