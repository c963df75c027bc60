#include "models/task/task_predictor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"

#include "models/stats/pairwise_ranker.h"
#include "models/task/trainer.h"
#include "tests/models/gp_test_util.h"
#include "tests/models/task_data.h"

namespace graspd::models {
namespace {

using testing::BruteLogisticGaussian;
using testing::FastTrainOptions;
using testing::MakeTaskTrainingSet;

const TrainResult& Trained() {
  static const TrainResult* result = [] {
    auto r = Train(MakeTaskTrainingSet(160, 11), FastTrainOptions());
    EXPECT_TRUE(r.ok()) << r.status();
    return new TrainResult(*std::move(r));
  }();
  return *result;
}

// Brute-force Eq. 2 distances from standardized query z to every demonstration.
std::vector<std::pair<double, int>> SortedDistances(const TrainedTaskModel& m, const Eigen::RowVectorXd& z,
                                                    bool positives_only) {
  std::vector<std::pair<double, int>> d;
  for (int i = 0; i < m.demonstrations.rows(); ++i) {
    if (positives_only && m.demonstration_labels[i] != 1) continue;
    const Eigen::RowVectorXd diff = z - m.demonstrations.row(i);
    d.push_back({(diff.array().square() * m.metric_diagonal.transpose().array()).sum(), i});
  }
  std::sort(d.begin(), d.end());
  return d;
}

TEST(TaskPredictorTest, EveryStageMatchesDirectEvaluation) {
  const TrainedTaskModel& m = Trained().model;
  auto predictor = TaskPredictor::Create(m);
  ASSERT_TRUE(predictor.ok()) << predictor.status();
  const TrainingSet queries = MakeTaskTrainingSet(25, 99);
  auto batch = predictor->Predict(queries.features, queries.metrics);
  ASSERT_TRUE(batch.ok()) << batch.status();
  ASSERT_TRUE(batch->has_gp);

  // GP pieces: K (training), (K + W^-1)^-1 by a dense inverse — independent of Alg. 3.2's L.
  const int g = static_cast<int>(m.gp_inputs.rows());
  auto kern = [&](const Eigen::RowVectorXd& a, const Eigen::RowVectorXd& b) {
    const Eigen::ArrayXd r = (a - b).transpose().array() / m.gp_length_scales.array();
    return m.gp_signal_sd * m.gp_signal_sd * std::exp(-0.5 * r.square().sum());
  };
  Eigen::MatrixXd KW(g, g);
  for (int i = 0; i < g; ++i) {
    for (int j = 0; j < g; ++j) KW(i, j) = kern(m.gp_inputs.row(i), m.gp_inputs.row(j));
    KW(i, i) += 1.0 / (m.gp_sqrt_w[i] * m.gp_sqrt_w[i]);
  }
  const Eigen::MatrixXd KW_inv = KW.inverse();

  for (int q = 0; q < queries.features.rows(); ++q) {
    // Standardize by hand: (x - mean) / sd except histogram columns.
    Eigen::RowVectorXd z = queries.features.row(q);
    for (int d = 0; d < z.size(); ++d) {
      if (!m.histogram_mask[d]) z[d] = (z[d] - m.feature_mean[d]) / m.feature_sd[d];
    }
    // k-NN vote.
    const auto all = SortedDistances(m, z, false);
    int pos = 0;
    for (int j = 0; j < m.knn_k; ++j) pos += m.demonstration_labels[all[j].second];
    EXPECT_DOUBLE_EQ(batch->knn_vote[q], static_cast<double>(pos) / m.knn_k) << q;
    EXPECT_EQ(batch->knn_label[q], 2 * pos > m.knn_k ? 1 : 0) << q;
    // Eq. 1 directly: (1/k) sum_j prod_d N(e*_d; e_jd, h_d^2) over the active dimensions.
    const auto near = SortedDistances(m, z, true);
    double density = 0.0;
    for (int j = 0; j < m.kde_k; ++j) {
      double prod = 1.0;
      for (int d = 0; d < z.size(); ++d) {
        if (m.metric_diagonal[d] <= 0.0) continue;
        const double s = std::sqrt(m.metric_diagonal[d]);
        const double h = m.kde_bandwidths[d];
        const double u = (s * z[d] - s * m.demonstrations(near[j].second, d)) / h;
        prod *= std::exp(-0.5 * u * u) / (std::sqrt(2.0 * M_PI) * h);
      }
      density += prod / m.kde_k;
    }
    EXPECT_NEAR(batch->kde_log_likelihood[q], std::log(density), 1e-8) << q;
    // GP: t-test selection -> PCA -> f* = k*^T grad, V* = k** - k*^T (K + W^-1)^-1 k*.
    Eigen::RowVectorXd sel(m.selected_metrics.size());
    for (std::size_t j = 0; j < m.selected_metrics.size(); ++j) {
      sel[j] = (queries.metrics(q, m.selected_metrics[j]) - m.pca_mean[j]) / m.pca_scale[j];
    }
    const Eigen::RowVectorXd u = sel * m.pca_components;
    Eigen::VectorXd ks(g);
    for (int i = 0; i < g; ++i) ks[i] = kern(u, m.gp_inputs.row(i));
    const double mean = ks.dot(m.gp_grad_log_lik);
    const double var = m.gp_signal_sd * m.gp_signal_sd - ks.dot(KW_inv * ks);
    EXPECT_NEAR(batch->latent_mean[q], mean, 1e-8) << q;
    EXPECT_NEAR(batch->latent_variance[q], std::max(var, 0.0), 1e-7) << q;
    EXPECT_NEAR(batch->p_success[q], BruteLogisticGaussian(mean, std::max(var, 0.0)), 1e-7) << q;
  }
}

// knn_min_positive = t accepts exactly the rows with >= t positive neighbours (brute-force
// counts); t = (k + 1) / 2 is the majority rule for odd k, and a lower t accepts a superset.
TEST(TaskPredictorTest, VoteThresholdAcceptsRowsWithAtLeastThatManyPositiveNeighbours) {
  const TrainedTaskModel& base = Trained().model;
  ASSERT_EQ(base.knn_k, 5);
  ASSERT_EQ(base.knn_min_positive, 0);  // no groups: the majority rule
  const TrainingSet queries = MakeTaskTrainingSet(60, 123);
  auto majority = TaskPredictor::Create(base);
  ASSERT_TRUE(majority.ok());
  auto reference = majority->Predict(queries.features, queries.metrics);
  ASSERT_TRUE(reference.ok());
  std::vector<int> counts(static_cast<std::size_t>(queries.features.rows()));
  for (int q = 0; q < queries.features.rows(); ++q) {
    Eigen::RowVectorXd z = queries.features.row(q);
    for (int d = 0; d < z.size(); ++d) {
      if (!base.histogram_mask[d]) z[d] = (z[d] - base.feature_mean[d]) / base.feature_sd[d];
    }
    const auto all = SortedDistances(base, z, false);
    for (int j = 0; j < base.knn_k; ++j) counts[static_cast<std::size_t>(q)] += base.demonstration_labels[all[j].second];
  }
  int previous_accepted = -1;
  std::set<int> distinct;
  for (int t = 5; t >= 1; --t) {
    TrainedTaskModel m = base;
    m.knn_min_positive = t;
    auto predictor = TaskPredictor::Create(m);
    ASSERT_TRUE(predictor.ok()) << predictor.status();
    auto batch = predictor->Predict(queries.features, queries.metrics);
    ASSERT_TRUE(batch.ok());
    EXPECT_EQ(batch->knn_vote, reference->knn_vote);  // the vote itself does not change
    EXPECT_EQ(batch->kde_log_likelihood, reference->kde_log_likelihood);
    for (int q = 0; q < queries.features.rows(); ++q) {
      EXPECT_EQ(batch->knn_label[q], counts[static_cast<std::size_t>(q)] >= t ? 1 : 0) << "t " << t << " row " << q;
    }
    if (t == 3) EXPECT_EQ(batch->knn_label, reference->knn_label);
    const int accepted = batch->knn_label.sum();
    EXPECT_GE(accepted, previous_accepted) << "t " << t;
    previous_accepted = accepted;
    distinct.insert(accepted);
  }
  EXPECT_GE(distinct.size(), 3u);  // the queries span several vote counts
}

TEST(TaskPredictorTest, BatchEqualsRowByRowAndFilterOnlyScoresAccepted) {
  auto predictor = TaskPredictor::Create(Trained().model);
  ASSERT_TRUE(predictor.ok());
  const TrainingSet queries = MakeTaskTrainingSet(30, 5);
  auto batch = predictor->Predict(queries.features, queries.metrics);
  ASSERT_TRUE(batch.ok());
  for (int q = 0; q < 30; ++q) {
    auto one = predictor->Predict(queries.features.row(q), queries.metrics.row(q));
    ASSERT_TRUE(one.ok());
    EXPECT_EQ(one->knn_label[0], batch->knn_label[q]);
    EXPECT_NEAR(one->kde_log_likelihood[0], batch->kde_log_likelihood[q], 1e-10);
    EXPECT_NEAR(one->p_success[0], batch->p_success[q], 1e-12);
  }
  PredictOptions filter_first;
  filter_first.score_rejected = false;
  auto filtered = predictor->Predict(queries.features, queries.metrics, filter_first);
  ASSERT_TRUE(filtered.ok());
  int accepted = 0;
  for (int q = 0; q < 30; ++q) {
    if (batch->knn_label[q] == 1) {
      ++accepted;
      EXPECT_NEAR(filtered->p_success[q], batch->p_success[q], 1e-12);
    } else {
      EXPECT_TRUE(std::isnan(filtered->p_success[q]));
      EXPECT_TRUE(std::isnan(filtered->latent_variance[q]));
    }
  }
  EXPECT_GT(accepted, 0);
  EXPECT_LT(accepted, 30);
  // max_scored: only the 4 best-ranked rows (KDE) get a GP score, with unchanged values.
  PredictOptions top4;
  top4.max_scored = 4;
  auto top = predictor->Predict(queries.features, queries.metrics, top4);
  ASSERT_TRUE(top.ok());
  std::vector<int> order(30);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return batch->kde_log_likelihood[a] > batch->kde_log_likelihood[b]; });
  for (int rank = 0; rank < 30; ++rank) {
    const int q = order[rank];
    if (rank < 4) {
      EXPECT_NEAR(top->p_success[q], batch->p_success[q], 1e-12) << rank;
    } else {
      EXPECT_TRUE(std::isnan(top->p_success[q])) << rank;
    }
  }
  // No metrics: the GP stage is skipped, the rest is unchanged.
  auto no_metrics = predictor->Predict(queries.features, Eigen::MatrixXd());
  ASSERT_TRUE(no_metrics.ok());
  EXPECT_FALSE(no_metrics->has_gp);
  EXPECT_EQ(no_metrics->knn_vote, batch->knn_vote);
}

// GpRows names exactly the rows the GP scores; metrics outside them are never read, so a caller
// may leave them uncomputed (NaN), while a non-finite metric inside them is still an error.
TEST(TaskPredictorTest, GpRowsAreTheScoredRowsAndOnlyTheyAreRead) {
  auto predictor = TaskPredictor::Create(Trained().model);
  ASSERT_TRUE(predictor.ok());
  const TrainingSet queries = MakeTaskTrainingSet(30, 5);
  for (const auto& [score_rejected, max_scored] : std::vector<std::pair<bool, int>>{{false, 0}, {true, 0}, {false, 3}}) {
    PredictOptions options;
    options.score_rejected = score_rejected;
    options.max_scored = max_scored;
    auto filtered = predictor->Predict(queries.features, Eigen::MatrixXd(), options);
    ASSERT_TRUE(filtered.ok());
    const std::vector<int> rows = predictor->GpRows(*filtered, options);
    auto full = predictor->Predict(queries.features, queries.metrics, options);
    ASSERT_TRUE(full.ok());
    std::vector<int> scored;
    for (int q = 0; q < 30; ++q) {
      if (!std::isnan(full->p_success[q])) scored.push_back(q);
    }
    EXPECT_EQ(rows, scored) << score_rejected << " " << max_scored;
    EXPECT_FALSE(rows.empty());
    // Metrics only for `rows`: the same answer.
    Eigen::MatrixXd sparse = Eigen::MatrixXd::Constant(30, queries.metrics.cols(), std::nan(""));
    for (int r : rows) sparse.row(r) = queries.metrics.row(r);
    auto lazy = predictor->Predict(queries.features, sparse, options);
    ASSERT_TRUE(lazy.ok()) << lazy.status();
    for (int q = 0; q < 30; ++q) {
      if (std::isnan(full->p_success[q])) {
        EXPECT_TRUE(std::isnan(lazy->p_success[q]));
      } else {
        EXPECT_EQ(lazy->p_success[q], full->p_success[q]) << q;
        EXPECT_EQ(lazy->latent_variance[q], full->latent_variance[q]) << q;
      }
    }
    // A NaN inside the scored rows is still reported with its row and column.
    sparse(rows.back(), 1) = std::nan("");
    auto bad = predictor->Predict(queries.features, sparse, options);
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.status().message().find(absl::StrCat("metrics row ", rows.back(), " column 1")), std::string::npos)
        << bad.status();
  }
}

TEST(TaskPredictorTest, RejectsBadQueries) {
  auto predictor = TaskPredictor::Create(Trained().model);
  ASSERT_TRUE(predictor.ok());
  TrainingSet q = MakeTaskTrainingSet(4, 3);
  auto wrong_cols = predictor->Predict(q.features.leftCols(15), q.metrics);
  EXPECT_EQ(wrong_cols.status().code(), absl::StatusCode::kInvalidArgument);
  q.features(2, 5) = std::nan("");
  auto nan = predictor->Predict(q.features, q.metrics);
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.status().message().find("row 2 column 5 (f5)"), std::string::npos) << nan.status();
  // Infinities too (the clip to 3 sd would otherwise hide them), and in a feature the metric
  // switched off (not embedded, checked apart).
  for (double bad : {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()}) {
    TrainingSet inf = q;
    inf.features(2, 5) = 1.0;
    inf.features(3, 7) = bad;
    auto r = predictor->Predict(inf.features, inf.metrics);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("row 3 column 7 (f7)"), std::string::npos) << r.status();
  }
  {
    TrainedTaskModel off = Trained().model;
    off.metric_diagonal[4] = 0.0;
    auto off_predictor = TaskPredictor::Create(off);
    ASSERT_TRUE(off_predictor.ok()) << off_predictor.status();
    TrainingSet inactive = q;
    inactive.features(2, 5) = 1.0;
    ASSERT_TRUE(off_predictor->Predict(inactive.features, inactive.metrics).ok());
    inactive.features(1, 4) = std::nan("");
    auto r = off_predictor->Predict(inactive.features, inactive.metrics);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("row 1 column 4 (f4)"), std::string::npos) << r.status();
  }
  auto rows = predictor->Predict(q.features.topRows(3), q.metrics);
  EXPECT_FALSE(rows.ok());
  // Queries are clipped to 3 sd, but a metric weight can still lift them beyond the float range
  // of the search's first pass: a model whose column 12 is 0 in every demonstration (an FPFH word
  // never seen) and weighs it 1e40 passes Create; a query with that feature set is rejected.
  TrainedTaskModel model = Trained().model;
  const int hist = 12;
  model.metric_diagonal[hist] = 1e40;
  model.kde_bandwidths[hist] = 1.0;
  model.demonstrations.col(hist).setZero();
  auto with_hist = TaskPredictor::Create(model);
  ASSERT_TRUE(with_hist.ok()) << with_hist.status();
  q.features(2, 5) = 0.0;
  q.features.col(hist).setZero();
  ASSERT_TRUE(with_hist->Predict(q.features, q.metrics).ok());
  q.features(1, hist) = 0.5;
  auto huge = with_hist->Predict(q.features, q.metrics);
  ASSERT_FALSE(huge.ok());
  EXPECT_EQ(huge.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(huge.status().message().find(absl::StrCat("row 1 column ", hist, " (hist", hist - 10, ") is 0.5")),
            std::string::npos)
      << huge.status();
}

TEST(TaskPredictorTest, CreateRejectsInconsistentModels) {
  const TrainedTaskModel& good = Trained().model;
  ASSERT_TRUE(TaskPredictor::Create(good).ok());
  auto expect_rejected = [](const TrainedTaskModel& m, const std::string& fragment) {
    auto p = TaskPredictor::Create(m);
    ASSERT_FALSE(p.ok()) << "expected rejection: " << fragment;
    EXPECT_NE(p.status().message().find(fragment), std::string::npos) << p.status();
  };
  TrainedTaskModel m = good;
  m.format_version = 99;
  expect_rejected(m, "format version");
  m = good;
  m.feature_sd.conservativeResize(m.feature_sd.size() - 1);
  expect_rejected(m, "feature_sd");
  m = good;
  m.demonstration_labels.setOnes();
  expect_rejected(m, "negative");
  m = good;
  m.fpfh_codebook = Eigen::MatrixXd::Zero(30, 32);
  expect_rejected(m, "fpfh_codebook");
  m = good;
  m.gp_length_scales *= 1.5;  // posterior no longer a mode of the kernel
  expect_rejected(m, "Laplace mode");
  m = good;
  m.gp_labels[0] = -m.gp_labels[0];
  expect_rejected(m, "Laplace mode");
  m = good;
  m.selected_metrics[0] = 17;
  expect_rejected(m, "selected metric");
  m = good;
  m.gp_cholesky(3, 3) *= 1.1;
  expect_rejected(m, "Cholesky");
  m = good;
  m.knn_min_positive = 6;
  expect_rejected(m, "knn_min_positive 6 must be in [0, knn_k = 5]");
  m.knn_min_positive = -1;
  expect_rejected(m, "knn_min_positive -1");
  // The success ranker: indexed like metric_names, positive scales, and only with the GP.
  const Eigen::Index M = static_cast<Eigen::Index>(good.metric_names.size());
  TrainedTaskModel ranked = good;
  ranked.rank_mean = Eigen::VectorXd::Zero(M);
  ranked.rank_scale = Eigen::VectorXd::Ones(M);
  ranked.rank_weights = Eigen::VectorXd::LinSpaced(M, -1.0, 1.0);
  ASSERT_TRUE(TaskPredictor::Create(ranked).ok());
  m = ranked;
  m.rank_weights.conservativeResize(M - 1);
  expect_rejected(m, absl::StrCat("rank_weights has ", M - 1, " entries, expected ", M));
  m = ranked;
  m.rank_scale[2] = 0.0;
  expect_rejected(m, "rank_scale[2] = 0 (need finite and > 0)");
  m = ranked;
  m.rank_weights[1] = std::nan("");
  expect_rejected(m, "ranker has non-finite entries");
  m = ranked;
  m.gp_inputs.resize(0, 0);
  expect_rejected(m, "needs the GP's metrics");
  for (double w : {-0.1, 1.5, std::nan("")}) {
    m = ranked;
    m.rank_kde_weight = w;
    expect_rejected(m, absl::StrCat("rank_kde_weight = ", w, " (need a weight in [0, 1])"));
  }
  m = ranked;
  m.rank_kde_weight = 0.0;
  EXPECT_TRUE(TaskPredictor::Create(m).ok());
  // The quadratic form: M (M + 3) / 2 weights and a clip > 0.
  m = ranked;
  m.rank_quadratic = true;
  m.rank_clip = 6.0;
  expect_rejected(m, absl::StrCat("rank_weights has ", M, " entries, expected ", QuadraticColumns(static_cast<int>(M))));
  m.rank_weights = Eigen::VectorXd::Ones(QuadraticColumns(static_cast<int>(M)));
  EXPECT_TRUE(TaskPredictor::Create(m).ok());
  m.rank_clip = 0.0;
  expect_rejected(m, "rank_clip = 0 (a quadratic ranker needs a finite clip > 0)");
}

// The quadratic form: success_rank = weights . e(clip(z)) with e = [z, z^2, z_i z_j (i < j)].
TEST(TaskPredictorTest, QuadraticSuccessRankScoresTheClippedExpansion) {
  TrainedTaskModel m = Trained().model;
  const Eigen::Index M = static_cast<Eigen::Index>(m.metric_names.size());
  m.rank_mean = Eigen::VectorXd::LinSpaced(M, 0.0, 1.0);
  m.rank_scale = Eigen::VectorXd::LinSpaced(M, 0.2, 0.5);
  m.rank_quadratic = true;
  m.rank_clip = 1.0;
  m.rank_weights = Eigen::VectorXd::LinSpaced(QuadraticColumns(static_cast<int>(M)), -1.0, 1.0);
  auto predictor = TaskPredictor::Create(m);
  ASSERT_TRUE(predictor.ok()) << predictor.status();
  const TrainingSet q = MakeTaskTrainingSet(30, 93);
  auto batch = predictor->Predict(q.features, q.metrics);
  ASSERT_TRUE(batch.ok()) << batch.status();
  int scored = 0, clipped = 0;
  for (int i = 0; i < 30; ++i) {
    if (std::isnan(batch->success_rank[i])) continue;
    std::vector<double> z(static_cast<std::size_t>(M));
    for (Eigen::Index j = 0; j < M; ++j) {
      const double raw = (q.metrics(i, j) - m.rank_mean[j]) / m.rank_scale[j];
      clipped += std::abs(raw) > 1.0;
      z[static_cast<std::size_t>(j)] = std::clamp(raw, -1.0, 1.0);
    }
    double r = 0.0;
    Eigen::Index k = 0;
    for (Eigen::Index j = 0; j < M; ++j) r += m.rank_weights[k++] * z[j];
    for (Eigen::Index j = 0; j < M; ++j) r += m.rank_weights[k++] * z[j] * z[j];
    for (Eigen::Index a = 0; a < M; ++a) {
      for (Eigen::Index b = a + 1; b < M; ++b) r += m.rank_weights[k++] * z[a] * z[b];
    }
    EXPECT_NEAR(batch->success_rank[i], r, 1e-12) << i;
    ++scored;
  }
  EXPECT_GT(scored, 0);
  EXPECT_GT(clipped, 0);  // the clip is exercised
}

// success_rank = weights . ((q - mean) / scale) on exactly the rows the GP scores (NaN elsewhere).
TEST(TaskPredictorTest, SuccessRankIsTheLinearScoreOnTheGpRows) {
  TrainedTaskModel m = Trained().model;
  const Eigen::Index M = static_cast<Eigen::Index>(m.metric_names.size());
  m.rank_mean = Eigen::VectorXd::LinSpaced(M, 0.0, 1.0);
  m.rank_scale = Eigen::VectorXd::LinSpaced(M, 1.0, 3.0);
  m.rank_weights = Eigen::VectorXd::LinSpaced(M, -2.0, 2.0);
  auto predictor = TaskPredictor::Create(m);
  ASSERT_TRUE(predictor.ok()) << predictor.status();
  const TrainingSet q = MakeTaskTrainingSet(30, 91);
  PredictOptions filter_first;
  filter_first.score_rejected = false;
  auto batch = predictor->Predict(q.features, q.metrics, filter_first);
  ASSERT_TRUE(batch.ok()) << batch.status();
  int scored = 0;
  for (int i = 0; i < 30; ++i) {
    if (batch->knn_label[i] != 1) {
      EXPECT_TRUE(std::isnan(batch->success_rank[i])) << i;
      continue;
    }
    double r = 0.0;
    for (Eigen::Index j = 0; j < M; ++j) r += m.rank_weights[j] * (q.metrics(i, j) - m.rank_mean[j]) / m.rank_scale[j];
    EXPECT_NEAR(batch->success_rank[i], r, 1e-12) << i;
    ++scored;
  }
  EXPECT_GT(scored, 0);
  // A model without a ranker gives NaN everywhere.
  auto plain = TaskPredictor::Create(Trained().model);
  ASSERT_TRUE(plain.ok());
  auto none = plain->Predict(q.features, q.metrics);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->success_rank.array().isNaN().all());
}

}  // namespace
}  // namespace graspd::models
