#pragma once
// Predictive class probability of a GP classifier with logistic likelihood
// (paper 003 §IV.B: p(y* = 1 | y) = integral sigma(f*) p(f* | y) df*; GPML Eq. 3.25):
//   P(mu, V) = integral sigma(f) N(f; mu, V) df,   sigma(f) = 1 / (1 + exp(-f)).
// Not sigma(mu): the latent uncertainty pulls P toward 1/2.
//
// Evaluation (accurate to ~1e-10 over the whole (mu, V) range, see the tests):
//   sigma(f) = Phi(kappa f) + r(f),  kappa = sqrt(pi / 8)  (the probit that matches sigma's
//   slope at 0, GPML §3.9). The probit part has the closed form (GPML Eq. 3.80 style)
//     integral Phi(kappa f) N(f; mu, V) df = Phi(kappa mu / sqrt(1 + kappa^2 V)),
//   and the remainder r (|r| < 0.02, odd, r(f) ~ e^{-|f|}) is integrated numerically:
//     sd <= 2: Gauss–Hermite with 48 nodes in z = (f - mu) / (sqrt(2) sd);
//     sd >  2: trapezoid rule on the fixed grid f_i = i / 2, |f_i| <= 40, whose r(f_i) are
//              precomputed (r is analytic in the strip |Im f| < pi, so the rule converges
//              geometrically; N(f; mu, V) is smooth on the grid scale when sd > 2).

namespace graspd::models {

/// P(mu, V) = E[sigma(f)], f ~ N(mu, V). @pre V >= 0 (negative V is treated as 0).
double LogisticGaussianIntegral(double mean, double variance);

/// Logistic sigmoid, evaluated without overflow.
double Sigmoid(double f);

}  // namespace graspd::models
