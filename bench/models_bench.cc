// Google Benchmark programs for models/ (issue 3): GP fit with hyperparameter search on
// 1,000 x 12, LMNN fit on 500 x 104, and batched prediction (k-NN filter + KDE rank + GP score)
// of 1,000 candidates against a model with 2,000 demonstrations.
// Run: build-<dir>/bin/models_bench --benchmark_format=json --benchmark_out=bench/results/models_bench.json
// All data is synthetic and seeded.

#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "models/gp/gp_classifier.h"
#include "models/linalg/packed_distances.h"
#include "models/metric/kde_ranker.h"
#include "models/metric/knn_classifier.h"
#include "models/metric/lmnn.h"
#include "models/metric/standardizer.h"
#include "models/task/task_predictor.h"
#include "models/task/trainer.h"

namespace graspd::models {
namespace {

// Task-feature rows (n x D): `informative` columns shift with the class (0/1), the rest noise.
void TaskFeatures(int n, int D, int informative, std::uint64_t seed, Eigen::MatrixXd* X, Eigen::VectorXi* y) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  X->resize(n, D);
  y->resize(n);
  for (int i = 0; i < n; ++i) {
    (*y)[i] = i % 2;
    for (int d = 0; d < D; ++d) (*X)(i, d) = normal(rng);
    for (int d = 0; d < informative; ++d) (*X)(i, d * (D / informative)) += (*y)[i] ? 0.6 : -0.6;
  }
}

// Grasp-quality rows (n x D) with labels in {-1, +1} from a noisy nonlinear rule on 3 columns.
void QualityMetrics(int n, int D, std::uint64_t seed, Eigen::MatrixXd* X, Eigen::VectorXd* y) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  X->resize(n, D);
  y->resize(n);
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < D; ++d) (*X)(i, d) = normal(rng);
    const double s = (*X)(i, 0) + 0.8 * (*X)(i, 1) * (*X)(i, 1) - 0.8 + 0.5 * (*X)(i, 2) + 0.6 * normal(rng);
    (*y)[i] = s > 0.0 ? 1.0 : -1.0;
  }
}

void BM_GpFit(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0)), D = static_cast<int>(state.range(1));
  Eigen::MatrixXd X;
  Eigen::VectorXd y;
  QualityMetrics(n, D, 1, &X, &y);
  int evaluations = 0;
  for (auto _ : state) {
    auto gp = GpClassifier::Fit(X, y);  // default options: 3 L-BFGS-B starts on <= 300 points
    if (!gp.ok()) state.SkipWithError(std::string(gp.status().message()).c_str());
    evaluations = gp->optimizer_evaluations();
    benchmark::DoNotOptimize(gp->log_marginal_likelihood());
  }
  state.counters["objective_evaluations"] = evaluations;
}
BENCHMARK(BM_GpFit)->Args({1000, 12})->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_LmnnFit(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0)), D = static_cast<int>(state.range(1));
  Eigen::MatrixXd X;
  Eigen::VectorXi y;
  TaskFeatures(n, D, 10, 2, &X, &y);
  const Eigen::MatrixXd Z = Standardizer::Fit(X)->Transform(X);
  int iterations = 0;
  for (auto _ : state) {
    auto fit = FitLmnnDiagonal(Z, y);
    if (!fit.ok()) state.SkipWithError(std::string(fit.status().message()).c_str());
    iterations = fit->iterations;
    benchmark::DoNotOptimize(fit->diagonal.data());
  }
  state.counters["descent_steps"] = iterations;
}
BENCHMARK(BM_LmnnFit)->Args({500, 104})->Unit(benchmark::kMillisecond)->Iterations(3);

// One task model: 2,000 demonstrations (104 features, half positive), LMNN diagonal learned on
// a 500-row subset, KDE over the positives, GP on 3 inputs (the PCA projection size of 003)
// trained on `gp_points` rows.
struct TaskModel {
  KnnClassifier knn;
  KdeRanker kde;
  GpClassifier gp;
  Eigen::MatrixXd candidates;         // 1,000 x 104 standardized features
  Eigen::MatrixXd candidate_metrics;  // 1,000 x 3 GP inputs
};

const TaskModel& Model(int gp_points) {
  static std::vector<std::pair<int, TaskModel>> cache;
  for (const auto& [n, m] : cache) {
    if (n == gp_points) return m;
  }
  TaskModel model;
  Eigen::MatrixXd X;
  Eigen::VectorXi y;
  TaskFeatures(2000, 104, 10, 3, &X, &y);
  const Standardizer standardizer = *Standardizer::Fit(X);
  const Eigen::MatrixXd Z = standardizer.Transform(X);
  const LmnnResult lmnn = *FitLmnnDiagonal(Z.topRows(500), y.head(500));
  model.knn = *KnnClassifier::Create(Z, y, lmnn.diagonal, 5);
  std::vector<int> pos;
  for (int i = 0; i < y.size(); ++i) {
    if (y[i] == 1) pos.push_back(i);
  }
  Eigen::MatrixXd P(static_cast<int>(pos.size()), Z.cols());
  for (std::size_t i = 0; i < pos.size(); ++i) P.row(static_cast<int>(i)) = Z.row(pos[i]);
  model.kde = *KdeRanker::Fit(P, lmnn.diagonal);
  Eigen::MatrixXd G;
  Eigen::VectorXd gy;
  QualityMetrics(gp_points, 3, 4, &G, &gy);
  model.gp = *GpClassifier::Fit(G, gy);
  Eigen::VectorXi unused;
  TaskFeatures(1000, 104, 10, 5, &X, &unused);
  model.candidates = standardizer.Transform(X);
  Eigen::VectorXd unused_y;
  QualityMetrics(1000, 3, 6, &model.candidate_metrics, &unused_y);
  cache.emplace_back(gp_points, std::move(model));
  return cache.back().second;
}

void BM_PredictKnn(benchmark::State& state) {
  const TaskModel& m = Model(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(m.knn.Predict(m.candidates).votes.data());
  state.counters["active_dims"] = static_cast<double>(m.knn.index().active_dimensions().size());
}
void BM_PredictKde(benchmark::State& state) {
  const TaskModel& m = Model(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(m.kde.LogLikelihood(m.candidates).data());
}
void BM_PredictGp(benchmark::State& state) {
  const TaskModel& m = Model(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(m.gp.Predict(m.candidate_metrics).probability.data());
}
void BM_PredictAll(benchmark::State& state) {
  const TaskModel& m = Model(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.knn.Predict(m.candidates).votes.data());
    benchmark::DoNotOptimize(m.kde.LogLikelihood(m.candidates).data());
    benchmark::DoNotOptimize(m.gp.Predict(m.candidate_metrics).probability.data());
  }
  state.SetItemsProcessed(state.iterations() * m.candidates.rows());
}
// Argument: GP training points.
BENCHMARK(BM_PredictKnn)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PredictKde)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PredictGp)->Arg(300)->Arg(1000)->Arg(2000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PredictAll)->Arg(300)->Arg(1000)->Arg(2000)->Unit(benchmark::kMillisecond);

// The production path: TaskPredictor::Predict on raw rows (standardize -> k-NN filter -> KDE ->
// t-test selection + PCA -> GP), model from Train() on 2,000 demonstrations x 104 features (LMNN
// on all of them) and `gp_points` metric rows x 12. Arguments: GP training points,
// score_rejected (1: GP on every candidate; 0: only on the candidates the filter accepts), and
// max_scored (> 0: GP only on that many best-KDE-ranked candidates).
struct TrainedBenchModel {
  TaskPredictor predictor;
  Eigen::MatrixXd features, metrics;  // 1,000 raw candidates
  double accepted_fraction = 0.0;
};

const TrainedBenchModel& Trained(int gp_points) {
  static std::vector<std::pair<int, TrainedBenchModel>> cache;
  for (const auto& [n, m] : cache) {
    if (n == gp_points) return m;
  }
  TrainingSet data;
  TaskFeatures(2000, 104, 10, 3, &data.features, &data.task_labels);
  Eigen::VectorXd gy;
  QualityMetrics(gp_points, 12, 4, &data.metrics, &gy);
  data.success_labels = (gy.array() > 0.0).cast<int>().matrix();
  TrainOptions options;
  options.task = "bench";
  options.evaluation_splits = 0;
  options.gp_evaluation_splits = 0;
  options.gp_max_points = 0;
  auto trained = Train(data, options);
  if (!trained.ok()) std::abort();
  TrainedBenchModel m;
  m.predictor = *TaskPredictor::Create(trained->model);
  Eigen::VectorXi unused;
  TaskFeatures(1000, 104, 10, 5, &m.features, &unused);
  Eigen::VectorXd unused_y;
  QualityMetrics(1000, 12, 6, &m.metrics, &unused_y);
  const auto p = m.predictor.Predict(m.features, m.metrics);
  m.accepted_fraction = p->knn_label.cast<double>().mean();
  cache.emplace_back(gp_points, std::move(m));
  return cache.back().second;
}

void BM_TaskPredictorPredict(benchmark::State& state) {
  const TrainedBenchModel& m = Trained(static_cast<int>(state.range(0)));
  PredictOptions options;
  options.score_rejected = state.range(1) != 0;
  options.max_scored = static_cast<int>(state.range(2));
  for (auto _ : state) {
    auto p = m.predictor.Predict(m.features, m.metrics, options);
    benchmark::DoNotOptimize(p->p_success.data());
  }
  state.SetItemsProcessed(state.iterations() * m.features.rows());
  state.counters["accepted_fraction"] = m.accepted_fraction;
  state.counters["active_dims"] =
      static_cast<double>((m.predictor.model().metric_diagonal.array() > 0.0).count());
}
BENCHMARK(BM_TaskPredictorPredict)
    ->Args({300, 1, 0})->Args({300, 0, 0})->Args({300, 0, 50})
    ->Args({1000, 1, 0})->Args({1000, 0, 0})->Args({1000, 0, 50})
    ->Unit(benchmark::kMillisecond);

// Features only (no GP): the k-NN filter + KDE ranker part of the request path.
void BM_TaskPredictorFilterAndRank(benchmark::State& state) {
  const TrainedBenchModel& m = Trained(300);
  for (auto _ : state) {
    auto p = m.predictor.Predict(m.features, Eigen::MatrixXd());
    benchmark::DoNotOptimize(p->kde_log_likelihood.data());
  }
  state.SetItemsProcessed(state.iterations() * m.features.rows());
}
BENCHMARK(BM_TaskPredictorFilterAndRank)->Unit(benchmark::kMillisecond);

// The float distance kernels alone (store mode: the full 2,000 x 1,000 matrix, 104 dims).
// Argument: 0 = AMX (bfloat16 inner products), 1 = AVX-512, 2 = AVX2, 3 = portable (Eigen); a
// kernel the CPU lacks falls back (counter "kernel": the DistanceKernel value that ran).
void BM_DistanceKernel(benchmark::State& state) {
  const DistanceKernel kernels[] = {DistanceKernel::kAmx, DistanceKernel::kAvx512, DistanceKernel::kAvx2, DistanceKernel::kPortable};
  std::mt19937_64 rng(11);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  Eigen::MatrixXf X(2000, 104), Q(1000, 104);
  for (int i = 0; i < X.size(); ++i) X.data()[i] = normal(rng);
  for (int i = 0; i < Q.size(); ++i) Q.data()[i] = normal(rng);
  const PackedReferences refs(X, kernels[state.range(0)]);
  Eigen::MatrixXf D2t;
  for (auto _ : state) {
    refs.SquaredDistances(Q, &D2t);
    benchmark::DoNotOptimize(D2t.data());
  }
  state.counters["kernel"] = static_cast<double>(refs.kernel());
  state.counters["GFLOPs"] = benchmark::Counter(2.0 * 2000 * 1000 * 104 * static_cast<double>(state.iterations()),
                                                benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DistanceKernel)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond);

// Whole trainer on 500 demonstrations x 104 + 1,000 metric rows x 12 with 10 LMNN/Euclidean
// splits and 2 GP evaluation splits (what `graspctl train` runs, scaled down).
void BM_Train(benchmark::State& state) {
  TrainingSet data;
  TaskFeatures(500, 104, 10, 8, &data.features, &data.task_labels);
  Eigen::VectorXd gy;
  QualityMetrics(1000, 12, 9, &data.metrics, &gy);
  data.success_labels = (gy.array() > 0.0).cast<int>().matrix();
  TrainOptions options;
  options.task = "bench";
  options.evaluation_splits = 10;
  options.gp_evaluation_splits = 2;
  for (auto _ : state) {
    auto r = Train(data, options);
    if (!r.ok()) state.SkipWithError(std::string(r.status().message()).c_str());
    benchmark::DoNotOptimize(r->model.gp_cholesky.data());
  }
}
BENCHMARK(BM_Train)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace graspd::models

BENCHMARK_MAIN();
