#include "models/stats/pca.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "absl/strings/str_cat.h"

namespace graspd::models {

absl::Status PcaOptions::Validate() const {
  if (num_components < 1) {
    return absl::InvalidArgumentError(absl::StrCat("PcaOptions: num_components must be >= 1, got ", num_components));
  }
  return absl::OkStatus();
}

absl::StatusOr<Pca> Pca::Fit(const Eigen::MatrixXd& X, const PcaOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  const int n = static_cast<int>(X.rows());
  const int D = static_cast<int>(X.cols());
  if (n < 2 || D < 1) return absl::InvalidArgumentError(absl::StrCat("Pca::Fit: X is ", n, " x ", D, " (need >= 2 rows)"));
  if (!X.allFinite()) return absl::InvalidArgumentError("Pca::Fit: X has non-finite entries");
  Pca pca;
  pca.mean_ = X.colwise().mean().transpose();
  Eigen::MatrixXd Z = X.rowwise() - pca.mean_.transpose();
  pca.scale_ = Eigen::VectorXd::Ones(D);
  if (options.standardize) {
    for (int d = 0; d < D; ++d) {
      const double sd = std::sqrt(Z.col(d).squaredNorm() / n);
      if (sd > 1e-12 * std::max(1.0, std::abs(pca.mean_[d]))) pca.scale_[d] = sd;
    }
    Z = Z * pca.scale_.cwiseInverse().asDiagonal();
  }
  // C = Z^T Z / (n - 1)
  const Eigen::MatrixXd C = (Z.transpose() * Z) / (n - 1.0);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(C);
  if (eig.info() != Eigen::Success) return absl::InternalError("Pca::Fit: eigen-decomposition failed");
  // Eigen returns ascending eigenvalues: reverse to descending.
  pca.eigenvalues_ = eig.eigenvalues().reverse().cwiseMax(0.0);
  Eigen::MatrixXd V = eig.eigenvectors().rowwise().reverse();
  for (int k = 0; k < D; ++k) {
    int arg = 0;
    for (int d = 1; d < D; ++d) {
      if (std::abs(V(d, k)) > std::abs(V(arg, k)) + 1e-12) arg = d;
    }
    if (V(arg, k) < 0.0) V.col(k) = -V.col(k);
  }
  const double total = pca.eigenvalues_.sum();
  pca.explained_ratio_ = total > 0.0 ? (pca.eigenvalues_ / total).eval() : Eigen::VectorXd::Zero(D).eval();
  pca.components_ = V.leftCols(std::min(options.num_components, D));
  return pca;
}

absl::StatusOr<Pca> Pca::FromParameters(const Eigen::VectorXd& mean, const Eigen::VectorXd& scale,
                                        const Eigen::MatrixXd& components) {
  const int D = static_cast<int>(mean.size());
  if (D < 1 || scale.size() != D || components.rows() != D || components.cols() < 1 || components.cols() > D) {
    return absl::InvalidArgumentError(absl::StrCat("Pca::FromParameters: sizes disagree (mean ", D, ", scale ",
                                                   scale.size(), ", components ", components.rows(), " x ",
                                                   components.cols(), ")"));
  }
  if (!mean.allFinite() || !scale.allFinite() || !components.allFinite() || !(scale.array() > 0.0).all()) {
    return absl::InvalidArgumentError("Pca::FromParameters: non-finite values or scale <= 0");
  }
  const Eigen::MatrixXd gram = components.transpose() * components;
  if ((gram - Eigen::MatrixXd::Identity(gram.rows(), gram.cols())).cwiseAbs().maxCoeff() > 1e-6) {
    return absl::InvalidArgumentError("Pca::FromParameters: components are not orthonormal");
  }
  Pca pca;
  pca.mean_ = mean;
  pca.scale_ = scale;
  pca.components_ = components;
  return pca;
}

Eigen::MatrixXd Pca::Transform(const Eigen::MatrixXd& X) const {
  // scores = ((X - 1 mean^T) diag(1/scale)) V_k
  return ((X.rowwise() - mean_.transpose()) * scale_.cwiseInverse().asDiagonal()) * components_;
}

}  // namespace graspd::models
