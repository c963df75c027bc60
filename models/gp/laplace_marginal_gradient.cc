#include "models/gp/laplace_marginal_gradient.h"

#include <cmath>

#include <Eigen/Core>

namespace graspd::models {

Eigen::VectorXd LaplaceLogMarginalGradient(const ArdSeKernel& kernel, const Eigen::MatrixXd& X,
                                           const Eigen::MatrixXd& K, const LaplacePosterior& post) {
  const int n = static_cast<int>(K.rows());
  const Eigen::VectorXd& sw = post.sqrt_w;
  const auto L = post.L.triangularView<Eigen::Lower>();
  // S = L \ W^1/2 (lower triangular), R = S^T S = W^1/2 B^-1 W^1/2
  Eigen::MatrixXd S = sw.asDiagonal() * Eigen::MatrixXd::Identity(n, n);
  L.solveInPlace(S);
  const Eigen::MatrixXd R = S.transpose() * S;
  // C = L \ (W^1/2 K); diag(C^T C) = column squared norms
  Eigen::MatrixXd C = sw.asDiagonal() * K;
  L.solveInPlace(C);
  // grad^3 log p = -pi (1 - pi) (1 - 2 pi), pi = sigma(f-hat)
  Eigen::VectorXd third(n);
  for (int i = 0; i < n; ++i) {
    const double pi = 1.0 / (1.0 + std::exp(-post.f[i]));
    third[i] = -pi * (1.0 - pi) * (1.0 - 2.0 * pi);
  }
  // s2 = d log q / d f-hat. Only -1/2 log|B| depends on f-hat at the mode, through W:
  //   d(-1/2 log|B|)/d f_i = -1/2 [(K^-1 + W)^-1]_ii dW_ii/df_i,  dW_ii/df_i = -grad^3 log p_i
  //   => s2 = +1/2 diag(Sigma) .* grad^3 log p,  diag(Sigma) = diag(K) - diag(C^T C).
  // (Sign written out from this derivation, as in the GPML code's infLaplace; the tests check
  // the whole gradient against finite differences.)
  const Eigen::VectorXd s2 =
      0.5 * (K.diagonal() - C.colwise().squaredNorm().transpose()).cwiseProduct(third);

  const int P = kernel.num_parameters();
  Eigen::VectorXd g(P);
  for (int p = 0; p < P; ++p) {
    const Eigen::MatrixXd Cj = kernel.GramDerivative(X, K, p);
    // s1 = 1/2 a^T C_j a - 1/2 tr(R C_j)   (R, C_j symmetric: tr(R C_j) = sum(R .* C_j))
    const double s1 = 0.5 * post.a.dot(Cj * post.a) - 0.5 * R.cwiseProduct(Cj).sum();
    // b = C_j grad log p ; s3 = b - K R b
    const Eigen::VectorXd b = Cj * post.grad_log_lik;
    const Eigen::VectorXd s3 = b - K * (R * b);
    g[p] = s1 + s2.dot(s3);
  }
  return g;
}

}  // namespace graspd::models
