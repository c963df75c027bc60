#pragma once
// Regularized incomplete beta function and the Student-t distribution built on it (used for the
// Welch t-test p-values of paper 003 §V.C). Hand-written; no external special-function library.
//
//   I_x(a, b) = B(x; a, b) / B(a, b),  B(x; a, b) = integral_0^x t^(a-1) (1-t)^(b-1) dt
// evaluated by the continued fraction (Abramowitz & Stegun 26.5.8)
//   I_x(a, b) = x^a (1-x)^b / (a B(a, b)) * 1 / (1 + d_1 / (1 + d_2 / (1 + ...)))
//   d_{2m+1} = -(a + m)(a + b + m) x / ((a + 2m)(a + 2m + 1))
//   d_{2m}   = m (b - m) x / ((a + 2m - 1)(a + 2m))
// with modified Lentz evaluation; it converges fast for x < (a + 1) / (a + b + 2), otherwise the
// symmetry I_x(a, b) = 1 - I_{1-x}(b, a) is used. log B(a, b) comes from std::lgamma.
// Student t with nu degrees of freedom:
//   P(|T| >= |t|) = I_{nu / (nu + t^2)}(nu / 2, 1/2),  F(t) = 1 - P/2 for t >= 0, P/2 for t < 0.

namespace graspd::models {

/// I_x(a, b) for a, b > 0 and x in [0, 1]; NaN outside the domain.
double RegularizedIncompleteBeta(double a, double b, double x);

/// Student-t CDF F(t; nu), nu > 0 (non-integer allowed, as Welch's df is). NaN if nu <= 0.
double StudentTCdf(double t, double nu);

/// Two-sided p-value P(|T| >= |t|) for T ~ t_nu. Infinite |t| gives 0.
double StudentTTwoSidedPValue(double t, double nu);

}  // namespace graspd::models
