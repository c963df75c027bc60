#pragma once
// Principal component analysis of the (standardized) grasp-quality metrics (paper 003 §II, §IV.A:
// "PCA is used to perform a dimensionality reduction ... to only the principal components that
// preserve the majority of the data's variance").
//   Z = (X - 1 mean^T) diag(1/scale)          scale = population sd (standardize) or 1
//   C = Z^T Z / (n - 1) = V diag(lambda) V^T   lambda descending (self-adjoint eigensolver)
//   explained_variance_ratio_k = lambda_k / sum lambda
//   projection = Z V_{:, 1..n_components}
// Sign convention (deterministic output): each component's entry of largest magnitude is
// positive (ties: the lowest index). Constant columns get scale 1 (as in Standardizer).
//
// Copyable value type.

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace graspd::models {

struct PcaOptions {
  bool standardize = true;
  int num_components = 3;  ///< clamped to the number of columns

  absl::Status Validate() const;
};

class Pca {
 public:
  Pca() = default;

  /// @return INVALID_ARGUMENT for fewer than 2 rows, no columns or non-finite values.
  static absl::StatusOr<Pca> Fit(const Eigen::MatrixXd& X, const PcaOptions& options = {});
  /// From stored parameters (model files): components are D x k with orthonormal columns.
  static absl::StatusOr<Pca> FromParameters(const Eigen::VectorXd& mean, const Eigen::VectorXd& scale,
                                            const Eigen::MatrixXd& components);

  /// Scores on the kept components (rows x num_components). @pre X.cols() == dimension().
  Eigen::MatrixXd Transform(const Eigen::MatrixXd& X) const;

  int dimension() const { return static_cast<int>(mean_.size()); }
  int num_components() const { return static_cast<int>(components_.cols()); }
  const Eigen::VectorXd& mean() const { return mean_; }
  const Eigen::VectorXd& scale() const { return scale_; }
  const Eigen::MatrixXd& components() const { return components_; }  ///< D x num_components
  const Eigen::VectorXd& eigenvalues() const { return eigenvalues_; }  ///< all D, descending
  const Eigen::VectorXd& explained_variance_ratio() const { return explained_ratio_; }  ///< all D

 private:
  Eigen::VectorXd mean_;
  Eigen::VectorXd scale_;
  Eigen::MatrixXd components_;
  Eigen::VectorXd eigenvalues_;
  Eigen::VectorXd explained_ratio_;
};

}  // namespace graspd::models
