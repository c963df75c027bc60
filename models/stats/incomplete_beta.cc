#include "models/stats/incomplete_beta.h"

#include <cmath>
#include <limits>

namespace graspd::models {
namespace {

constexpr double kTiny = 1e-300;
constexpr double kEps = 1e-16;
constexpr int kMaxTerms = 10000;

// 1 / (1 + d_1 / (1 + d_2 / (1 + ...))) by the modified Lentz method, written as
// b_0 + a_1 / (b_1 + a_2 / (b_2 + ...)) with b_0 = 0, a_1 = 1, b_j = 1, a_{j+1} = d_j.
double ContinuedFraction(double a, double b, double x) {
  double f = kTiny, C = f, D = 0.0;
  for (int j = 1; j <= kMaxTerms; ++j) {
    double aj;
    if (j == 1) {
      aj = 1.0;
    } else {
      const int i = j - 1;  // d_i
      const int m = i / 2;
      aj = (i % 2 == 1) ? -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))
                        : m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m));
    }
    D = 1.0 + aj * D;
    if (std::abs(D) < kTiny) D = kTiny;
    D = 1.0 / D;
    C = 1.0 + aj / C;
    if (std::abs(C) < kTiny) C = kTiny;
    const double delta = C * D;
    f *= delta;
    if (std::abs(delta - 1.0) < kEps) break;
  }
  return f;
}

// I_x(a, b) with y = 1 - x supplied separately (so 1 - x does not lose digits).
double IncompleteBeta(double a, double b, double x, double y) {
  if (x <= 0.0) return 0.0;
  if (y <= 0.0) return 1.0;
  if (x > (a + 1.0) / (a + b + 2.0)) return 1.0 - IncompleteBeta(b, a, y, x);
  // front = x^a y^b / (a B(a, b)), log B(a, b) = lgamma(a) + lgamma(b) - lgamma(a + b)
  const double log_front = a * std::log(x) + b * std::log(y) -
                           (std::lgamma(a) + std::lgamma(b) - std::lgamma(a + b)) - std::log(a);
  return std::exp(log_front) * ContinuedFraction(a, b, x);
}

}  // namespace

double RegularizedIncompleteBeta(double a, double b, double x) {
  if (!(a > 0.0) || !(b > 0.0) || !(x >= 0.0 && x <= 1.0)) return std::numeric_limits<double>::quiet_NaN();
  return IncompleteBeta(a, b, x, 1.0 - x);
}

double StudentTTwoSidedPValue(double t, double nu) {
  if (!(nu > 0.0) || std::isnan(t)) return std::numeric_limits<double>::quiet_NaN();
  if (std::isinf(t)) return 0.0;
  // x = nu / (nu + t^2), 1 - x = t^2 / (nu + t^2)
  const double t2 = t * t;
  return IncompleteBeta(0.5 * nu, 0.5, nu / (nu + t2), t2 / (nu + t2));
}

double StudentTCdf(double t, double nu) {
  const double p = StudentTTwoSidedPValue(t, nu);
  if (std::isnan(p)) return p;
  return t >= 0.0 ? 1.0 - 0.5 * p : 0.5 * p;
}

}  // namespace graspd::models
