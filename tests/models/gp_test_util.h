#pragma once
// Independent reference computations for the GP tests (test-local, header-only).

#include <cmath>

namespace graspd::models::testing {

inline double RefSigmoid(double f) { return 1.0 / (1.0 + std::exp(-f)); }

/// integral sigma(f) N(f; mu, V) df by composite Simpson in z = (f - mu)/sd over [-12, 12] with
/// a step fine enough to resolve the sigmoid (width 1/sd in z). Independent of the library's
/// probit split / Gauss–Hermite / trapezoid scheme.
inline double BruteLogisticGaussian(double mu, double V) {
  if (V <= 0.0) return RefSigmoid(mu);
  const double s = std::sqrt(V);
  const double a = -12.0, b = 12.0;
  double h = std::min(1e-3, 0.01 / s);
  int N = static_cast<int>((b - a) / h);
  if (N % 2) ++N;
  h = (b - a) / N;
  double sum = 0.0;
  for (int i = 0; i <= N; ++i) {
    const double z = a + i * h;
    const double w = (i == 0 || i == N) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    sum += w * RefSigmoid(mu + s * z) * std::exp(-0.5 * z * z);
  }
  return sum * h / 3.0 / std::sqrt(2.0 * 3.14159265358979323846);
}

}  // namespace graspd::models::testing
