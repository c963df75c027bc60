// ScoreGrasps latency, per stage and in total (issue 2's benchmark).
//
//   BM_PlanGrasps/<cloud>/<candidates>/<threads>  the core request path (grasp::PlanGrasps:
//       preprocess, synthesis, collision, features, metrics) with the options graspd uses for a
//       task-agnostic request returning 10 grasps with features and metrics;
//   BM_PlanGraspsOnTable/<cloud>/<candidates>/<level>  the same with the removed plane as the
//       scene's table, levelling off (0) or on (1);
//   BM_ScoreGraspsRpc/<cloud>/<candidates>        the same through a real in-process graspd on
//       127.0.0.1 and a generated stub (adds encode, transport, decode, validation, queueing);
//   BM_ScoreGraspsValidated/<top_k>/<trials>/<threads>  ScoreGraspsRequest.validation on the real mug
//       through graspd (the cost of shake-testing the answer's best grasps);
//   BM_KeepDistinct/<cloud>/<candidates>          PlanGrasps' duplicate check alone (duplicates.h);
//   BM_PlanGraspsDescribeAll/<cloud>/<dedup>      every collision-free candidate described (as for a
//       task model), duplicate check off (0) or on (1);
//   BM_SafeApproachMeasures/<cloud>               the occluded share and approach clearance of
//       every kept grasp alone (PlannedGrasp's safe-approach measures).
// Clouds: 0 = tests/data/krylon.pcd, 1 = tests/data/table_mug.pcd (table plane removed),
//         2 = a synthetic 20k-point cloud (seeded; a 6 cm x 12 cm cylinder on a 30 cm square
//             table patch, both sampled uniformly by area, 20,000 points),
//         3 = a synthetic pen lying on a table, seen from the side (PenOnTable; table removed).
// Counters: p50_ms / p90_ms over the per-request wall times of the run; <stage>_ms the mean per
// stage (PlanGrasps only); grasps = grasps returned; synthesized = candidates synthesized;
// levelled = candidates rebuilt top-down.
//
//   build-bench/bin/grasp_bench --benchmark_format=json --benchmark_out=bench/results/grasp_bench.json

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "client/cloud_convert.h"
#include "grasp/collision/collision_checker.h"
#include "grasp/io/cloud_io.h"
#include "grasp/pipeline.h"
#include "grasp/v1/grasp_planner.grpc.pb.h"
#include "server/grasp_server.h"
#include "server/logging.h"

namespace {

grasp::PointCloud Synthetic20k() {
  std::mt19937_64 rng(20000);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  grasp::PointCloud cloud;
  const double r = 0.03, h = 0.12, side = 0.30;
  const double cylinder_area = 2 * M_PI * r * h, table_area = side * side;
  const int n = 20000;
  const int n_cyl = static_cast<int>(n * cylinder_area / (cylinder_area + table_area));
  for (int i = 0; i < n; ++i) {
    if (i < n_cyl) {
      const double phi = 2 * M_PI * u(rng), z = h * u(rng);
      cloud.points.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
    } else {
      cloud.points.emplace_back(side * (u(rng) - 0.5), side * (u(rng) - 0.5), 0.0);
    }
  }
  cloud.viewpoint = Eigen::Vector3f(0.3f, 0.0f, 0.4f);
  cloud.frame_id = "synthetic";
  return cloud;
}

// A pen lying on a table, seen from the side at 45 degrees: a 6 mm x 14 cm cylinder (axis x,
// on the table z = 0) and a 30 cm square table patch, sampled uniformly by area over the parts the
// camera at (0, -0.4, 0.4) sees (outward normal toward it), 12,000 points; seeded.
grasp::PointCloud PenOnTable() {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  grasp::PointCloud cloud;
  const Eigen::Vector3d eye(0.0, -0.4, 0.4);
  const double r = 0.006, len = 0.14, side = 0.30;
  const double pen_area = 2 * M_PI * r * len, table_area = side * side;
  while (cloud.points.size() < 12000) {
    Eigen::Vector3d p, n;
    if (u(rng) < pen_area / (pen_area + table_area)) {
      const double phi = 2 * M_PI * u(rng);
      n = Eigen::Vector3d(0.0, std::cos(phi), std::sin(phi));
      p = Eigen::Vector3d(len * (u(rng) - 0.5), 0.0, r) + r * n;
    } else {
      p = Eigen::Vector3d(side * (u(rng) - 0.5), side * (u(rng) - 0.5), 0.0);
      n = Eigen::Vector3d::UnitZ();
      if (std::abs(p.x()) < 0.5 * len && std::abs(p.y()) < r) continue;  // under the pen
    }
    if (n.dot(eye - p) <= 0.0) continue;  // faces away from the camera
    cloud.points.push_back(p.cast<float>());
  }
  cloud.viewpoint = eye.cast<float>();
  cloud.frame_id = "synthetic";
  return cloud;
}

const grasp::PointCloud& Cloud(int which) {
  static const std::vector<grasp::PointCloud>* const kClouds = [] {
    auto* clouds = new std::vector<grasp::PointCloud>;
    for (const char* name : {"krylon.pcd", "table_mug.pcd"}) {
      auto c = grasp::ReadCloudFile(std::string(GRASPD_BENCH_DATA_DIR) + "/" + name);
      if (!c.ok()) {
        std::fprintf(stderr, "cannot read %s: %s\n", name, c.status().ToString().c_str());
        std::abort();
      }
      clouds->push_back(*std::move(c));
    }
    clouds->push_back(Synthetic20k());
    clouds->push_back(PenOnTable());
    return clouds;
  }();
  return (*kClouds)[which];
}

const char* kCloudNames[] = {"krylon", "table_mug", "synthetic20k", "pen_on_table"};

bool RemovePlane(int which) { return which != 0; }

void ReportPercentiles(benchmark::State& state, std::vector<double> ms) {
  if (ms.empty()) return;
  std::sort(ms.begin(), ms.end());
  auto at = [&](double q) { return ms[std::min(ms.size() - 1, static_cast<std::size_t>(q * ms.size()))]; };
  state.counters["p50_ms"] = at(0.5);
  state.counters["p90_ms"] = at(0.9);
}

void RunPlan(benchmark::State& state, int which, const grasp::Scene& scene, const grasp::PlanOptions& options) {
  const grasp::PointCloud& cloud = Cloud(which);
  const grasp::GripperSpec spec;
  std::vector<double> totals;
  grasp::StageTimings sum;
  std::size_t grasps = 0, synthesized = 0, levelled = 0;
  for (auto _ : state) {
    auto plan = grasp::PlanGrasps(cloud, scene, spec, options);
    if (!plan.ok()) {
      state.SkipWithError(plan.status().ToString().c_str());
      return;
    }
    const grasp::StageTimings& t = plan->timings;
    totals.push_back(t.total_ms);
    sum.preprocess_ms += t.preprocess_ms;
    sum.synthesis_ms += t.synthesis_ms;
    sum.collision_ms += t.collision_ms;
    sum.features_ms += t.features_ms;
    sum.metrics_ms += t.metrics_ms;
    grasps = plan->grasps.size();
    synthesized = plan->candidates_synthesized;
    levelled = plan->candidates_levelled;
  }
  const double n = static_cast<double>(totals.size());
  state.counters["preprocess_ms"] = sum.preprocess_ms / n;
  state.counters["synthesis_ms"] = sum.synthesis_ms / n;
  state.counters["collision_ms"] = sum.collision_ms / n;
  state.counters["features_ms"] = sum.features_ms / n;
  state.counters["metrics_ms"] = sum.metrics_ms / n;
  state.counters["grasps"] = static_cast<double>(grasps);
  state.counters["synthesized"] = static_cast<double>(synthesized);
  state.counters["levelled"] = static_cast<double>(levelled);
  state.counters["points"] = static_cast<double>(cloud.size());
  ReportPercentiles(state, std::move(totals));
  state.SetLabel(kCloudNames[which]);
}

grasp::PlanOptions BenchOptions(int which, int candidates, int threads) {
  grasp::PlanOptions options;
  options.synthesis.num_candidates = candidates;
  options.synthesis.num_threads = threads;
  options.preprocess.num_threads = threads;
  options.preprocess.remove_table_plane = RemovePlane(which);
  options.max_grasps = 10;
  return options;
}

void BM_PlanGrasps(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  RunPlan(state, which, grasp::Scene{},
          BenchOptions(which, static_cast<int>(state.range(1)), static_cast<int>(state.range(2))));
}
BENCHMARK(BM_PlanGrasps)
    ->ArgNames({"cloud", "candidates", "threads"})
    ->ArgsProduct({{0, 1, 2}, {100, 500, 1000}, {1}})
    ->Args({2, 500, 2})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

// The removed table plane (normal toward the viewpoint) as the scene's table
// (PlanOptions::table_from_removed_plane): the table becomes an obstacle, and with
// level_to_table (arg level = 1, the default) candidates near it are rebuilt top-down
// (synthesizer.cc, levelling).
void BM_PlanGraspsOnTable(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  grasp::PlanOptions options = BenchOptions(which, static_cast<int>(state.range(1)), 1);
  options.table_from_removed_plane = true;
  options.level_to_table = state.range(2) != 0;
  RunPlan(state, which, grasp::Scene{}, options);
}
BENCHMARK(BM_PlanGraspsOnTable)
    ->ArgNames({"cloud", "candidates", "level"})
    ->ArgsProduct({{1, 2}, {500, 1000}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

// The duplicate check of PlanGrasps (grasp/synthesis/duplicates.h) alone: greedy suppression over
// every collision-free candidate in score order (planned once, with the check off), the removed
// plane as the table as in BM_PlanGraspsOnTable. Counters: input = candidates checked, kept.
void BM_KeepDistinct(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  grasp::PlanOptions options = BenchOptions(which, static_cast<int>(state.range(1)), 1);
  options.table_from_removed_plane = true;
  options.max_grasps = 0;
  options.compute_features = options.compute_metrics = false;
  options.duplicates.position_m = -1.0;
  auto plan = grasp::PlanGrasps(Cloud(which), grasp::Scene{}, grasp::GripperSpec{}, options);
  if (!plan.ok()) {
    state.SkipWithError(plan.status().ToString().c_str());
    return;
  }
  std::vector<grasp::Grasp> grasps;
  for (const grasp::PlannedGrasp& g : plan->grasps) grasps.push_back(g.grasp);
  std::vector<std::size_t> order(grasps.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  const grasp::DuplicateTolerance tolerance;
  std::size_t kept = 0;
  for (auto _ : state) {
    std::vector<std::size_t> distinct = grasp::KeepDistinct(grasps, order, tolerance);
    kept = distinct.size();
    benchmark::DoNotOptimize(distinct.data());
  }
  state.counters["input"] = static_cast<double>(grasps.size());
  state.counters["kept"] = static_cast<double>(kept);
  state.SetLabel(kCloudNames[which]);
}
BENCHMARK(BM_KeepDistinct)
    ->ArgNames({"cloud", "candidates"})
    ->ArgsProduct({{0, 1, 2, 3}, {500, 2000}})
    ->Unit(benchmark::kMicrosecond);

// The safe-approach measures PlanGrasps adds to every kept grasp (PlannedGrasp::occluded_fraction
// and approach_clearance_m, for graspd's safe_approach_first) alone, over the kept grasps
// of a describe-all plan (as BM_PlanGraspsDescribeAll, duplicate check on), on one thread.
// Counters: grasps = kept grasps measured, us_per_grasp.
void BM_SafeApproachMeasures(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  grasp::PlanOptions options = BenchOptions(which, 500, 1);
  options.table_from_removed_plane = true;
  options.max_grasps = 0;
  options.compute_features = options.compute_metrics = false;
  auto plan = grasp::PlanGrasps(Cloud(which), grasp::Scene{}, grasp::GripperSpec{}, options);
  if (!plan.ok()) {
    state.SkipWithError(plan.status().ToString().c_str());
    return;
  }
  grasp::Scene scene;
  scene.table = plan->preprocess.table_plane;
  const grasp::CollisionChecker checker(*plan->prepared, scene, grasp::GripperSpec{}, options.collision);
  double sum = 0.0, seconds = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    for (const grasp::PlannedGrasp& g : plan->grasps) {
      sum += checker.OccludedFraction(g.grasp) + checker.ApproachClearance(g.grasp, grasp::kApproachClearanceCapM);
    }
    benchmark::DoNotOptimize(sum);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  const double n = static_cast<double>(plan->grasps.size());
  state.counters["grasps"] = n;
  state.counters["us_per_grasp"] = n > 0 ? 1e6 * seconds / (n * static_cast<double>(state.iterations())) : 0.0;
  state.SetLabel(kCloudNames[which]);
}
BENCHMARK(BM_SafeApproachMeasures)->ArgNames({"cloud"})->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);

// What a task-aware request computes (graspd describes every collision-free candidate for the
// task model: max_grasps 0, features and metrics), with the removed plane as the table, and
// PlanGrasps' duplicate check off (0) or on (1): on a pen lying on the table most levelled
// candidates repeat one another, and every copy was described.
void BM_PlanGraspsDescribeAll(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  grasp::PlanOptions options = BenchOptions(which, 500, 1);
  options.table_from_removed_plane = true;
  options.max_grasps = 0;
  if (state.range(1) == 0) options.duplicates.position_m = -1.0;
  RunPlan(state, which, grasp::Scene{}, options);
}
BENCHMARK(BM_PlanGraspsDescribeAll)
    ->ArgNames({"cloud", "dedup"})
    ->ArgsProduct({{1, 3}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

struct RpcFixture {
  std::unique_ptr<graspd::server::GraspServer> server;
  std::unique_ptr<grasp::v1::GraspPlanner::Stub> stub;
};

// A graspd with default options (validation_threads = 0: one per core) or with the given
// validation_threads; one per value, started on first use.
RpcFixture& Server(int validation_threads = 0) {
  static std::map<int, RpcFixture*>* const kFixtures = new std::map<int, RpcFixture*>;
  RpcFixture*& fixture = (*kFixtures)[validation_threads];
  if (fixture == nullptr) fixture = [validation_threads] {
    auto* f = new RpcFixture;
    graspd::server::ServerOptions options;
    options.listen = "127.0.0.1:0";
    options.log_level = "warn";
    options.validation_threads = validation_threads;
    // graspd's stderr logger (as the binary sets it up): stdout carries only the benchmark JSON.
    if (absl::Status s = graspd::server::ConfigureLogging("text", options.log_level); !s.ok()) {
      std::fprintf(stderr, "logging: %s\n", s.ToString().c_str());
      std::abort();
    }
    auto started = graspd::server::GraspServer::Start(options);
    if (!started.ok()) {
      std::fprintf(stderr, "graspd did not start: %s\n", started.status().ToString().c_str());
      std::abort();
    }
    f->server = *std::move(started);
    grpc::ChannelArguments args;
    args.SetMaxSendMessageSize(256 << 20);
    f->stub = grasp::v1::GraspPlanner::NewStub(
        grpc::CreateCustomChannel(f->server->address(), grpc::InsecureChannelCredentials(), args));
    return f;
  }();
  return *fixture;
}

// One ScoreGrasps call on the fixture's server; its wall time [ms] is appended to `totals`.
// False (and the benchmark skipped with the status) when the call fails.
bool TimedScore(benchmark::State& state, const grasp::v1::ScoreGraspsRequest& request,
                grasp::v1::ScoreGraspsResponse* response, std::vector<double>* totals, RpcFixture& server = Server()) {
  const auto start = std::chrono::steady_clock::now();
  grpc::ClientContext context;
  const grpc::Status status = server.stub->ScoreGrasps(&context, request, response);
  if (!status.ok()) {
    state.SkipWithError(status.error_message().c_str());
    return false;
  }
  totals->push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  return true;
}

void BM_ScoreGraspsRpc(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  grasp::v1::ScoreGraspsRequest request;
  graspd::client::EncodePacked(Cloud(which), request.mutable_cloud());
  request.set_num_candidates(static_cast<int>(state.range(1)));
  request.set_max_grasps(10);
  request.set_seed(1);
  request.set_return_features(true);
  request.set_return_metrics(true);
  if (RemovePlane(which)) request.mutable_preprocessing()->set_remove_table_plane(true);
  std::vector<double> totals;
  int grasps = 0;
  for (auto _ : state) {
    grasp::v1::ScoreGraspsResponse response;
    if (!TimedScore(state, request, &response, &totals)) return;
    grasps = response.grasps_size();
  }
  state.counters["grasps"] = grasps;
  state.counters["points"] = static_cast<double>(Cloud(which).size());
  ReportPercentiles(state, std::move(totals));
  state.SetLabel(kCloudNames[which]);
}
BENCHMARK(BM_ScoreGraspsRpc)
    ->ArgNames({"cloud", "candidates"})
    ->ArgsProduct({{0, 1, 2}, {100, 500, 1000}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

// ScoreGraspsRequest.validation through graspd: the task-agnostic answer of 5 grasps on the
// real mug (table removed; 500 candidates) with its best <top_k> grasps shake-tested <trials>
// times each on the cloud's convex pieces (top_k 0 = no validation, the baseline), the trials
// spread over <threads> threads (ServerOptions::validation_threads).
// Counters: validation_ms = the response's timings.validation_ms (mean), trial_ms = that per
// trial; the seed changes per iteration so the grasps (and their trials) vary as in real use.
void BM_ScoreGraspsValidated(benchmark::State& state) {
  constexpr int kMug = 1;
  grasp::v1::ScoreGraspsRequest request;
  graspd::client::EncodePacked(Cloud(kMug), request.mutable_cloud());
  request.set_max_grasps(5);
  request.mutable_preprocessing()->set_remove_table_plane(true);
  request.mutable_validation()->set_top_k(static_cast<int>(state.range(0)));
  request.mutable_validation()->set_num_trials(static_cast<int>(state.range(1)));
  std::vector<double> totals;
  double validation_ms = 0.0;
  std::uint64_t seed = 0;
  for (auto _ : state) {
    request.set_seed(++seed);
    grasp::v1::ScoreGraspsResponse response;
    if (!TimedScore(state, request, &response, &totals, Server(static_cast<int>(state.range(2))))) return;
    validation_ms += response.timings().validation_ms();
  }
  const double n = static_cast<double>(std::max<std::size_t>(1, totals.size()));
  state.counters["validation_ms"] = validation_ms / n;
  state.counters["trial_ms"] =
      state.range(0) > 0 ? validation_ms / n / static_cast<double>(state.range(0) * state.range(1)) : 0.0;
  ReportPercentiles(state, std::move(totals));
  state.SetLabel(kCloudNames[kMug]);
}
BENCHMARK(BM_ScoreGraspsValidated)
    ->ArgNames({"top_k", "trials", "threads"})
    ->Args({0, 10, 1})
    ->Args({5, 10, 1})
    ->Args({5, 10, 2})
    ->Args({10, 10, 1})
    ->Args({10, 10, 2})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(5.0);

}  // namespace

BENCHMARK_MAIN();
