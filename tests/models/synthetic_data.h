#pragma once
// Seeded synthetic data sets for the models tests (header-only, test-local).

#include <random>
#include <vector>

#include <Eigen/Core>

namespace graspd::models::testing {

struct LabelledData {
  Eigen::MatrixXd X;
  Eigen::VectorXi y;
};

/// Two classes (0/1, alternating). Columns in `informative` carry the class: x = +-shift + N(0,1);
/// every other column is N(0, 1) noise independent of the class.
inline LabelledData InformativeFeatures(int n, int dims, const std::vector<int>& informative,
                                        double shift, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  LabelledData data;
  data.X.resize(n, dims);
  data.y.resize(n);
  for (int i = 0; i < n; ++i) {
    data.y[i] = i % 2;
    for (int d = 0; d < dims; ++d) data.X(i, d) = normal(rng);
    for (int d : informative) data.X(i, d) += data.y[i] == 1 ? shift : -shift;
  }
  return data;
}

}  // namespace graspd::models::testing
