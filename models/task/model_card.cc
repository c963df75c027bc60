#include "models/task/model_card.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace graspd::models {
namespace {

std::string ConfusionTable(const ConfusionMatrix& cm) {
  if (cm.classes.empty()) return "(not evaluated)\n";
  std::string out = "| true \\ predicted |";
  for (int c : cm.classes) absl::StrAppend(&out, " ", c, " |");
  absl::StrAppend(&out, "\n|---|");  // one separator cell per column: the label column and each class
  for (std::size_t c = 0; c < cm.classes.size(); ++c) absl::StrAppend(&out, "---|");
  absl::StrAppend(&out, "\n");
  for (std::size_t r = 0; r < cm.classes.size(); ++r) {
    absl::StrAppend(&out, "| ", cm.classes[r], " |");
    for (std::size_t c = 0; c < cm.classes.size(); ++c) {
      absl::StrAppend(&out, " ", cm.counts(static_cast<int>(r), static_cast<int>(c)), " |");
    }
    absl::StrAppend(&out, "\n");
  }
  return out;
}

}  // namespace

std::string ModelCardMarkdown(const TrainedTaskModel& m, const TrainingReport& rep, int top_features) {
  std::string out = absl::StrCat("# Task model: ", m.task, "\n\n");
  absl::StrAppend(&out, "- gripper: `", m.gripper, "`\n- created: ", m.created_time, "\n- data hash: `", m.data_hash,
                  "`\n- format version: ", m.format_version, "\n- demonstrations: ", m.demonstrations.rows(), " (",
                  m.demonstration_labels.sum(), " task-compatible), ", m.feature_names.size(), " features\n");
  absl::StrAppend(&out, "- k-NN filter k = ", m.knn_k, ", KDE k = ", m.kde_k, "\n");
  // How many kernels sit at the smallest bandwidth (the floor, models/metric/kde_ranker.h): a
  // KDE with most of them there resolves those features to the floor's width.
  std::vector<double> active;
  for (Eigen::Index d = 0; d < m.kde_bandwidths.size(); ++d) {
    if (m.kde_bandwidths[d] > 0.0) active.push_back(m.kde_bandwidths[d]);
  }
  if (!active.empty()) {
    std::sort(active.begin(), active.end());
    const double smallest = active.front();
    const auto at_min =
        std::count_if(active.begin(), active.end(), [&](double h) { return h <= smallest * (1 + 1e-12); });
    absl::StrAppend(&out, absl::StrFormat("- KDE bandwidths (embedded units) over %d active dimensions: smallest %.4g "
                                          "(%d of them), median %.4g, largest %.4g\n",
                                          static_cast<int>(active.size()), active.front(), static_cast<int>(at_min),
                                          active[active.size() / 2], active.back()));
  }
  // Whether the final LMNN descent finished (models/metric/lmnn.h): a fit that stops at the step
  // budget, or with a subsample, learns a metric further from E's minimum than its CV folds may.
  if (!rep.lmnn.loss_history.empty()) {
    absl::StrAppend(&out, absl::StrFormat("- LMNN final fit: %d steps, %s; loss %.6g -> %.6g%s\n", rep.lmnn.iterations,
                                          rep.lmnn.converged ? "converged" : "not converged (step budget spent)",
                                          rep.lmnn.loss_history.front(), rep.lmnn.loss_history.back(),
                                          rep.lmnn.subsampled ? " (estimates on impostor subsamples)" : ""));
  }
  absl::StrAppend(&out, "- training options:");
  for (const auto& [k, v] : m.training_options) absl::StrAppend(&out, " ", k, "=", v);
  absl::StrAppend(&out, "\n\n## Object-grouped model selection (our addition, trainer step 5)\n\n");
  if (rep.knn_selection_folds_used > 0) {
    absl::StrAppend(&out, "LMNN shrinkage toward Euclidean, m_lambda = (1 - lambda) c m + lambda 1 (lambda = 1: "
                          "Euclidean), by pooled out-of-fold ", m.knn_k, "-NN accuracy over ", rep.knn_selection_folds_used,
                    " folds that hold whole objects out:\n\n| lambda | grouped-CV accuracy | |\n|---|---|---|\n");
    for (std::size_t c = 0; c < rep.shrinkage_grid.size(); ++c) {
      absl::StrAppend(&out, absl::StrFormat("| %g | %.3f | %s |\n", rep.shrinkage_grid[c], rep.shrinkage_cv_accuracy[c],
                                            rep.shrinkage_grid[c] == rep.lmnn_shrinkage ? "chosen" : ""));
    }
    absl::StrAppend(&out, "\n");
    if (!rep.vote_threshold_cv_satisfied.empty()) {
      absl::StrAppend(&out, "k-NN vote threshold (accept with >= t of ", m.knn_k,
                      " positive neighbours), at that lambda: each held-out object's accepted rows ranked by the "
                      "fold's KDE, top-1 satisfied when task-compatible (no accepted row: not). The majority stays "
                      "unless a lower t satisfies more objects (higher t: reported, not a candidate).\n\n| t | objects answered | top-1 satisfied | |\n"
                      "|---|---|---|---|\n");
      for (std::size_t t = 0; t < rep.vote_threshold_cv_satisfied.size(); ++t) {
        const int threshold = static_cast<int>(t) + 1;
        absl::StrAppend(&out, absl::StrFormat("| %d | %.3f | %.3f | %s |\n", threshold, rep.vote_threshold_cv_answered[t],
                                              rep.vote_threshold_cv_satisfied[t],
                                              threshold == m.knn_min_positive ? "chosen" : ""));
      }
      absl::StrAppend(&out, "\n");
    }
  } else {
    absl::StrAppend(&out, absl::StrFormat("No grouped selection of the LMNN shrinkage (no groups); lambda = %g.\n\n",
                                          rep.lmnn_shrinkage));
  }
  if (rep.gp_selection_folds_used > 0) {
    absl::StrAppend(&out, "GP inputs (t-test count x PCA components, 003 §V.B, §V.C) by pooled out-of-fold AUC over ",
                    rep.gp_selection_folds_used, " object-grouped folds:\n\n| metrics | components | grouped-CV AUC | |\n|---|---|---|---|\n");
    for (std::size_t v = 0; v < rep.gp_variants.size(); ++v) {
      absl::StrAppend(&out, absl::StrFormat("| %d | %d | %s | %s |\n", rep.gp_variants[v].num_selected_metrics,
                                            rep.gp_variants[v].num_components,
                                            std::isfinite(rep.gp_variant_cv_auc[v]) ? absl::StrFormat("%.3f", rep.gp_variant_cv_auc[v])
                                                                                    : std::string("(fit failed)"),
                                            static_cast<int>(v) == rep.gp_variant_chosen ? "chosen" : ""));
    }
    absl::StrAppend(&out, "\n");
  } else if (m.has_gp()) {
    absl::StrAppend(&out, "No grouped selection of the GP inputs.\n\n");
  }
  absl::StrAppend(&out, "## Task filter (paper 002 §3.2)\n\n");
  if (!rep.knn.lmnn_accuracy.empty()) {
    absl::StrAppend(&out, absl::StrFormat("%d random %.0f/%.0f splits by row (grasps of one object on both sides; unshrunk "
                                          "LMNN), k = %d:\n\n| metric | accuracy (mean +- sd) |\n"
                                          "|---|---|\n| LMNN k-NN | %.3f +- %.3f |\n| Euclidean k-NN | %.3f +- %.3f |\n\n",
                                          static_cast<int>(rep.knn.lmnn_accuracy.size()), 70.0, 30.0, m.knn_k,
                                          rep.knn.lmnn_mean, rep.knn.lmnn_sd, rep.knn.euclidean_mean,
                                          rep.knn.euclidean_sd));
    absl::StrAppend(&out, "LMNN k-NN confusion matrix, pooled over the test parts:\n\n",
                    ConfusionTable(rep.knn.lmnn_confusion), "\n");
  } else {
    absl::StrAppend(&out, "(no evaluation splits)\n\n");
  }
  // Features by final LMNN weight.
  std::vector<int> order(m.feature_names.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return m.metric_diagonal[a] > m.metric_diagonal[b]; });
  absl::StrAppend(&out, "## Feature relevance (final LMNN diagonal after shrinkage; splits: unshrunk, Fig. 7)\n\n| feature | weight | mean over splits | sd |\n|---|---|---|---|\n");
  const bool have_splits = rep.knn.weight_mean.size() == m.metric_diagonal.size();
  for (int i = 0; i < std::min<int>(top_features, static_cast<int>(order.size())); ++i) {
    const int d = order[i];
    absl::StrAppend(&out, absl::StrFormat("| %s | %.4g | %s | %s |\n", m.feature_names[d], m.metric_diagonal[d],
                                          have_splits ? absl::StrFormat("%.4g", rep.knn.weight_mean[d]) : "-",
                                          have_splits ? absl::StrFormat("%.4g", rep.knn.weight_sd[d]) : "-"));
  }
  absl::StrAppend(&out, "\n", (m.metric_diagonal.array() > 0.0).count(), " of ", m.metric_diagonal.size(),
                  " features active.\n\n## Success classifier (paper 003)\n\n");
  if (!m.has_gp()) return out + "No GP (no metrics / success labels in the training data).\n";
  absl::StrAppend(&out, "| metric | t | df | p | selected |\n|---|---|---|---|---|\n");
  for (std::size_t j = 0; j < rep.metric_tests.size() && j < m.metric_names.size(); ++j) {
    const bool sel = std::find(m.selected_metrics.begin(), m.selected_metrics.end(), static_cast<int>(j)) !=
                     m.selected_metrics.end();
    absl::StrAppend(&out, absl::StrFormat("| %s | %.3f | %.1f | %.3g | %s |\n", m.metric_names[j], rep.metric_tests[j].t,
                                          rep.metric_tests[j].df, rep.metric_tests[j].p_value, sel ? "yes" : ""));
  }
  absl::StrAppend(&out, "\nPCA on the standardized selected metrics, ", m.pca_components.cols(),
                  " components kept; explained variance ratios:");
  for (Eigen::Index i = 0; i < rep.pca_explained_variance_ratio.size(); ++i) {
    absl::StrAppend(&out, absl::StrFormat(" %.3f", rep.pca_explained_variance_ratio[i]));
  }
  absl::StrAppend(&out, "\n\nGP: ", m.gp_inputs.rows(), " training points, ARD length scales");
  for (Eigen::Index i = 0; i < m.gp_length_scales.size(); ++i) {
    absl::StrAppend(&out, absl::StrFormat(" %.4g", m.gp_length_scales[i]));
  }
  absl::StrAppend(&out, absl::StrFormat(", sigma_f %.4g, log q(y|X) %.4g\n\n", m.gp_signal_sd, rep.gp_log_marginal));
  if (!rep.gp_auc.empty()) {
    absl::StrAppend(&out, absl::StrFormat("AUC over %d random 80/20 splits by row (the GP inputs were chosen on all rows): %.3f +- %.3f\n\nConfusion matrix (P >= 0.5), pooled:\n\n",
                                          static_cast<int>(rep.gp_auc.size()), rep.gp_auc_mean, rep.gp_auc_sd),
                    ConfusionTable(rep.gp_confusion));
  }
  absl::StrAppend(&out, "\n## Within-object success ranker (our addition, trainer step 5d)\n\n");
  if (!m.has_ranker()) return out + "No ranker (needs the objects of the metric rows: --group).\n";
  const auto within_gp = m.training_metrics.find("grouped_cv_gp_auc_within_object");
  absl::StrAppend(&out, absl::StrFormat(
                            "Pairwise logistic ranking on %lld (held, dropped) pairs of grasps of the same object, over "
                            "%d objects (models/stats/pairwise_ranker.h). Out-of-fold AUC within objects on the "
                            "grouped-CV folds: ranker %s, chosen GP %s.\n\n",
                            rep.ranker.pairs, rep.ranker.groups_used,
                            std::isfinite(rep.ranker_cv_within_auc) ? absl::StrFormat("%.3f", rep.ranker_cv_within_auc)
                                                                    : std::string("-"),
                            within_gp != m.training_metrics.end() ? absl::StrFormat("%.3f", within_gp->second)
                                                                  : std::string("-")));
  if (!rep.ranker_candidates.empty()) {
    absl::StrAppend(&out, absl::StrFormat("Form and L2 chosen by the out-of-fold AUC within objects (grouped CV over %lld "
                                          "ranker rows):\n\n| form | L2 | AUC within objects |\n|---|---|---|\n",
                                          rep.ranker_rows));
    for (std::size_t c = 0; c < rep.ranker_candidates.size(); ++c) {
      const double auc = rep.ranker_candidate_cv_within_auc[c];
      absl::StrAppend(&out, absl::StrFormat("| %s | %g | %s%s |\n", RankerFormName(rep.ranker_candidates[c].form),
                                            rep.ranker_candidates[c].l2,
                                            std::isfinite(auc) ? absl::StrFormat("%.3f", auc) : std::string("-"),
                                            static_cast<int>(c) == rep.ranker_chosen ? " **(chosen)**" : ""));
    }
    absl::StrAppend(&out, "\n");
  }
  absl::StrAppend(&out, "| metric | weight (per within-object sd) |\n|---|---|\n");
  // Term names: the metric (linear), then for the quadratic form its square and the products.
  std::vector<std::string> terms = m.metric_names;
  if (m.rank_quadratic) {
    for (const std::string& a : m.metric_names) terms.push_back(a + "^2");
    for (std::size_t i = 0; i < m.metric_names.size(); ++i) {
      for (std::size_t j = i + 1; j < m.metric_names.size(); ++j) terms.push_back(m.metric_names[i] + " x " + m.metric_names[j]);
    }
    absl::StrAppend(&out, absl::StrFormat("| (quadratic form: z clipped to +-%g; weights on the terms below) | |\n", m.rank_clip));
  }
  for (Eigen::Index j = 0; j < m.rank_weights.size() && j < static_cast<Eigen::Index>(terms.size()); ++j) {
    absl::StrAppend(&out, absl::StrFormat("| %s | %.3f |\n", terms[static_cast<std::size_t>(j)], m.rank_weights[j]));
  }
  absl::StrAppend(&out, absl::StrFormat("\n### Weight of the KDE rank in COMBINED_RANK (trainer step 5e): %.2f\n\n",
                                        m.rank_kde_weight));
  if (rep.rank_weight_objects == 0) {
    return out + "Not chosen (needs the feature rows' metrics and the vote threshold's CV): 0.5, the plain Borda count.\n";
  }
  absl::StrAppend(&out, absl::StrFormat("Top-1 row of %d held-out objects (grouped CV, out-of-fold filter, KDE and ranker) "
                                        "under w * KDE rank + (1 - w) * ranker rank:\n\n"
                                        "| w | task-compatible and held | task-compatible | held |\n|---|---|---|---|\n",
                                        rep.rank_weight_objects));
  for (std::size_t c = 0; c < rep.rank_weight_cv_held_satisfied.size() && c < rep.rank_weight_grid.size(); ++c) {
    absl::StrAppend(&out, absl::StrFormat("| %.2f | %.3f | %.3f | %.3f |\n", rep.rank_weight_grid[c],
                                          rep.rank_weight_cv_held_satisfied[c], rep.rank_weight_cv_satisfied[c],
                                          rep.rank_weight_cv_held[c]));
  }
  absl::StrAppend(&out, absl::StrFormat("\nBest by count: %.2f; against 0.5 it wins %d objects and loses %d (one-sided sign "
                                        "test p = %.3g, the weight changes below %g).\n",
                                        rep.rank_weight_best, rep.rank_weight_wins, rep.rank_weight_losses,
                                        rep.rank_weight_sign_test_p, rep.rank_weight_max_p));
  return out;
}

}  // namespace graspd::models
