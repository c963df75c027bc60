#include "models/gp/logistic_gaussian_integral.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Eigenvalues>

namespace graspd::models {
namespace {

constexpr int kHermiteNodes = 32;
constexpr double kGridStep = 0.5;
constexpr int kGridHalf = 80;  // f in [-40, 40]
constexpr double kPi = 3.14159265358979323846264338327950288;

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

double Kappa() { return std::sqrt(kPi / 8.0); }

// r(f) = sigma(f) - Phi(kappa f)
double Remainder(double f) { return Sigmoid(f) - Phi(Kappa() * f); }

struct Tables {
  // Gauss–Hermite (weight e^{-x^2}) nodes x_i and weights w_i / sqrt(pi), by Golub–Welsch:
  // the nodes are the eigenvalues of the symmetric tridiagonal Jacobi matrix with
  // off-diagonal sqrt(i / 2); w_i = sqrt(pi) v_{0i}^2 (v the unit eigenvectors).
  std::array<double, kHermiteNodes> x{};
  std::array<double, kHermiteNodes> w{};
  std::array<double, 2 * kGridHalf + 1> r_grid{};

  Tables() {
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(kHermiteNodes, kHermiteNodes);
    for (int i = 1; i < kHermiteNodes; ++i) J(i, i - 1) = J(i - 1, i) = std::sqrt(i / 2.0);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(J);
    for (int i = 0; i < kHermiteNodes; ++i) {
      x[i] = eig.eigenvalues()[i];
      w[i] = eig.eigenvectors()(0, i) * eig.eigenvectors()(0, i);  // already / sqrt(pi)
    }
    for (int i = -kGridHalf; i <= kGridHalf; ++i) r_grid[i + kGridHalf] = Remainder(i * kGridStep);
  }
};

const Tables& GetTables() {
  static const Tables tables;  // thread-safe initialisation (C++11 magic statics)
  return tables;
}

}  // namespace

double Sigmoid(double f) {
  if (f >= 0.0) return 1.0 / (1.0 + std::exp(-f));
  const double e = std::exp(f);
  return e / (1.0 + e);
}

double LogisticGaussianIntegral(double mean, double variance) {
  const double V = variance > 0.0 ? variance : 0.0;
  const double sd = std::sqrt(V);
  const Tables& t = GetTables();
  if (sd <= 1.0) {
    // Narrow Gaussian: E[sigma(f)] = sum_i (w_i / sqrt(pi)) sigma(mu + sqrt(2) sd x_i) directly
    // (the integrand's nearest poles are pi / (sqrt(2) sd) >= 2.2 away from the real axis).
    double p = 0.0;
    for (int i = 0; i < kHermiteNodes; ++i) p += t.w[i] * Sigmoid(mean + std::sqrt(2.0) * sd * t.x[i]);
    return p < 0.0 ? 0.0 : (p > 1.0 ? 1.0 : p);
  }
  const double kappa = Kappa();
  // Closed-form probit part: Phi(kappa mu / sqrt(1 + kappa^2 V))
  const double probit = Phi(kappa * mean / std::sqrt(1.0 + kappa * kappa * V));
  // Remainder E[r(f)] = h sum_i r(f_i) N(f_i; mu, V), over the grid nodes within 9 sd of mu
  // (the Gaussian weight beyond is < e^-40).
  const double inv_2v = 0.5 / V;
  const double norm = kGridStep / std::sqrt(2.0 * kPi * V);
  const int lo = std::max(-kGridHalf, static_cast<int>(std::floor((mean - 9.0 * sd) / kGridStep)));
  const int hi = std::min(kGridHalf, static_cast<int>(std::ceil((mean + 9.0 * sd) / kGridStep)));
  double remainder = 0.0;
  for (int i = lo; i <= hi; ++i) {
    const double d = i * kGridStep - mean;
    remainder += t.r_grid[i + kGridHalf] * std::exp(-d * d * inv_2v);
  }
  remainder *= norm;
  const double p = probit + remainder;
  return p < 0.0 ? 0.0 : (p > 1.0 ? 1.0 : p);
}

}  // namespace graspd::models
