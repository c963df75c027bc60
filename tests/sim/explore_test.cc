// TEMPORARY exploration harness (skipped unless SWEEP is set); replaced by real tests.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <gtest/gtest.h>
#include "sim/shake_simulator.h"
#include "sim/mesh_primitives.h"
#include "tests/sim/sim_test_scenes.h"
using namespace graspd::sim;
using namespace graspd::sim::testing;
static double Env(const char* n, double d) { const char* v = getenv(n); return v ? atof(v) : d; }
TEST(Explore, Sweep) {
  if (!getenv("SWEEP")) GTEST_SKIP();
  ShakeSimulator sim;
  grasp::GripperSpec spec;
  ShakeOptions o = TestOptions(Env("N", 10), 1);
  o.physics.solver_iterations = Env("ITERS", 50);
  o.physics.max_contacts_per_pair = Env("MAXC", 8);
  o.physics.max_contacts_per_finger = Env("KEEP", 4);
  o.physics.soft_finger_patch_radius_m = Env("PATCH", 0.005);
  o.physics.time_step_s = Env("DT", 0.001);
  o.physics.contact_reuse_tolerance_m = Env("TOL", 1e-5);
  std::vector<std::pair<const char*, SimObject>> objs = {
    {"cyl", SimObject::Cylinder(0.03, 0.12)},
    {"box", SimObject::Box({0.05, 0.05, 0.12})},
    {"mesh", SimObject::Mesh(MakeCylinderMesh(0.03, 0.12, 100, 9))},
    {"hull", SimObject::Cloud(SampleMeshSurface(MakeCylinderMesh(0.03, 0.12, 100, 9), 10000, 7))}};
  for (auto& [name, obj] : objs) {
    auto t0 = std::chrono::steady_clock::now();
    std::clock_t c0 = std::clock();
    auto r = sim.Run(obj, SideGrasp({-0.015, 0, 0}, 0.06), spec, o);
    double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
    ASSERT_TRUE(r.ok()) << r.status();
    long steps = 0, np = 0, nc = 0;
    for (auto& t : r->trials) { steps += t.stats.steps; np += t.stats.narrowphase_runs; nc += t.stats.contacts; }
    if (getenv("VERBOSE")) for (auto& t : r->trials) printf("   %s T=%.3f drift %.4f rot %.3f\n", std::string(TrialOutcomeName(t.outcome)).c_str(), t.simulated_time_s, t.final_drift_m, t.final_rotation_rad);
    double md = 0, mr = 0; for (auto& t : r->trials) { md = std::max(md, t.final_drift_m); mr = std::max(mr, t.final_rotation_rad); }
    printf("%-5s rate %.1f  %.1f trials/s(cpu)  %.2f us/step  contacts/step %.2f np/step %.3f maxdrift %.4f rot %.3f\n", name, r->success_rate,
           r->trials.size() / cpu, 1e6 * cpu / steps, double(nc) / steps, double(np) / steps, md, mr);
  }
  auto bar = SimObject::Box({0.30, 0.03, 0.03}); bar.density_kg_m3 = 1000;
  auto r = sim.Run(bar, TopDownGrasp({0.14, 0, 0.0}, {0, 1, 0}, 0.03), spec, o);
  printf("bar tip rate %.1f\n", r->success_rate);
  r = sim.Run(bar, TopDownGrasp({0.0, 0, 0.0}, {0, 1, 0}, 0.03), spec, o);
  printf("bar centre rate %.1f\n", r->success_rate);
  auto box = SimObject::Box({0.05, 0.05, 0.10});
  r = sim.Run(box, TopDownGrasp({0, 0, 0.035}, {1, 0, 0}, 0.05), spec, o);
  printf("box top rate %.1f\n", r->success_rate);
  auto cyl0 = SimObject::Cylinder(0.03, 0.12); cyl0.friction = 0;
  r = sim.Run(cyl0, SideGrasp({-0.015, 0, 0}, 0.06), spec, o);
  printf("cyl mu=0 rate %.1f %s\n", r->success_rate, std::string(TrialOutcomeName(r->trials[0].outcome)).c_str());
}
