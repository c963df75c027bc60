#pragma once
// Predictive class probability of a GP classifier with logistic likelihood
// (paper 003 §IV.B: p(y* = 1 | y) = integral sigma(f*) p(f* | y) df*; GPML Eq. 3.25):
//   P(mu, V) = integral sigma(f) N(f; mu, V) df,   sigma(f) = 1 / (1 + exp(-f)).
// Not sigma(mu): the latent uncertainty pulls P toward 1/2.
//
// Evaluation (accurate to ~1e-9 over the whole (mu, V) range, see the tests):
//   sd = sqrt(V) <= 1: Gauss–Hermite with 32 nodes in z = (f - mu) / (sqrt(2) sd) on sigma
//     itself (sigma's poles at f = i pi (2k + 1) are >= pi / (sqrt(2) sd) from the real z axis,
//     so the rule converges fast).
//   sd > 1: sigma(f) = Phi(kappa f) + r(f), kappa = sqrt(pi / 8) (the probit with sigma's slope
//     at 0, GPML §3.9). The probit part has the closed form (GPML Eq. 3.80 style)
//       integral Phi(kappa f) N(f; mu, V) df = Phi(kappa mu / sqrt(1 + kappa^2 V)),
//     and the remainder r (|r| < 0.02, odd, r(f) ~ e^{-|f|}) is integrated by the trapezoid
//     rule on the fixed grid f_i = i / 2, |f_i| <= 40, with r(f_i) precomputed (r is analytic
//     in |Im f| < pi and N(f; mu, V) is smooth on the grid scale, so the rule converges
//     geometrically). Cost: one erfc and at most ~40 sd exps.

namespace graspd::models {

/// P(mu, V) = E[sigma(f)], f ~ N(mu, V). @pre V >= 0 (negative V is treated as 0).
double LogisticGaussianIntegral(double mean, double variance);

/// Logistic sigmoid, evaluated without overflow.
double Sigmoid(double f);

}  // namespace graspd::models
