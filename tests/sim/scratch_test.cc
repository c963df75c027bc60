#include <cstdio>
#include <cstdlib>
#include <gtest/gtest.h>
#include "sim/shake_simulator.h"
#include "sim/mesh_primitives.h"
#include "tests/sim/sim_test_scenes.h"
using namespace graspd::sim;
using namespace graspd::sim::testing;
TEST(Scratch, Spheres) {
  if (!getenv("SCRATCH")) GTEST_SKIP();
  const TriangleMesh mesh = MakeCylinderMesh(0.03, 0.12, 48, 4);
  const std::vector<Eigen::Vector3d> points = SampleMeshSurface(mesh, 3000, 5);
  for (auto model : {CloudModel::kConvexPieces, CloudModel::kVoxelSpheres}) {
  for (double vox : {0.004, 0.006}) {
    SimObject o = SimObject::Cloud(points, model);
    o.cloud.voxel_size_m = vox;
    ShakeOptions opt = TestOptions(6);
    opt.protocol.open_clearance_m = atof(getenv("CLR") ? getenv("CLR") : "0.013");
    auto r = RunShakeTest(o, CentredSideGrasp(0.03, 0.06), grasp::GripperSpec{}, opt);
    ASSERT_TRUE(r.ok()) << r.status();
    printf("model %d vox %.3f rate %.2f:", int(model), vox, r->success_rate);
    for (auto& t : r->trials) printf(" %s(%.3f,%.3f,T%.2f)", std::string(TrialOutcomeName(t.outcome)).c_str(), t.max_drift_m, t.max_rotation_rad, t.simulated_time_s);
    printf("\n");
  }}
}
