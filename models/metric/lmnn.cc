#include "models/metric/lmnn.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <set>

#include "absl/strings/str_cat.h"
#include "models/linalg/pairwise_distances.h"

namespace graspd::models {

absl::Status LmnnOptions::Validate() const {
  if (num_target_neighbours < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("LmnnOptions: num_target_neighbours must be >= 1, got ", num_target_neighbours));
  }
  if (!(mu >= 0.0 && mu <= 1.0)) {
    return absl::InvalidArgumentError(absl::StrCat("LmnnOptions: mu must be in [0, 1], got ", mu));
  }
  if (max_iterations < 0 || impostor_refresh_every < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "LmnnOptions: need max_iterations >= 0 and impostor_refresh_every >= 1, got ",
        max_iterations, " and ", impostor_refresh_every));
  }
  if (!(initial_step > 0.0) || !(step_increase >= 1.0) || !(step_decrease > 0.0 && step_decrease < 1.0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "LmnnOptions: need initial_step > 0, step_increase >= 1, 0 < step_decrease < 1; got ",
        initial_step, ", ", step_increase, ", ", step_decrease));
  }
  if (passes < 1) {
    return absl::InvalidArgumentError(absl::StrCat("LmnnOptions: passes must be >= 1, got ", passes));
  }
  if (!(tolerance >= 0.0) || max_impostor_pairs < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "LmnnOptions: need tolerance >= 0 and max_impostor_pairs >= 1; got ", tolerance, ", ",
        max_impostor_pairs));
  }
  return absl::OkStatus();
}

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Multiplicative band around the metric of the last refresh inside which the stored
// candidate impostor set is complete (see LmnnProblem::Refresh).
constexpr double kBandFactor = 2.0;

// m' within [m_ref / kBandFactor, kBandFactor m_ref] elementwise (a zero stays zero).
bool InBand(const Eigen::VectorXd& m, const Eigen::VectorXd& m_ref) {
  for (int d = 0; d < m.size(); ++d) {
    if (m_ref[d] > 0.0) {
      if (m[d] < m_ref[d] / kBandFactor || m[d] > kBandFactor * m_ref[d]) return false;
    } else if (m[d] != 0.0) {
      return false;
    }
  }
  return true;
}

// Impostor pairs (i, l), grouped by ascending i, with the re-weighting of a subsample.
struct ImpostorSet {
  std::vector<int> i;
  std::vector<int> l;
  double weight = 1.0;  // active / kept (1 unless subsampled)
};

class LmnnProblem {
 public:
  // Target neighbours are chosen in the metric diag(target_metric) (ones = Euclidean).
  // `groups` empty, or one id per row: then pairs (targets and impostors) join rows of different
  // groups only (cross-group LMNN, lmnn.h).
  LmnnProblem(const Eigen::MatrixXd& X, const Eigen::VectorXi& y, const Eigen::VectorXi& groups,
              const LmnnOptions& options, const Eigen::VectorXd& target_metric)
      : X_(X), y_(y), groups_(groups), n_(static_cast<int>(X.rows())), D_(static_cast<int>(X.cols())),
        mu_(options.mu) {
    BuildTargets(options.num_target_neighbours, target_metric);
  }

  // E(m) over the target pairs and the impostor pairs in `imp`; g = sub-gradient.
  // Not const: reuses n x n work buffers (the problem object is private to one fit).
  double Evaluate(const Eigen::VectorXd& m, const ImpostorSet& imp, Eigen::VectorXd* g,
                  std::int64_t* active_triplets) {
    // d_t(q) = delta_t(q) . m for every target pair q = (i, j)
    const Eigen::VectorXd d_t = delta_t_ * m;
    // pull: (1 - mu) sum_q d_t(q), gradient (1 - mu) sum_q delta_t(q)
    double loss = (1.0 - mu_) * d_t.sum();
    *g = pull_gradient_;
    Eigen::VectorXd w_t = Eigen::VectorXd::Zero(d_t.size());  // push weight per target pair
    std::int64_t active = 0;
    const double w = mu_ * imp.weight;
    const std::size_t P = imp.i.size();
    const bool dense = static_cast<double>(P) > 0.125 * n_ * static_cast<double>(n_);
    if (dense) {
      // Many pairs: distances of all pairs by one GEMM in Z = X diag(sqrt(m)), and the
      // impostor gradient sum_il W_il delta_il by a second GEMM:
      //   sum_il W_il (x_id - x_ld)^2 = sum_i r_i x_id^2 + sum_l c_l x_ld^2 - 2 sum_i x_id (W X)_id
      //   with r = W 1, c = W^T 1.
      // (Dm is symmetric and column-major: read Dm(l, i) so the inner loop over l walks down
      // a column; Wt = W^T is filled the same way.)
      AllPairDistances(m);
      Wt_.setZero(n_, n_);
      for (std::size_t p = 0; p < P; ++p) {
        const int i = imp.i[p], l = imp.l[p];
        const double d_il = Dm_(l, i);
        int count = 0;
        for (int q = target_begin_[i]; q < target_begin_[i + 1]; ++q) {
          const double hinge = 1.0 + d_t[q] - d_il;  // Eq. 3 slack xi_ijl
          if (hinge > 0.0) {
            loss += w * hinge;
            w_t[q] += w;
            ++count;
          }
        }
        if (count > 0) Wt_(l, i) += w * count;
        active += count;
      }
      // r = W 1 = Wt^T 1, c = W^T 1 = Wt 1, W X = Wt^T X
      const Eigen::VectorXd r = Wt_.colwise().sum().transpose();
      const Eigen::VectorXd c = Wt_.rowwise().sum();
      WX_.noalias() = Wt_.transpose() * X_;
      const Eigen::VectorXd push = X2_.transpose() * (r + c) -
                                   2.0 * (X_.array() * WX_.array()).colwise().sum().transpose().matrix();
      *g -= push;
    } else {
      Eigen::RowVectorXd sq(D_);
      Eigen::VectorXd push = Eigen::VectorXd::Zero(D_);
      for (std::size_t p = 0; p < P; ++p) {
        const int i = imp.i[p], l = imp.l[p];
        // delta_il = (x_i - x_l)^2 ; d_il = delta_il . m
        sq = (Xr_.row(i) - Xr_.row(l)).array().square().matrix();
        const double d_il = sq.dot(m.transpose());
        int count = 0;
        for (int q = target_begin_[i]; q < target_begin_[i + 1]; ++q) {
          const double hinge = 1.0 + d_t[q] - d_il;
          if (hinge > 0.0) {
            loss += w * hinge;
            w_t[q] += w;
            ++count;
          }
        }
        if (count > 0) push.noalias() += (w * count) * sq.transpose();
        active += count;
      }
      *g -= push;
    }
    // + mu sum_active delta_ij  ( = delta_t^T w_t )
    g->noalias() += delta_t_.transpose() * w_t;
    if (active_triplets != nullptr) *active_triplets = active;
    return loss;
  }

  // Candidate impostor pairs at m: all (i, l), y_l != y_i, with
  //   D_M(i, l) < kBandFactor^2 (1 + max_{j in N(i)} D_M(i, j)).
  // For any m' with m/kBandFactor <= m' <= kBandFactor m (elementwise; see InBand), a pair
  // outside this set has D_M'(i, l) >= kBandFactor (1 + reach) >= 1 + D_M'(i, j) for every
  // target j, so its hinge is inactive: evaluating only the candidates is exact in the band.
  ImpostorSet Refresh(const Eigen::VectorXd& m, std::int64_t max_pairs, std::mt19937_64& rng) {
    const Eigen::VectorXd d_t = delta_t_ * m;
    AllPairDistances(m);
    ImpostorSet imp;
    for (int i = 0; i < n_; ++i) {
      if (target_begin_[i] == target_begin_[i + 1]) continue;
      double reach = 0.0;
      for (int q = target_begin_[i]; q < target_begin_[i + 1]; ++q) reach = std::max(reach, d_t[q]);
      const double threshold = kBandFactor * kBandFactor * (1.0 + reach);
      for (int l = 0; l < n_; ++l) {
        if (y_[l] != y_[i] && !SameGroup(i, l) && Dm_(l, i) < threshold) {  // Dm symmetric: walk column i
          imp.i.push_back(i);
          imp.l.push_back(l);
        }
      }
    }
    const std::int64_t total = static_cast<std::int64_t>(imp.i.size());
    if (total > max_pairs) {
      // Seeded uniform subsample; keep the grouping by i (sorted indices).
      std::vector<std::int64_t> idx(total);
      std::iota(idx.begin(), idx.end(), 0);
      std::shuffle(idx.begin(), idx.end(), rng);
      idx.resize(max_pairs);
      std::sort(idx.begin(), idx.end());
      ImpostorSet sub;
      sub.i.reserve(max_pairs);
      sub.l.reserve(max_pairs);
      for (std::int64_t p : idx) {
        sub.i.push_back(imp.i[p]);
        sub.l.push_back(imp.l[p]);
      }
      sub.weight = static_cast<double>(total) / static_cast<double>(max_pairs);
      return sub;
    }
    return imp;
  }

 private:
  bool SameGroup(int i, int l) const { return groups_.size() != 0 && groups_[i] == groups_[l]; }

  void BuildTargets(int k, const Eigen::VectorXd& target_metric) {
    // Target neighbours: k nearest same-class points in the Euclidean input metric (§2.1) on
    // the first pass, in the previous pass's learned metric afterwards.
    const Eigen::MatrixXd Zt = X_ * target_metric.cwiseSqrt().asDiagonal();
    const Eigen::MatrixXd D2 = PairwiseSquaredDistances<double>(Zt, Zt);
    target_begin_.assign(n_ + 1, 0);
    std::vector<int> tj;
    Eigen::VectorXd row(n_);
    for (int i = 0; i < n_; ++i) {
      for (int l = 0; l < n_; ++l) {
        const bool excluded = l == i || y_[l] != y_[i] || SameGroup(i, l);
        row[l] = excluded ? std::numeric_limits<double>::infinity() : D2(l, i);  // D2 symmetric: walk column i
      }
      for (const Neighbour& nb : SmallestK(row, k)) {
        if (std::isinf(nb.squared_distance)) break;  // class has fewer than k + 1 members
        tj.push_back(nb.index);
      }
      target_begin_[i + 1] = static_cast<int>(tj.size());
    }
    Xr_ = X_;
    X2_ = X_.array().square().matrix();
    delta_t_.resize(static_cast<int>(tj.size()), D_);
    for (int i = 0; i < n_; ++i) {
      for (int q = target_begin_[i]; q < target_begin_[i + 1]; ++q) {
        delta_t_.row(q) = (Xr_.row(i) - Xr_.row(tj[q])).array().square().matrix();
      }
    }
    pull_gradient_ = (1.0 - mu_) * delta_t_.colwise().sum().transpose();
  }

  // Dm_ = all squared distances D_M at m: Z = X diag(sqrt(m)), Dm = |z_i|^2 + |z_j|^2 - 2 Z Z^T.
  void AllPairDistances(const Eigen::VectorXd& m) {
    Z_.noalias() = X_ * m.cwiseSqrt().asDiagonal();
    const Eigen::VectorXd z2 = Z_.rowwise().squaredNorm();
    Dm_.resize(n_, n_);
    Dm_.noalias() = -2.0 * Z_ * Z_.transpose();
    Dm_.colwise() += z2;
    Dm_.rowwise() += z2.transpose();
    Dm_ = Dm_.cwiseMax(0.0);
  }

  Eigen::MatrixXd X_;
  Eigen::MatrixXd X2_;  // X .* X
  RowMatrix Xr_;  // row-major copy: contiguous rows for the sparse pair loop
  Eigen::MatrixXd Z_, Dm_, Wt_, WX_;  // work buffers of the dense path
  Eigen::VectorXi y_;
  Eigen::VectorXi groups_;  // empty = no groups
  int n_;
  int D_;
  double mu_;
  std::vector<int> target_begin_;  // targets of i are rows [begin[i], begin[i+1]) of delta_t_
  Eigen::MatrixXd delta_t_;        // (#target pairs) x D squared differences
  Eigen::VectorXd pull_gradient_;  // (1 - mu) sum_q delta_t(q)
};


// Scale of m for step sizes: max(m), or 1 when m = 0 (all features switched off).
double StepScale(const Eigen::VectorXd& m) {
  const double top = m.maxCoeff();
  return top > 0.0 ? top : 1.0;
}

// Projected sub-gradient descent from *m on one set of target neighbours; returns converged.
// Every loss value is exact (unless the candidate set was subsampled): each evaluated m lies
// in the band of the candidate set it is evaluated with, and a step leaving the band first
// refreshes the set at the new point. With a subsample, each accept / reject compares two
// estimates under the same subset (the current point is re-evaluated after every redraw).
bool Descend(LmnnProblem& problem, const LmnnOptions& options, std::mt19937_64& rng,
             Eigen::VectorXd* m, LmnnResult* result) {
  ImpostorSet imp = problem.Refresh(*m, options.max_impostor_pairs, rng);
  result->subsampled |= imp.weight != 1.0;
  Eigen::VectorXd m_ref = *m;
  ++result->refreshes;
  Eigen::VectorXd g;
  double loss = problem.Evaluate(*m, imp, &g, &result->active_triplets);
  result->loss_history.push_back(loss);
  const double g_max = g.cwiseAbs().maxCoeff();
  if (!(g_max > 0.0)) return true;
  // eta chosen so that the first step moves the steepest coordinate by initial_step * max(m).
  double eta = options.initial_step * StepScale(*m) / g_max;
  int accepted_since_refresh = 0;
  Eigen::VectorXd g_new;
  const double budget = static_cast<double>(options.max_iterations) * options.passes;
  for (int it = 0; it < options.max_iterations; ++it) {
    ++result->iterations;
    if (options.progress) options.progress(std::min(0.999, result->iterations / budget));
    // m_new = max(0, m - eta g): sub-gradient step + projection onto m >= 0 (diagonal PSD cone)
    const Eigen::VectorXd m_new = (*m - eta * g).cwiseMax(0.0);
    // The projected step does not move m: every descent direction is blocked by m >= 0.
    if (m_new == *m) return true;
    if (!InBand(m_new, m_ref) || accepted_since_refresh >= options.impostor_refresh_every) {
      const bool was_subsample = imp.weight != 1.0;
      imp = problem.Refresh(m_new, options.max_impostor_pairs, rng);
      m_ref = m_new;
      ++result->refreshes;
      accepted_since_refresh = 0;
      result->subsampled |= imp.weight != 1.0;
      // A subsample's E is an estimate that depends on the subset drawn. The test below must
      // compare m and m_new under one subset: re-evaluate the current point under the new one.
      // (Comparing with the old subset's value stalled the descent: on 1,869 cap rows a redraw
      // put E(m) ~100 above the stored value, every step was then rejected until eta vanished,
      // and the fit "converged" at E = 19,274 where the fixed descent reaches 9,951.)
      if (was_subsample || imp.weight != 1.0) loss = problem.Evaluate(*m, imp, &g, &result->active_triplets);
    }
    std::int64_t active_new = 0;
    const double loss_new = problem.Evaluate(m_new, imp, &g_new, &active_new);
    if (loss_new < loss) {
      const double relative_decrease = (loss - loss_new) / std::max(std::abs(loss), 1e-300);
      *m = m_new;
      loss = loss_new;
      g = g_new;
      result->active_triplets = active_new;
      eta *= options.step_increase;
      ++accepted_since_refresh;
      result->loss_history.push_back(loss);
      if (relative_decrease < options.tolerance) return true;
    } else {
      eta *= options.step_decrease;
      // No step of length >= 1e-12 max(m) lowers E: a sub-stationary point.
      if (eta * g.cwiseAbs().maxCoeff() < 1e-12 * StepScale(*m)) return true;
    }
  }
  return false;
}

}  // namespace

namespace {

// Shared checks of FitLmnnDiagonal and LmnnLoss; `where` names the caller in messages.
absl::Status ValidateInputs(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels, const Eigen::VectorXi& groups,
                            const char* where) {
  const int n = static_cast<int>(X.rows());
  const int D = static_cast<int>(X.cols());
  if (n < 2 || D < 1 || labels.size() != n) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": X is ", n, " x ", D, " and labels has ", labels.size(),
                                                   " entries (need n >= 2, D >= 1, equal n)"));
  }
  if (!X.allFinite()) return absl::InvalidArgumentError(absl::StrCat(where, ": X has non-finite entries"));
  if (groups.size() != 0 && groups.size() != n) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": ", n, " rows and ", groups.size(),
                                                   " group ids (need equal, or none)"));
  }
  const std::set<int> classes(labels.data(), labels.data() + n);
  if (classes.size() < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": need at least two classes, all ", n, " labels are ", labels[0]));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<LmnnResult> FitLmnnDiagonal(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels,
                                           const LmnnOptions& options, const Eigen::VectorXi& groups) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (absl::Status s = ValidateInputs(X, labels, groups, "FitLmnnDiagonal"); !s.ok()) return s;
  const int n = static_cast<int>(X.rows());
  const int D = static_cast<int>(X.cols());

  std::mt19937_64 rng(options.seed);
  LmnnResult result;
  // Descent coordinates (header): x~ = x ./ s, m~ = m .* s^2; s = 1 for the plain descent.
  Eigen::VectorXd s = Eigen::VectorXd::Ones(D);
  if (options.unit_variance_descent) {
    const Eigen::RowVectorXd mean = X.colwise().mean();
    Eigen::VectorXd sd(D);
    for (int d = 0; d < D; ++d) sd[d] = std::sqrt((X.col(d).array() - mean[d]).square().sum() / n);
    // Columns constant up to rounding (sd below 1e-6 of the largest, e.g. a feature that only
    // varies by 1e-16 in float noise) keep s = 1: rescaling them to unit variance would let the
    // descent move m~ by O(1) and m = m~ / s^2 by 1e30 (seen on the zoo's tool_use data).
    const double floor = 1e-6 * sd.maxCoeff();
    for (int d = 0; d < D; ++d) {
      if (sd[d] > floor && std::isfinite(1.0 / (sd[d] * sd[d]))) s[d] = sd[d];
    }
  }
  const bool rescaled = (s.array() != 1.0).any();
  const Eigen::MatrixXd Xs = rescaled ? Eigen::MatrixXd(X * s.cwiseInverse().asDiagonal()) : X;
  const Eigen::VectorXd s2 = s.cwiseProduct(s);
  Eigen::VectorXd m = s2;  // m = 1: start at the Euclidean metric
  for (int pass = 0; pass < options.passes; ++pass) {
    // Later passes: targets re-chosen in the learned metric, descent restarted from it.
    LmnnProblem problem(Xs, labels, groups, options, m);
    result.converged = Descend(problem, options, rng, &m, &result);
  }
  result.diagonal = rescaled ? Eigen::VectorXd(m.cwiseQuotient(s2)) : m;
  if (options.progress) options.progress(1.0);
  return result;
}

absl::StatusOr<double> LmnnLoss(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels, const Eigen::VectorXd& m,
                                const LmnnOptions& options, const Eigen::VectorXi& groups) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (absl::Status s = ValidateInputs(X, labels, groups, "LmnnLoss"); !s.ok()) return s;
  if (m.size() != X.cols() || !m.allFinite() || (m.array() < 0.0).any()) {
    return absl::InvalidArgumentError(absl::StrCat("LmnnLoss: m has ", m.size(), " entries for ", X.cols(),
                                                   " columns (need equal, finite, >= 0)"));
  }
  // The candidate set at m itself holds every pair with a positive hinge (Refresh), and no cap
  // on its size means no subsample: the value is exact.
  LmnnProblem problem(X, labels, groups, options, Eigen::VectorXd::Ones(X.cols()));
  std::mt19937_64 unused_rng(0);
  const ImpostorSet all = problem.Refresh(m, std::numeric_limits<std::int64_t>::max(), unused_rng);
  Eigen::VectorXd g;
  return problem.Evaluate(m, all, &g, nullptr);
}

Eigen::VectorXd ShrinkTowardEuclidean(const Eigen::VectorXd& m, const Eigen::MatrixXd& X, double lambda) {
  if (lambda == 0.0) return m;  // the same k-NN as c m, and the unshrunk model bit for bit
  const Eigen::Index D = m.size();
  if (X.rows() < 2) return (1.0 - lambda) * m + lambda * Eigen::VectorXd::Ones(D);
  const Eigen::RowVectorXd mean = X.colwise().mean();
  const Eigen::VectorXd var = ((X.rowwise() - mean).array().square().colwise().sum() / (X.rows() - 1.0)).transpose();
  const double spread = m.dot(var);
  if (!(spread > 0.0) || !std::isfinite(spread)) return Eigen::VectorXd::Ones(D);
  const double c = var.sum() / spread;
  return ((1.0 - lambda) * c) * m + lambda * Eigen::VectorXd::Ones(D);
}

}  // namespace graspd::models
