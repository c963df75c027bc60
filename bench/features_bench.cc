// ComputeFeatures and ComputeQualityMetrics on krylon.pcd (tests/data), the way the request path
// calls them: one PreparedCloud per request (built once, outside the timed loop), one batch of
// grasps per call. Two grasp sources (second argument):
//   0 = probes: for N cloud points spread over the index range, approach = -normal,
//       closing = normalize(major axis x approach), centre 15 mm inside the surface, width 80 mm;
//   1 = the first N of 500 SynthesizeGrasps candidates (seed 0), as the request path sees them.
//
//   build-<you>/bin/features_bench --benchmark_format=json
//   --benchmark_filter=BM_Features/50 etc.

#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/features/feature_extractor.h"
#include "grasp/io/cloud_io.h"
#include "grasp/metrics/quality_metrics.h"
#include "grasp/synthesis/synthesizer.h"

namespace {

using grasp::Grasp;

const grasp::PreparedCloud& Krylon() {
  static const grasp::PreparedCloud* const kCloud = [] {
    auto pc = grasp::ReadCloudFile(std::string(GRASPD_BENCH_DATA_DIR) + "/krylon.pcd");
    if (!pc.ok()) {
      std::fprintf(stderr, "cannot read krylon.pcd: %s\n", pc.status().ToString().c_str());
      std::abort();
    }
    auto prepared = grasp::Preprocess(*pc, grasp::PreprocessOptions{});
    if (!prepared.ok()) {
      std::fprintf(stderr, "Preprocess failed: %s\n", prepared.status().ToString().c_str());
      std::abort();
    }
    return prepared->release();
  }();
  return *kCloud;
}

std::vector<Grasp> Probes(const grasp::PreparedCloud& cloud, int n) {
  std::vector<Grasp> grasps;
  const Eigen::Vector3d e1 = cloud.frame.axes.col(0);
  const std::size_t size = cloud.cloud.size();
  for (int k = 0; k < n; ++k) {
    const std::size_t i = (static_cast<std::size_t>(k) * size) / n + size / (2 * n);
    const Eigen::Vector3d p = cloud.cloud.points[i].cast<double>();
    const Eigen::Vector3d approach = -cloud.cloud.normals[i].cast<double>().normalized();
    Eigen::Vector3d closing = e1.cross(approach);
    if (closing.norm() < 1e-3) closing = cloud.frame.axes.col(1).cross(approach);
    closing.normalize();
    Grasp g;
    g.rotation.col(0) = closing;
    g.rotation.col(2) = approach;
    g.rotation.col(1) = approach.cross(closing);
    g.position = p + 0.015 * approach;
    g.width_m = 0.08;
    g.id = static_cast<std::uint32_t>(k);
    grasps.push_back(g);
  }
  return grasps;
}

std::vector<Grasp> Grasps(const grasp::PreparedCloud& cloud, int n, int source) {
  if (source == 0) return Probes(cloud, n);
  grasp::SynthesisOptions options;
  options.num_candidates = 500;
  std::vector<Grasp> all = grasp::SynthesizeGrasps(cloud, grasp::GripperSpec{}, options);
  if (static_cast<int>(all.size()) > n) all.resize(static_cast<std::size_t>(n));
  return all;
}

void BM_Features(benchmark::State& state) {
  const auto& cloud = Krylon();
  const auto grasps = Grasps(cloud, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const grasp::FeatureOptions options;  // the default codebook is built before timing starts
  for (auto _ : state) {
    auto F = grasp::ComputeFeatures(cloud, grasps, grasp::GripperSpec{}, options);
    benchmark::DoNotOptimize(F);
  }
  state.counters["points"] = static_cast<double>(cloud.cloud.size());
  state.counters["grasps"] = static_cast<double>(grasps.size());
}
BENCHMARK(BM_Features)
    ->Args({10, 0})->Args({50, 0})->Args({200, 0})->Args({10, 1})->Args({50, 1})
    ->Unit(benchmark::kMillisecond);

void BM_Metrics(benchmark::State& state) {
  const auto& cloud = Krylon();
  const auto grasps = Grasps(cloud, static_cast<int>(state.range(0)), static_cast<int>(state.range(2)));
  grasp::MetricOptions options;
  options.compute_hull_metrics = state.range(1) != 0;
  for (auto _ : state) {
    auto M = grasp::ComputeQualityMetrics(cloud, grasps, grasp::GripperSpec{}, options);
    benchmark::DoNotOptimize(M);
  }
  state.counters["grasps"] = static_cast<double>(grasps.size());
}
// Args: grasps, hull metrics on/off, grasp source.
BENCHMARK(BM_Metrics)
    ->Args({10, 1, 0})->Args({50, 1, 0})->Args({50, 0, 0})->Args({200, 0, 0})->Args({10, 1, 1})->Args({50, 1, 1})
    ->Args({50, 0, 1})
    ->Unit(benchmark::kMillisecond);

void BM_FeatureOptionsCopy(benchmark::State& state) {
  // A FeatureOptions copies the cached default codebook (built once per process, ~0.1 s, before
  // the first measurement here).
  for (auto _ : state) {
    grasp::FeatureOptions options;
    benchmark::DoNotOptimize(options);
  }
}
BENCHMARK(BM_FeatureOptionsCopy)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
