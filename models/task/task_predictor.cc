#include "models/task/task_predictor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "absl/strings/str_cat.h"
#include "models/eval/split_rows.h"
#include "models/gp/logistic_gaussian_integral.h"

namespace graspd::models {
namespace {

constexpr int kFpfhBins = 33;
// Tolerance of the Laplace-posterior consistency checks (quantities are O(1)).
constexpr double kPosteriorTolerance = 1e-5;

absl::Status Invalid(const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat("task model: ", what));
}

absl::Status CheckSize(const char* name, Eigen::Index got, Eigen::Index want) {
  if (got == want) return absl::OkStatus();
  return Invalid(absl::StrCat(name, " has ", got, " entries, expected ", want));
}

absl::Status CheckFeatureSection(const TrainedTaskModel& m) {
  const int D = static_cast<int>(m.feature_names.size());
  if (D < 1) return Invalid("no feature names");
  if (absl::Status s = CheckSize("histogram_mask", static_cast<Eigen::Index>(m.histogram_mask.size()), D); !s.ok()) return s;
  if (absl::Status s = CheckSize("feature_mean", m.feature_mean.size(), D); !s.ok()) return s;
  if (absl::Status s = CheckSize("feature_sd", m.feature_sd.size(), D); !s.ok()) return s;
  if (absl::Status s = CheckSize("lmnn_diagonal", m.metric_diagonal.size(), D); !s.ok()) return s;
  if (absl::Status s = CheckSize("kde_bandwidths", m.kde_bandwidths.size(), D); !s.ok()) return s;
  if (m.demonstrations.cols() != D) {
    return Invalid(absl::StrCat("demonstrations have ", m.demonstrations.cols(), " columns, ", D,
                                " feature names"));
  }
  if (absl::Status s = CheckSize("demonstration_labels", m.demonstration_labels.size(), m.demonstrations.rows());
      !s.ok()) {
    return s;
  }
  if (m.knn_k < 1 || m.kde_k < 1) return Invalid(absl::StrCat("k must be >= 1 (knn ", m.knn_k, ", kde ", m.kde_k, ")"));
  if (m.knn_min_positive < 0 || m.knn_min_positive > m.knn_k) {
    return Invalid(absl::StrCat("knn_min_positive ", m.knn_min_positive, " must be in [0, knn_k = ", m.knn_k, "]"));
  }
  if (!m.metric_diagonal.allFinite() || (m.metric_diagonal.array() < 0.0).any() ||
      !(m.metric_diagonal.array() > 0.0).any()) {
    return Invalid("lmnn_diagonal must be finite, >= 0, with at least one positive entry");
  }
  if (!m.demonstrations.allFinite()) return Invalid("demonstrations have non-finite entries");
  if (!m.kde_bandwidths.allFinite()) return Invalid("kde_bandwidths have non-finite entries");
  int positives = 0;
  for (int i = 0; i < m.demonstration_labels.size(); ++i) {
    const int l = m.demonstration_labels[i];
    if (l != 0 && l != 1) return Invalid(absl::StrCat("demonstration_labels[", i, "] = ", l, " (need 0 or 1)"));
    positives += l;
  }
  const int n = static_cast<int>(m.demonstration_labels.size());
  if (positives < 2 || positives == n) {
    return Invalid(absl::StrCat("need >= 2 positive and >= 1 negative demonstrations, have ", positives,
                                " positive of ", n));
  }
  if (m.fpfh_codebook.size() > 0 && m.fpfh_codebook.cols() != kFpfhBins) {
    return Invalid(absl::StrCat("fpfh_codebook has ", m.fpfh_codebook.cols(), " columns, expected ", kFpfhBins));
  }
  if (!m.fpfh_codebook.allFinite()) return Invalid("fpfh_codebook has non-finite entries");
  return absl::OkStatus();
}

absl::Status CheckGpShapes(const TrainedTaskModel& m) {
  const int M = static_cast<int>(m.metric_names.size());
  const int S = static_cast<int>(m.selected_metrics.size());
  if (M < 1) return Invalid("GP present but no metric names");
  if (S < 1) return Invalid("GP present but no selected metrics");
  std::set<int> seen;
  for (int s : m.selected_metrics) {
    if (s < 0 || s >= M) return Invalid(absl::StrCat("selected metric index ", s, " outside [0, ", M, ")"));
    if (!seen.insert(s).second) return Invalid(absl::StrCat("selected metric index ", s, " repeated"));
  }
  if (m.pca_components.rows() != S) {
    return Invalid(absl::StrCat("pca_components have ", m.pca_components.rows(), " rows, ", S, " selected metrics"));
  }
  const Eigen::Index C = m.pca_components.cols();
  if (absl::Status s = CheckSize("gp_length_scales", m.gp_length_scales.size(), C); !s.ok()) return s;
  if (m.gp_inputs.cols() != C) {
    return Invalid(absl::StrCat("gp_inputs have ", m.gp_inputs.cols(), " columns, ", C, " PCA components"));
  }
  const Eigen::Index g = m.gp_inputs.rows();
  if (absl::Status s = CheckSize("gp_labels", m.gp_labels.size(), g); !s.ok()) return s;
  if (absl::Status s = CheckSize("gp_grad_log_lik", m.gp_grad_log_lik.size(), g); !s.ok()) return s;
  if (absl::Status s = CheckSize("gp_sqrt_w", m.gp_sqrt_w.size(), g); !s.ok()) return s;
  if (m.gp_cholesky.rows() != g || m.gp_cholesky.cols() != g) {
    return Invalid(absl::StrCat("gp_cholesky is ", m.gp_cholesky.rows(), " x ", m.gp_cholesky.cols(),
                                ", expected ", g, " x ", g));
  }
  for (Eigen::Index i = 0; i < g; ++i) {
    if (m.gp_labels[i] != 1.0 && m.gp_labels[i] != -1.0) {
      return Invalid(absl::StrCat("gp_labels[", i, "] = ", m.gp_labels[i], " (need -1 or +1)"));
    }
  }
  return absl::OkStatus();
}

// The stored posterior must be the Laplace mode of its own kernel and labels (GPML Alg. 3.1):
//   f = K grad,  grad = t - sigma(f),  sqrt_w = sqrt(sigma(f) (1 - sigma(f))),
//   diag(L L^T) = diag(B) = 1 + w .* diag(K) = 1 + sqrt_w^2 sigma_f^2.
// O(g^2 C); catches edited hyperparameters, inputs, labels or posterior vectors.
absl::Status CheckPosteriorConsistency(const TrainedTaskModel& m, const ArdSeKernel& kernel) {
  const Eigen::MatrixXd K = kernel.Gram(m.gp_inputs);
  const Eigen::VectorXd f = K * m.gp_grad_log_lik;
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    const double p = Sigmoid(f[i]);
    const double t = (m.gp_labels[i] + 1.0) / 2.0;
    if (std::abs(t - p - m.gp_grad_log_lik[i]) > kPosteriorTolerance) {
      return Invalid(absl::StrCat("GP posterior is not a Laplace mode at point ", i, ": t - sigma(f) = ", t - p,
                                  ", stored grad ", m.gp_grad_log_lik[i]));
    }
    if (std::abs(std::sqrt(p * (1.0 - p)) - m.gp_sqrt_w[i]) > kPosteriorTolerance) {
      return Invalid(absl::StrCat("GP posterior W^1/2 disagrees with the mode at point ", i));
    }
    const double diag_llt = m.gp_cholesky.row(i).head(i + 1).squaredNorm();
    const double diag_b = 1.0 + m.gp_sqrt_w[i] * m.gp_sqrt_w[i] * kernel.signal_variance();
    if (std::abs(diag_llt - diag_b) > kPosteriorTolerance * diag_b) {
      return Invalid(absl::StrCat("GP Cholesky factor disagrees with B at point ", i, ": (L L^T)_ii = ", diag_llt,
                                  ", B_ii = ", diag_b));
    }
  }
  return absl::OkStatus();
}

// The ranker (optional) is indexed like metric_names and needs the GP, whose rows it scores.
absl::Status CheckRanker(const TrainedTaskModel& m) {
  if (!m.has_ranker()) {
    if (m.rank_mean.size() > 0 || m.rank_scale.size() > 0) return Invalid("ranker mean / scale without weights");
    return absl::OkStatus();
  }
  if (!m.has_gp()) return Invalid("a success ranker needs the GP's metrics, and the model has no GP");
  const Eigen::Index M = static_cast<Eigen::Index>(m.metric_names.size());
  const Eigen::Index weights = m.rank_quadratic ? QuadraticColumns(static_cast<int>(M)) : M;
  if (absl::Status s = CheckSize("rank_weights", m.rank_weights.size(), weights); !s.ok()) return s;
  if (m.rank_quadratic && !(m.rank_clip > 0.0 && std::isfinite(m.rank_clip))) {
    return Invalid(absl::StrCat("rank_clip = ", m.rank_clip, " (a quadratic ranker needs a finite clip > 0)"));
  }
  if (absl::Status s = CheckSize("rank_mean", m.rank_mean.size(), M); !s.ok()) return s;
  if (absl::Status s = CheckSize("rank_scale", m.rank_scale.size(), M); !s.ok()) return s;
  if (!m.rank_weights.allFinite() || !m.rank_mean.allFinite()) return Invalid("ranker has non-finite entries");
  if (!(m.rank_kde_weight >= 0.0 && m.rank_kde_weight <= 1.0)) {
    return Invalid(absl::StrCat("rank_kde_weight = ", m.rank_kde_weight, " (need a weight in [0, 1])"));
  }
  for (Eigen::Index j = 0; j < M; ++j) {
    if (!(m.rank_scale[j] > 0.0) || !std::isfinite(m.rank_scale[j])) {
      return Invalid(absl::StrCat("rank_scale[", j, "] = ", m.rank_scale[j], " (need finite and > 0)"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status CheckFiniteRows(const Eigen::MatrixXd& X, const char* what, const std::vector<std::string>& column_names) {
  // Fast path (a branch-free pass the compiler vectorizes; Eigen's allFinite is several times
  // slower here): |x| <= DBL_MAX is false exactly for inf and NaN.
  bool all_finite = true;
  const double* data = X.data();
  for (Eigen::Index i = 0; i < X.size(); ++i) all_finite &= std::abs(data[i]) <= std::numeric_limits<double>::max();
  if (all_finite) return absl::OkStatus();
  for (Eigen::Index r = 0; r < X.rows(); ++r) {
    for (Eigen::Index c = 0; c < X.cols(); ++c) {
      if (std::isfinite(X(r, c))) continue;
      const std::string name =
          c < static_cast<Eigen::Index>(column_names.size()) ? absl::StrCat(" (", column_names[c], ")") : "";
      return absl::InvalidArgumentError(absl::StrCat(what, " row ", r, " column ", c, name, " is ", X(r, c)));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<TaskPredictor> TaskPredictor::Create(const TrainedTaskModel& model) {
  if (model.format_version != kTaskModelFormatVersion) {
    return Invalid(absl::StrCat("format version ", model.format_version, ", this build reads ",
                                kTaskModelFormatVersion));
  }
  if (absl::Status s = CheckFeatureSection(model); !s.ok()) return s;
  TaskPredictor p;
  p.model_ = model;
  absl::StatusOr<Standardizer> standardizer =
      Standardizer::FromParameters(model.feature_mean, model.feature_sd, model.histogram_mask);
  if (!standardizer.ok()) return standardizer.status();
  p.standardizer_ = *std::move(standardizer);

  absl::StatusOr<KnnClassifier> knn =
      KnnClassifier::Create(model.demonstrations, model.demonstration_labels, model.metric_diagonal, model.knn_k);
  if (!knn.ok()) return knn.status();
  p.knn_ = *std::move(knn);
  p.max_embedded_ = p.knn_.index().MaxEmbeddedMagnitude(kStandardizedClip);
  for (int d = 0; d < model.metric_diagonal.size(); ++d) {
    if (!(model.metric_diagonal[d] > 0.0)) p.inactive_dimensions_.push_back(d);
  }
  p.positive_column_ = p.knn_.ClassColumn(1);

  // Eq. 1 runs over the positive demonstrations only.
  const Eigen::Index n_pos = model.demonstration_labels.sum();
  Eigen::MatrixXd positives(n_pos, model.demonstrations.cols());
  for (Eigen::Index i = 0, r = 0; i < model.demonstrations.rows(); ++i) {
    if (model.demonstration_labels[i] != 1) continue;
    positives.row(r++) = model.demonstrations.row(i);
    p.positive_rows_.push_back(static_cast<int>(i));
  }
  absl::StatusOr<KdeRanker> kde =
      KdeRanker::FromParameters(positives, model.metric_diagonal, model.kde_bandwidths, model.kde_k);
  if (!kde.ok()) return kde.status();
  p.kde_ = *std::move(kde);

  if (model.has_gp()) {
    if (absl::Status s = CheckGpShapes(model); !s.ok()) return s;
    absl::StatusOr<Pca> pca = Pca::FromParameters(model.pca_mean, model.pca_scale, model.pca_components);
    if (!pca.ok()) return pca.status();
    p.pca_ = *std::move(pca);
    absl::StatusOr<ArdSeKernel> kernel = ArdSeKernel::Create(model.gp_length_scales, model.gp_signal_sd);
    if (!kernel.ok()) return kernel.status();
    absl::StatusOr<GpClassifier> gp = GpClassifier::FromPosterior(model.gp_inputs, *kernel, model.gp_grad_log_lik,
                                                                  model.gp_sqrt_w, model.gp_cholesky);
    if (!gp.ok()) return gp.status();
    if (absl::Status s = CheckPosteriorConsistency(model, *kernel); !s.ok()) return s;
    p.gp_ = *std::move(gp);
  }
  if (absl::Status s = CheckRanker(model); !s.ok()) return s;
  p.ranker_.mean = model.rank_mean;
  p.ranker_.scale = model.rank_scale;
  p.ranker_.weights = model.rank_weights;
  p.ranker_.form = model.rank_quadratic ? RankerForm::kQuadratic : RankerForm::kLinear;
  p.ranker_.clip = model.rank_clip;
  return p;
}

std::vector<int> TaskPredictor::GpRows(const TaskPredictionBatch& filtered, const PredictOptions& options) const {
  std::vector<int> rows;
  if (!has_gp()) return rows;
  const Eigen::Index m = filtered.knn_label.size();
  rows.reserve(static_cast<std::size_t>(m));
  for (Eigen::Index i = 0; i < m; ++i) {
    if (options.score_rejected || filtered.knn_label[i] == 1) rows.push_back(static_cast<int>(i));
  }
  if (options.max_scored > 0 && static_cast<int>(rows.size()) > options.max_scored) {
    // Keep the max_scored best-ranked rows (KDE log-likelihood, descending), in row order.
    std::stable_sort(rows.begin(), rows.end(), [&](int a, int b) {
      return filtered.kde_log_likelihood[a] > filtered.kde_log_likelihood[b];
    });
    rows.resize(static_cast<std::size_t>(options.max_scored));
    std::sort(rows.begin(), rows.end());
  }
  return rows;
}

absl::StatusOr<TaskPredictionBatch> TaskPredictor::Predict(const Eigen::MatrixXd& features,
                                                           const Eigen::MatrixXd& metrics,
                                                           const PredictOptions& options) const {
  const Eigen::Index m = features.rows();
  if (features.cols() != feature_dimension() && !(m == 0 && features.cols() == 0)) {
    return absl::InvalidArgumentError(absl::StrCat("task model '", model_.task, "': features have ",
                                                   features.cols(), " columns, the model uses ",
                                                   feature_dimension()));
  }
  const bool use_metrics = has_gp() && metrics.size() > 0;
  if (use_metrics && (metrics.rows() != m || metrics.cols() != metric_dimension())) {
    return absl::InvalidArgumentError(absl::StrCat("task model '", model_.task, "': metrics are ", metrics.rows(),
                                                   " x ", metrics.cols(), ", expected ", m, " x ",
                                                   metric_dimension()));
  }
  TaskPredictionBatch out;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (m == 0) {
    out.knn_label.resize(0);
    out.knn_vote.resize(0);
    out.kde_log_likelihood.resize(0);
    out.p_success = out.latent_mean = out.latent_variance = out.success_rank = Eigen::VectorXd(0);
    out.has_gp = use_metrics;
    return out;
  }
  // Step 6: z = standardized features; k-NN vote in D_M (Eq. 2).
  // One embedding and one distance pass serve both the k-NN filter (all demonstrations) and
  // the KDE (positives): both use the LMNN diagonal, so they embed identically. Zq =
  // Embed(TransformClipped(features)), computed in one pass that also checks the active
  // columns for non-finite entries (the other columns are checked here; any failure is named
  // by CheckFiniteRows).
  bool active_finite = true;
  const RowMatrixXd Zq = knn_.index().EmbedStandardizedClipped(features, standardizer_.mean(), standardizer_.sd(),
                                                               kStandardizedClip, &active_finite);
  bool inactive_finite = true;
  for (int d : inactive_dimensions_) inactive_finite &= features.col(d).allFinite();
  if (!active_finite || !inactive_finite) {
    if (absl::Status s = CheckFiniteRows(features, "features", model_.feature_names); !s.ok()) return s;
  }
  // Clipped values are at most kStandardizedClip sqrt(m_d): only a huge metric weight can lift
  // them beyond the range of the search's float first pass, so the per-entry check runs only
  // for such a model.
  for (Eigen::Index r = 0; max_embedded_ > kMaxEmbeddedMagnitude && r < Zq.rows(); ++r) {
    for (Eigen::Index c = 0; c < Zq.cols(); ++c) {
      if (std::abs(Zq(r, c)) <= kMaxEmbeddedMagnitude) continue;
      const int d = knn_.index().active_dimensions()[static_cast<std::size_t>(c)];
      const std::string name = d < static_cast<int>(model_.feature_names.size())
                                   ? absl::StrCat(" (", model_.feature_names[static_cast<std::size_t>(d)], ")")
                                   : "";
      return absl::InvalidArgumentError(absl::StrCat("features row ", r, " column ", d, name, " is ", features(r, d),
                                                     ": beyond the range the task model's k-NN search takes"));
    }
  }
  NeighbourTable all, positives;
  // The vote only counts classes: with two classes and odd k it cannot tie, so the filter's
  // neighbours are needed as a set (no exact recompute when a query has exactly k candidates).
  knn_.index().SearchEmbeddedWithSubset(Zq, knn_.k(), positive_rows_, kde_.k(), &all, &positives,
                                        knn_.VoteIsOrderFree() ? NeighbourOrder::kSet : NeighbourOrder::kExact);
  const KnnPrediction knn = knn_.PredictFromNeighbours(all);
  out.knn_vote = knn.votes.col(positive_column_);
  if (model_.knn_min_positive > 0) {
    // Counts, not fractions, against the threshold (votes are count / k' with k' = min(k, n)).
    out.knn_label = ((out.knn_vote.array() * all.k()).round() >= model_.knn_min_positive).cast<int>();
  } else {
    out.knn_label = knn.labels;
  }
  // Step 7: Eq. 1 over the kde_k nearest positives.
  // The KDE's neighbours as rows of the filter's index (the same embedded demonstrations, just
  // read by the search), not of the ranker's own copy.
  Eigen::MatrixXi positive_rows(positives.index.rows(), positives.index.cols());
  for (Eigen::Index i = 0; i < positives.index.size(); ++i) positive_rows.data()[i] = positive_rows_[positives.index.data()[i]];
  out.kde_log_likelihood = kde_.LogLikelihoodFromRows(Zq, knn_.index().embedded_references(), positive_rows);
  // Step 8: GP on PCA(selected metrics).
  out.has_gp = use_metrics;
  out.p_success = out.latent_mean = out.latent_variance = out.success_rank = Eigen::VectorXd::Constant(m, nan);
  if (use_metrics) {
    const std::vector<int> rows = GpRows(out, options);
    for (int r : rows) {
      for (Eigen::Index c = 0; c < metrics.cols(); ++c) {
        if (std::isfinite(metrics(r, c))) continue;
        const std::string name = c < static_cast<Eigen::Index>(model_.metric_names.size())
                                     ? absl::StrCat(" (", model_.metric_names[c], ")")
                                     : "";
        return absl::InvalidArgumentError(absl::StrCat("metrics row ", r, " column ", c, name, " is ", metrics(r, c)));
      }
    }
    Eigen::MatrixXd selected(static_cast<Eigen::Index>(rows.size()), metrics.cols());
    for (std::size_t r = 0; r < rows.size(); ++r) selected.row(static_cast<Eigen::Index>(r)) = metrics.row(rows[r]);
    const Eigen::MatrixXd U = pca_.Transform(SelectColumns(selected, model_.selected_metrics));
    const GpPrediction gp = gp_.Predict(U);
    const Eigen::VectorXd rank = has_ranker() ? ranker_.Score(selected) : Eigen::VectorXd();
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const Eigen::Index i = static_cast<Eigen::Index>(r);
      out.p_success[rows[r]] = gp.probability[i];
      out.latent_mean[rows[r]] = gp.latent_mean[i];
      out.latent_variance[rows[r]] = gp.latent_variance[i];
      if (has_ranker()) out.success_rank[rows[r]] = rank[i];
    }
  }
  return out;
}

}  // namespace graspd::models
