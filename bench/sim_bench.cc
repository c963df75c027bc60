// Shake-test throughput: trials per second for a primitive, a ~2k-triangle mesh and a 10k-point
// cloud (convex hull, convex pieces, voxel spheres), 4 s simulated at a 1 ms step (default
// protocol), grasps that hold (so every trial runs the full 4 s). One trial per iteration;
// items/s = trials/s. Second argument: 0 = default physics, the pad model (one contact per pad,
// finger rotational inertia x100, 20 QuickStep iterations; PhysicsParams::pad_contacts),
// 1 = point patch (PhysicsParams::PointPatch(), the default before 2026-12-15: 50 iterations, 4
// contacts per finger, contacts within 4 mm merged), 2 = fast point patch (20 iterations, 3
// contacts; weaker friction convergence, see PhysicsParams::solver_iterations).
//
//   sim_bench --benchmark_format=json --benchmark_out=bench/results/sim_bench.json
//   sim_bench --outcomes [--point=1] [--iterations=N --contacts=K --merge=M ...]
//     prints a hold/slip table over a fixed set of grasps (box, cylinder, bar and meshes at
//     several offsets, mug) for comparing physics settings; see RunOutcomeTable.

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include "sim/mesh_primitives.h"
#include "sim/objects/procedural_objects.h"
#include "sim/prepared_object.h"
#include "sim/shake_simulator.h"

namespace graspd::sim {
namespace {

// Side grasp on an upright cylinder r = 3 cm, h = 12 cm: approach +x, closing +y, axis +z,
// centre 1.5 cm in front of the axis so the palm clears the surface.
grasp::Grasp SideGrasp(int kind) {
  grasp::Grasp g;
  g.rotation.col(0) = Eigen::Vector3d::UnitY();
  g.rotation.col(1) = Eigen::Vector3d::UnitZ();
  g.rotation.col(2) = Eigen::Vector3d::UnitX();
  // Voxel spheres stand 2.5 mm proud of the points: keep the palm's clearance.
  g.position = {kind == 4 ? -0.018 : -0.015, 0.0, 0.0};
  g.width_m = 0.06;
  return g;
}

// 100 segments x 9 rings: 2 * 100 * 9 + 2 * 100 = 2000 triangles.
TriangleMesh BenchMesh() { return MakeCylinderMesh(0.03, 0.12, 100, 9); }

SimObject MakeObject(int kind) {
  switch (kind) {
    case 0: return SimObject::Cylinder(0.03, 0.12);
    case 1: return SimObject::Mesh(BenchMesh());
    case 2: return SimObject::Cloud(SampleMeshSurface(BenchMesh(), 10000, 7), CloudModel::kConvexHull);
    case 3: return SimObject::Cloud(SampleMeshSurface(BenchMesh(), 10000, 7), CloudModel::kConvexPieces);
    default: {
      SimObject o = SimObject::Cloud(SampleMeshSurface(BenchMesh(), 10000, 7), CloudModel::kVoxelSpheres);
      o.cloud.voxel_size_m = 0.005;
      return o;
    }
  }
}

const char* KindName(int kind) {
  static const char* names[] = {"primitive_cylinder", "mesh_2k_triangles", "cloud_10k_convex_hull",
                                "cloud_10k_convex_pieces", "cloud_10k_voxel_spheres"};
  return names[kind];
}

// physics: 0 = default (pad model), 1 = point patch (PhysicsParams::PointPatch()), 2 = fast
// point patch (20 iterations, 3 contacts).
ShakeOptions BenchOptions(int physics = 0) {
  ShakeOptions o;
  o.num_trials = 1;
  if (physics >= 1) o.physics = PhysicsParams::PointPatch();
  if (physics == 2) {
    o.physics.solver_iterations = 20;
    o.physics.max_contacts_per_finger = 3;
  }
  // The voxel-sphere surface lies 2.5 mm outside the points: open a little wider so that the
  // benchmark measures held trials, not early approach collisions.
  o.protocol.open_clearance_m = 0.0125;
  return o;
}

void BM_ShakeTrial(benchmark::State& state) {
  const int kind = static_cast<int>(state.range(0));
  const int physics = static_cast<int>(state.range(1));
  const grasp::GripperSpec spec;
  const ShakeOptions options = BenchOptions(physics);
  absl::StatusOr<PreparedObject> object = PrepareObject(MakeObject(kind), options.limits);
  if (!object.ok()) {
    state.SkipWithError(std::string(object.status().message()).c_str());
    return;
  }
  ShakeSimulator sim;
  const grasp::Grasp grasp = SideGrasp(kind);
  int index = 0, held = 0;
  double simulated = 0.0;
  long contacts = 0, steps = 0;
  for (auto _ : state) {
    absl::StatusOr<TrialResult> r = sim.RunTrial(*object, grasp, spec, options, index++ % options.max_trials);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      return;
    }
    held += r->success ? 1 : 0;
    simulated += r->simulated_time_s;
    contacts += r->stats.contacts;
    steps += r->stats.steps;
  }
  static const char* physics_names[] = {"/pad_physics", "/point_patch_physics", "/fast_point_physics"};
  state.SetLabel(std::string(KindName(kind)) + physics_names[physics]);
  state.SetItemsProcessed(state.iterations());
  state.counters["held_fraction"] = static_cast<double>(held) / state.iterations();
  state.counters["simulated_s_per_trial"] = simulated / state.iterations();
  state.counters["contacts_per_step"] = steps > 0 ? static_cast<double>(contacts) / steps : 0.0;
  state.counters["trials_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ShakeTrial)
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1, 2}})
    ->ArgNames({"object", "physics"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.5);

// Two simulators on two threads (independent ODE worlds, thread-local random streams):
// how much of the second core the shake test can use (machine-load dependent).
void BM_ShakeTrialTwoThreads(benchmark::State& state) {
  const int kind = static_cast<int>(state.range(0));
  const grasp::GripperSpec spec;
  const ShakeOptions options = BenchOptions();
  absl::StatusOr<PreparedObject> object = PrepareObject(MakeObject(kind), options.limits);
  if (!object.ok()) {
    state.SkipWithError(std::string(object.status().message()).c_str());
    return;
  }
  const grasp::Grasp grasp = SideGrasp(kind);
  constexpr int kTrialsPerThread = 4;
  for (auto _ : state) {
    std::vector<std::thread> threads;
    for (int t = 0; t < 2; ++t) {
      threads.emplace_back([&, t] {
        ShakeSimulator sim;
        for (int i = 0; i < kTrialsPerThread; ++i) {
          benchmark::DoNotOptimize(sim.RunTrial(*object, grasp, spec, options, t * kTrialsPerThread + i));
        }
      });
    }
    for (auto& th : threads) th.join();
  }
  state.SetLabel(KindName(kind));
  state.SetItemsProcessed(state.iterations() * 2 * kTrialsPerThread);
  state.counters["trials_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * 2 * kTrialsPerThread), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ShakeTrialTwoThreads)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

// Preparing an object (validation, hull / voxels, mass properties), done once per object.
void BM_PrepareObject(benchmark::State& state) {
  const int kind = static_cast<int>(state.range(0));
  const SimObject object = MakeObject(kind);
  const ObjectLimits limits;
  for (auto _ : state) benchmark::DoNotOptimize(PrepareObject(object, limits));
  state.SetLabel(KindName(kind));
}
BENCHMARK(BM_PrepareObject)->DenseRange(1, 4)->Unit(benchmark::kMillisecond);

// ---- Outcome table (sim_bench --outcomes): what a physics change does to hold/slip results ----

struct OutcomeCase {
  std::string name;
  SimObject object;
  grasp::Grasp grasp;
  double open_clearance_m = 0.01;
};

grasp::Grasp TopDown(const Eigen::Vector3d& p, double width) {
  grasp::Grasp g;
  g.rotation.col(0) = Eigen::Vector3d::UnitY();
  g.rotation.col(1) = Eigen::Vector3d(0, 0, -1).cross(Eigen::Vector3d::UnitY());
  g.rotation.col(2) = Eigen::Vector3d(0, 0, -1);
  g.position = p;
  g.width_m = width;
  return g;
}

grasp::Grasp Side(double half_depth, double width) {
  grasp::Grasp g = SideGrasp(0);
  g.position = {-(half_depth - 0.015), 0.0, 0.0};
  g.width_m = width;
  return g;
}

// side = -1 mirrors the off-centre grasps to -x (the other phase of gravity vs the rotational
// shake: bench/README.md, "Correction").
std::vector<OutcomeCase> OutcomeCases(int side = 1) {
  std::vector<OutcomeCase> cases;
  cases.push_back({"box 5x5x12 centred", SimObject::Box({0.05, 0.05, 0.12}), Side(0.025, 0.05)});
  cases.push_back({"cylinder r3 h12 centred", SimObject::Cylinder(0.03, 0.12), Side(0.03, 0.06)});
  SimObject bar = SimObject::Box({0.30, 0.03, 0.03});
  bar.density_kg_m3 = 1000.0;
  for (int cm : {0, 2, 4, 6, 8, 10, 12, 14}) {
    cases.push_back({"bar 30 cm, x=" + std::to_string(side * cm) + " cm", bar,
                     TopDown({0.01 * side * cm, 0.0, 0.004}, 0.03)});
  }
  cases.push_back({"mesh cylinder 2k tris", SimObject::Mesh(BenchMesh()), Side(0.03, 0.06)});
  // The bar as a 12-triangle mesh, and a lying 30 cm rod (r 1.5 cm, 2k triangles) off-centre:
  // mesh contacts on a face and along a line.
  SimObject bar_mesh = SimObject::Mesh(MakeBoxMesh({0.30, 0.03, 0.03}));
  bar_mesh.density_kg_m3 = 1000.0;
  TriangleMesh rod = MakeCylinderMesh(0.015, 0.30, 100, 9);
  for (Eigen::Vector3d& v : rod.vertices) v = Eigen::Vector3d(v.z(), v.y(), -v.x());  // axis z -> x
  SimObject rod_mesh = SimObject::Mesh(rod);
  rod_mesh.density_kg_m3 = 1000.0;
  for (int cm : {0, 4, 6, 8, 10}) {
    cases.push_back({"mesh bar, x=" + std::to_string(side * cm) + " cm", bar_mesh,
                     TopDown({0.01 * side * cm, 0.0, 0.004}, 0.03)});
  }
  for (int cm : {0, 4, 6, 8, 10}) {
    cases.push_back({"mesh rod, x=" + std::to_string(side * cm) + " cm", rod_mesh,
                     TopDown({0.01 * side * cm, 0.0, 0.004}, 0.03)});
  }
  MugParams mp;
  mp.radius_bottom_m = 0.034;
  mp.radius_top_m = 0.036;
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
  X_CO.translation() = Eigen::Vector3d(0.0, 0.0, -0.5 * mp.height_m);
  absl::StatusOr<SimObject> mug = ToSimObject(MakeMug(mp), X_CO);
  if (mug.ok()) cases.push_back({"mesh mug (side, opposite handle)", *mug, Side(0.035, 0.07)});
  return cases;
}

// Physics variants from the command line: --iterations=N --contacts=K --merge=M --sor=W --patch=R
// --finger_mass=KG --reuse=M --trials=N --pad=0/1 --finger_inertia=S --pair=N, applied in that
// order on the default (pad model) or, with --point=1 first, on PhysicsParams::PointPatch();
// --only=SUBSTRING
// selects cases by name; --mirror puts the off-centre grasps at -x.
int RunOutcomeTable(int argc, char** argv) {
  ShakeOptions options;
  options.num_trials = 10;
  options.seed = 1;
  std::string only;
  int side = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--point=1") == 0) options.physics = PhysicsParams::PointPatch();
  }
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--only=", 7) == 0) only = argv[i] + 7;
    if (std::sscanf(argv[i], "--iterations=%d", &options.physics.solver_iterations) == 1) continue;
    if (std::sscanf(argv[i], "--contacts=%d", &options.physics.max_contacts_per_finger) == 1) continue;
    if (std::sscanf(argv[i], "--sor=%lf", &options.physics.sor_relaxation) == 1) continue;
    if (std::sscanf(argv[i], "--trials=%d", &options.num_trials) == 1) continue;
    if (std::sscanf(argv[i], "--patch=%lf", &options.physics.soft_finger_patch_radius_m) == 1) continue;
    if (std::sscanf(argv[i], "--finger_mass=%lf", &options.physics.finger_mass_kg) == 1) continue;
    if (std::sscanf(argv[i], "--merge=%lf", &options.physics.contact_merge_distance_m) == 1) continue;
    if (std::sscanf(argv[i], "--reuse=%lf", &options.physics.contact_reuse_tolerance_m) == 1) continue;
    if (std::sscanf(argv[i], "--pair=%d", &options.physics.max_contacts_per_pair) == 1) continue;
    if (std::sscanf(argv[i], "--finger_inertia=%lf", &options.physics.finger_inertia_scale) == 1) continue;
    if (std::strcmp(argv[i], "--mirror") == 0) side = -1;
    int pad = 0;
    if (std::sscanf(argv[i], "--pad=%d", &pad) == 1) options.physics.pad_contacts = pad != 0;
  }
  std::printf("| grasp | held | outcomes | mean final drift (mm) | mean max rot (deg) | contacts/step | CPU ms/trial |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  const grasp::GripperSpec spec;
  double total_cpu = 0.0;
  for (const OutcomeCase& c : OutcomeCases(side)) {
    if (!only.empty() && c.name.find(only) == std::string::npos) continue;
    ShakeOptions o = options;
    o.protocol.open_clearance_m = c.open_clearance_m;
    const std::clock_t t0 = std::clock();
    absl::StatusOr<ShakeResult> r = RunShakeTest(c.object, c.grasp, spec, o);
    const double cpu_ms = 1e3 * static_cast<double>(std::clock() - t0) / CLOCKS_PER_SEC;
    total_cpu += cpu_ms;
    if (!r.ok()) {
      std::printf("| %s | error: %s |\n", c.name.c_str(), std::string(r.status().message()).c_str());
      continue;
    }
    int counts[7] = {};
    double drift = 0.0, rot = 0.0;
    long contacts = 0, steps = 0;
    for (const TrialResult& t : r->trials) {
      ++counts[static_cast<int>(t.outcome)];
      drift += t.final_drift_m;
      rot += t.max_rotation_rad;
      contacts += t.stats.contacts;
      steps += t.stats.steps;
    }
    std::string outcomes;
    for (int k = 0; k < 7; ++k) {
      if (counts[k] == 0) continue;
      if (!outcomes.empty()) outcomes += ", ";
      outcomes += std::string(TrialOutcomeName(static_cast<TrialOutcome>(k))) + " " + std::to_string(counts[k]);
    }
    const double n = static_cast<double>(r->trials.size());
    std::printf("| %s | %d/%zu | %s | %.1f | %.1f | %.1f | %.0f |\n", c.name.c_str(), r->num_held, r->trials.size(),
                outcomes.c_str(), 1e3 * drift / n, rot / n * 180.0 / M_PI,
                steps > 0 ? static_cast<double>(contacts) / steps : 0.0, cpu_ms / n);
    std::fflush(stdout);
  }
  std::printf("total CPU %.1f s\n", total_cpu / 1e3);
  return 0;
}

}  // namespace
}  // namespace graspd::sim

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--outcomes") == 0) return graspd::sim::RunOutcomeTable(argc, argv);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
