#pragma once
// Per-column standardization of feature rows (paper 002 §3.2: "We preprocess the non-histogram
// features by scaling to unit variance").
//
//   z_id = (x_id - mean_d) / sd_d     for non-histogram columns d
//   z_id = x_id                       for histogram columns (count-normalized histograms pass
//                                     through unchanged so their bins keep summing to 1)
//
// TransformClipped (prediction: the task filter, KDE and explanations of queries) also clips the
// standardized values to [-kStandardizedClip, kStandardizedClip] (3 sd; histogram bins lie in
// [0, 1] and are untouched). A query feature far outside the training distribution — e.g. the
// colour variance of a real sensor's cloud against rendered training clouds, measured at -8.5 sd
// on tests/data/table_mug.pcd — would otherwise dominate every LMNN distance (Eq. 2) and make
// the k-NN filter reject all candidates; clipped, it counts as "as far as the usual values go"
// and the other features still decide. Training (Transform) does not clip.
//
// sd_d is the population standard deviation (divide by n, like scikit-learn's StandardScaler).
// A column whose sd is zero (or below 1e-12 * max(1, |mean|), i.e. constant up to rounding)
// gets sd_d = 1: it is only centred, so it becomes exactly 0 and carries no distance.
//
// Copyable value type.

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace graspd::models {

inline constexpr double kStandardizedClip = 3.0;

class Standardizer {
 public:
  Standardizer() = default;

  /// Fits mean/sd per column of `X` (rows = samples).
  /// @param histogram_mask  empty (no histograms) or one flag per column; true = pass through.
  /// @return INVALID_ARGUMENT for no rows, a mask of the wrong length or non-finite values.
  static absl::StatusOr<Standardizer> Fit(const Eigen::MatrixXd& X,
                                          const std::vector<bool>& histogram_mask = {});

  /// Builds one from stored parameters (model files). For histogram columns mean = 0, sd = 1.
  static absl::StatusOr<Standardizer> FromParameters(const Eigen::VectorXd& mean,
                                                     const Eigen::VectorXd& sd,
                                                     const std::vector<bool>& histogram_mask);

  /// Applies the fitted transform. @pre X.cols() == dimension().
  Eigen::MatrixXd Transform(const Eigen::MatrixXd& X) const;
  /// Transform, then clip to [-kStandardizedClip, kStandardizedClip] (queries at prediction).
  Eigen::MatrixXd TransformClipped(const Eigen::MatrixXd& X) const;

  int dimension() const { return static_cast<int>(mean_.size()); }
  const Eigen::VectorXd& mean() const { return mean_; }   ///< 0 for histogram columns
  const Eigen::VectorXd& sd() const { return sd_; }       ///< 1 for histogram / constant columns
  const std::vector<bool>& histogram_mask() const { return histogram_mask_; }

 private:
  Eigen::VectorXd mean_;
  Eigen::VectorXd sd_;
  std::vector<bool> histogram_mask_;
};

}  // namespace graspd::models
