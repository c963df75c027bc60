#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <gtest/gtest.h>
#include "sim/shake_simulator.h"
#include "sim/mesh_primitives.h"
#include "tests/sim/sim_test_scenes.h"
extern double g_prof_collide, g_prof_step, g_prof_contacts, g_prof_steps;
using namespace graspd::sim;
using namespace graspd::sim::testing;
static double Env(const char* n, double d) { const char* v = getenv(n); return v ? atof(v) : d; }
TEST(Explore, Sweep) {
  if (!getenv("SWEEP")) GTEST_SKIP();
  ShakeSimulator sim;
  grasp::GripperSpec spec;
  ShakeOptions o = TestOptions(10, 1);
  o.physics.solver_iterations = Env("ITERS", 50);
  o.physics.max_contacts_per_pair = Env("MAXC", 8);
  o.physics.soft_finger_patch_radius_m = Env("PATCH", 0.005);
  o.physics.time_step_s = Env("DT", 0.001);
  o.physics.contact_reuse_tolerance_m = Env("TOL", 1e-5);
  std::vector<std::pair<const char*, SimObject>> objs = {
    {"cyl", SimObject::Cylinder(0.03, 0.12)},
    {"mesh", SimObject::Mesh(MakeCylinderMesh(0.03, 0.12, 100, 9))},
    {"hull", SimObject::Cloud(SampleMeshSurface(MakeCylinderMesh(0.03, 0.12, 100, 9), 10000, 7))}};
  for (auto& [name, obj] : objs) {
    g_prof_collide = g_prof_step = g_prof_contacts = g_prof_steps = 0;
    auto t0 = std::chrono::steady_clock::now();
    auto r = sim.Run(obj, SideGrasp({-0.015, 0, 0}, 0.06), spec, o);
    double dtw = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(r.ok());
    if (getenv("VERBOSE")) for (auto& t : r->trials) printf("   %s T=%.3f\n", std::string(TrialOutcomeName(t.outcome)).c_str(), t.simulated_time_s);
    double md = 0, mr = 0; for (auto& t : r->trials) { md = std::max(md, t.final_drift_m); mr = std::max(mr, t.final_rotation_rad); }
    printf("%-5s rate %.1f  %.1f trials/s  max final drift %.4f rot %.3f\n", name, r->success_rate, 10 / dtw, md, mr);
    printf("     per step: collide %.2f us, step %.2f us, narrowphases %.3f\n", 1e6*g_prof_collide/g_prof_steps, 1e6*g_prof_step/g_prof_steps, g_prof_contacts/g_prof_steps);
  }
  auto bar = SimObject::Box({0.30, 0.03, 0.03}); bar.density_kg_m3 = 1000;
  auto r = sim.Run(bar, TopDownGrasp({0.14, 0, 0.0}, {0, 1, 0}, 0.03), spec, o);
  printf("bar tip rate %.1f\n", r->success_rate);
  auto box = SimObject::Box({0.05, 0.05, 0.10});
  r = sim.Run(box, TopDownGrasp({0, 0, 0.035}, {1, 0, 0}, 0.05), spec, o);
  printf("box top rate %.1f\n", r->success_rate);
}
TEST(Explore, BarSweep) {
  if (!getenv("SWEEP2")) GTEST_SKIP();
  ShakeSimulator sim;
  grasp::GripperSpec spec;
  ShakeOptions o = TestOptions(10, 1);
  o.physics.solver_iterations = Env("ITERS", 50);
  o.physics.max_contacts_per_pair = Env("MAXC", 8);
  o.physics.contact_reuse_tolerance_m = Env("TOL", 1e-5);
  o.physics.finger_mass_kg = Env("FMASS", 0.05);
  o.physics.contact_soft_cfm = Env("SCFM", 1e-5);
  o.physics.sor_relaxation = Env("W", 1.3);
  o.physics.cfm = Env("CFM", 1e-6);
  auto bar = SimObject::Box({0.30, 0.03, 0.03}); bar.density_kg_m3 = Env("DENS", 1000);
  auto cyl = SimObject::Cylinder(0.015, 0.30); cyl.rotation_CO = Eigen::AngleAxisd(M_PI/2, Eigen::Vector3d::UnitY()).toRotationMatrix(); cyl.density_kg_m3 = Env("DENS", 1000);
  auto mesh = SimObject::Mesh(MakeCylinderMesh(0.015, 0.30, 64, 12)); mesh.rotation_CO = cyl.rotation_CO; mesh.density_kg_m3 = cyl.density_kg_m3;
  for (auto* obj : {&bar, &cyl, &mesh}) {
    printf("%s:", obj == &bar ? "bar " : obj == &cyl ? "cyl " : "mesh");
    for (double x = 0; x <= 0.141; x += 0.02) {
      auto r = sim.Run(*obj, TopDownGrasp({x, 0, 0.0}, {0, 1, 0}, 0.03), spec, o);
      printf(" %.1f", r->success_rate);
    }
    printf("\n");
  }
}
