#include "models/gp/laplace_marginal_gradient.h"

#include <cmath>

#include <Eigen/Core>

namespace graspd::models {

Eigen::VectorXd LaplaceLogMarginalGradient(const ArdSeKernel& kernel, const Eigen::MatrixXd& X,
                                           const Eigen::MatrixXd& K, const LaplacePosterior& post,
                                           LaplaceGradientScratch* scratch) {
  const int n = static_cast<int>(K.rows());
  LaplaceGradientScratch local;
  LaplaceGradientScratch& ws = scratch != nullptr ? *scratch : local;
  const Eigen::VectorXd& sw = post.sqrt_w;
  // Linv = L^-1 (lower triangular); B^-1 = Linv^T Linv.
  Eigen::MatrixXd& Linv = ws.Linv;
  Linv.setIdentity(n, n);
  post.L.triangularView<Eigen::Lower>().solveInPlace(Linv);
  // R = W^1/2 B^-1 W^1/2 (= W^1/2 L^T \ (L \ W^1/2)), as a triangular x dense product.
  Eigen::MatrixXd& R = ws.R;
  R.resize(n, n);
  R.noalias() = Linv.transpose().triangularView<Eigen::Upper>() * Linv;
  R = sw.asDiagonal() * R * sw.asDiagonal();
  // s2 = d log q / d f-hat. Only -1/2 log|B| depends on f-hat at the mode, through W:
  //   d(-1/2 log|B|)/d f_i = -1/2 Sigma_ii dW_ii/df_i,  dW_ii/df_i = -grad^3 log p_i,
  //   Sigma = (K^-1 + W)^-1 = W^-1/2 (I - B^-1) W^-1/2      (Woodbury)
  //   grad^3 log p_i = -pi_i (1 - pi_i)(1 - 2 pi_i) = W_i (2 pi_i - 1)
  //   => s2_i = 1/2 (1 - [B^-1]_ii) (2 pi_i - 1),  [B^-1]_ii = |column i of Linv|^2.
  // Alg. 5.1 forms the same vector from C = L \ (W^1/2 K) via diag(Sigma) = diag(K) -
  // diag(C^T C); the Woodbury form saves that n^3 solve and never divides by a vanishing W_i.
  // The sign follows the derivation above (the tests check the whole gradient against
  // central finite differences).
  const Eigen::VectorXd binv_diag = Linv.colwise().squaredNorm().transpose();
  Eigen::VectorXd s2(n);
  for (int i = 0; i < n; ++i) {
    const double pi = 1.0 / (1.0 + std::exp(-post.f[i]));
    s2[i] = 0.5 * (1.0 - binv_diag[i]) * (2.0 * pi - 1.0);
  }

  const int D = kernel.dimension();
  Eigen::VectorXd g(D + 1);
  const Eigen::VectorXd& a = post.a;
  const Eigen::VectorXd& grad = post.grad_log_lik;
  // Per hyperparameter, without materializing C_j (it is only needed through a^T C_j a,
  // tr(R C_j) = sum(R .* C_j) (both symmetric) and b = C_j grad):
  //   log l_p:     C_j = K .* (s_i - s_j)^2,  s = x_p / l_p      (column by column)
  //   log sigma_f: C_j = 2 K
  Eigen::VectorXd c(n), b(n);
  for (int p = 0; p <= D; ++p) {
    double aCa = 0.0, trRC = 0.0;
    if (p < D) {
      const Eigen::VectorXd s = X.col(p) / kernel.length_scales()[p];
      b.setZero();
      for (int j = 0; j < n; ++j) {
        c = K.col(j).cwiseProduct((s.array() - s[j]).square().matrix());
        aCa += a[j] * a.dot(c);
        trRC += R.col(j).dot(c);
        b.noalias() += grad[j] * c;
      }
    } else {
      b.noalias() = 2.0 * (K * grad);
      aCa = 2.0 * a.dot(K * a);
      trRC = 2.0 * R.cwiseProduct(K).sum();
    }
    // s1 = 1/2 a^T C_j a - 1/2 tr(R C_j) ; s3 = b - K R b ; g_j = s1 + s2^T s3
    const double s1 = 0.5 * aCa - 0.5 * trRC;
    const Eigen::VectorXd s3 = b - K * (R * b);
    g[p] = s1 + s2.dot(s3);
  }
  return g;
}

}  // namespace graspd::models
