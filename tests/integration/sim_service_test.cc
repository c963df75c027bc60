// GripperSim.ShakeTest over gRPC: the real in-process server on 127.0.0.1:0, a generated stub,
// real ODE simulations; plus gripper-simd as a process.

#include <cstring>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "grasp/v1/gripper_sim.grpc.pb.h"
#include "server/convert.h"
#include "tests/integration/test_server.h"

namespace graspd::testing {
namespace {

using ::testing::HasSubstr;

// A grasp across a 4 x 4 x 10 cm box standing along z, approaching from -y toward the box
// (approach = +y), closing along x, centred on the box in x and z.
grasp::v1::Grasp CentredBoxGrasp(std::uint32_t id) {
  grasp::v1::Grasp g;
  g.set_id(id);
  // R_CG columns (closing, axis, approach) = (x, -z, y): right-handed since x × (−z) = y.
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitX();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitY();
  server::RotationToProto(R, g.mutable_orientation());
  g.mutable_position()->set_y(-0.005);  // palm 5 mm clear of the face at y = -2 cm
  g.set_width_m(0.06);
  return g;
}

grasp::v1::ShakeTestRequest BoxRequest(int trials, std::uint64_t seed) {
  grasp::v1::ShakeTestRequest r;
  grasp::v1::SimPrimitive* box = r.mutable_object()->mutable_primitive();
  box->set_type(grasp::v1::SimPrimitive::BOX);
  box->mutable_box_size()->set_x(0.04);
  box->mutable_box_size()->set_y(0.04);
  box->mutable_box_size()->set_z(0.10);
  r.mutable_object()->set_density_kg_m3(400);
  *r.add_grasps() = CentredBoxGrasp(3);
  r.set_num_trials(trials);
  r.set_seed(seed);
  return r;
}

class SimServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<TestServer>(TestServer::Start());
    ASSERT_NE(server_->server, nullptr);
    stub_ = grasp::v1::GripperSim::NewStub(server_->channel);
  }
  grpc::Status Shake(const grasp::v1::ShakeTestRequest& request, grasp::v1::ShakeTestResponse* response,
                     std::chrono::milliseconds timeout = std::chrono::seconds(120)) {
    auto context = Context(timeout);
    return stub_->ShakeTest(context.get(), request, response);
  }
  std::unique_ptr<TestServer> server_;
  std::unique_ptr<grasp::v1::GripperSim::Stub> stub_;
};

TEST_F(SimServiceTest, CentredBoxGraspHoldsAndIsReproducible) {
  grasp::v1::ShakeTestResponse a, b;
  const grasp::v1::ShakeTestRequest request = BoxRequest(/*trials=*/4, /*seed=*/7);
  ASSERT_TRUE(Shake(request, &a).ok());
  ASSERT_EQ(a.results_size(), 1);
  EXPECT_EQ(a.results(0).grasp_id(), 3u);
  ASSERT_EQ(a.results(0).trials_size(), 4);
  EXPECT_GE(a.results(0).num_held(), 3);
  EXPECT_DOUBLE_EQ(a.results(0).success_rate(), a.results(0).num_held() / 4.0);
  EXPECT_NEAR(a.object_mass_kg(), 400 * 0.04 * 0.04 * 0.10, 1e-9);
  EXPECT_EQ(a.gripper().name(), "parallel_jaw_85");
  for (const grasp::v1::ShakeTrial& t : a.results(0).trials()) {
    EXPECT_EQ(t.success(), t.outcome() == grasp::v1::HELD);
    if (t.success()) EXPECT_NEAR(t.closed_width_m(), 0.04, 0.005);
  }
  ASSERT_TRUE(Shake(request, &b).ok());
  a.clear_total_ms();
  b.clear_total_ms();
  EXPECT_EQ(a.SerializeAsString(), b.SerializeAsString());  // bit-identical trials
}

// ShakeProtocol.contact_model: PAD (sim::PhysicsParams::PadModel) is the default's physics
// exactly; POINT_PATCH (PhysicsParams::PointPatch) still holds the centred grasp, reproducibly,
// and its trials differ from the pad model's (other physics, not a no-op). An unknown value
// names itself.
TEST_F(SimServiceTest, PointPatchContactModelHoldsTheCentredGraspAndDiffersFromThePadDefault) {
  grasp::v1::ShakeTestRequest request = BoxRequest(/*trials=*/4, /*seed=*/7);
  grasp::v1::ShakeTestResponse by_default, point, pad, point_again;
  ASSERT_TRUE(Shake(request, &by_default).ok());
  request.mutable_protocol()->set_contact_model(grasp::v1::CONTACT_MODEL_PAD);
  ASSERT_TRUE(Shake(request, &pad).ok());
  request.mutable_protocol()->set_contact_model(grasp::v1::CONTACT_MODEL_POINT_PATCH);
  ASSERT_TRUE(Shake(request, &point).ok());
  ASSERT_TRUE(Shake(request, &point_again).ok());
  for (auto* r : {&by_default, &point, &pad, &point_again}) r->clear_total_ms();
  EXPECT_EQ(by_default.SerializeAsString(), pad.SerializeAsString());
  EXPECT_EQ(point.SerializeAsString(), point_again.SerializeAsString());
  ASSERT_EQ(point.results_size(), 1);
  EXPECT_GE(point.results(0).num_held(), 3);
  bool differs = false;
  for (int t = 0; t < 4; ++t) {
    differs = differs || pad.results(0).trials(t).final_drift_m() != point.results(0).trials(t).final_drift_m();
  }
  EXPECT_TRUE(differs);
  request.mutable_protocol()->set_contact_model(static_cast<grasp::v1::ContactModel>(9));
  grasp::v1::ShakeTestResponse unused;
  const grpc::Status bad = Shake(request, &unused);
  EXPECT_EQ(bad.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_NE(bad.error_message().find("protocol.contact_model 9"), std::string::npos) << bad.error_message();
}

TEST_F(SimServiceTest, GraspBesideTheObjectDoesNotClose) {
  grasp::v1::ShakeTestRequest request = BoxRequest(2, 1);
  request.mutable_grasps(0)->mutable_position()->set_x(0.3);  // 30 cm to the side
  grasp::v1::ShakeTestResponse response;
  ASSERT_TRUE(Shake(request, &response).ok());
  EXPECT_EQ(response.results(0).num_held(), 0);
  for (const auto& t : response.results(0).trials()) EXPECT_EQ(t.outcome(), grasp::v1::DID_NOT_CLOSE);
}

TEST_F(SimServiceTest, BadInputNamesTheValue) {
  struct Case {
    const char* name;
    std::function<void(grasp::v1::ShakeTestRequest*)> mutate;
    grpc::StatusCode code;
    std::vector<std::string> fragments;
  };
  const std::vector<Case> cases = {
      {"no shape", [](auto* r) { r->mutable_object()->clear_primitive(); }, grpc::INVALID_ARGUMENT, {"no shape"}},
      {"empty mesh", [](auto* r) { r->mutable_object()->mutable_mesh(); }, grpc::INVALID_ARGUMENT,
       {"object.mesh is empty"}},
      {"ragged mesh", [](auto* r) {
         r->mutable_object()->mutable_mesh()->set_vertices(std::string(13, '\0'));
         r->mutable_object()->mutable_mesh()->set_triangles(std::string(12, '\0'));
       }, grpc::INVALID_ARGUMENT, {"13 bytes", "multiple of 12"}},
      {"degenerate mesh", [](auto* r) {
         // Three identical vertices: a zero-area, zero-volume mesh.
         std::string v(36, '\0'), t(12, '\0');
         const std::uint32_t idx[3] = {0, 1, 2};
         std::memcpy(t.data(), idx, 12);
         r->mutable_object()->mutable_mesh()->set_vertices(v);
         r->mutable_object()->mutable_mesh()->set_triangles(t);
       }, grpc::INVALID_ARGUMENT, {"object"}},
      {"mesh over the cap", [](auto* r) {
         r->mutable_object()->mutable_mesh()->set_vertices(std::string(12 * 3, '\0'));
         r->mutable_object()->mutable_mesh()->set_triangles(std::string(12 * 200001, '\0'));
       }, grpc::INVALID_ARGUMENT, {"200001 triangles", "max_sim_mesh_triangles 200000"}},
      {"width over the gripper", [](auto* r) { r->mutable_grasps(0)->set_width_m(0.2); }, grpc::INVALID_ARGUMENT,
       {"grasps[0]", "0.2"}},
      {"NaN pose", [](auto* r) { r->mutable_grasps(0)->mutable_position()->set_z(std::nan("")); },
       grpc::INVALID_ARGUMENT, {"grasps[0] (id 3): position", "nan"}},
      {"non-unit quaternion", [](auto* r) { r->mutable_grasps(0)->mutable_orientation()->set_w(3.0); },
       grpc::INVALID_ARGUMENT, {"grasps[0]", "orientation"}},
      {"zero mass", [](auto* r) { r->mutable_object()->set_mass_kg(0.0); }, grpc::INVALID_ARGUMENT,
       {"object.mass_kg", "got 0"}},
      {"negative density", [](auto* r) { r->mutable_object()->set_density_kg_m3(-5); }, grpc::INVALID_ARGUMENT,
       {"object.density_kg_m3", "-5"}},
      {"zero friction", [](auto* r) { r->mutable_object()->set_friction(0.0); }, grpc::INVALID_ARGUMENT,
       {"object.friction", "got 0"}},
      {"negative trials", [](auto* r) { r->set_num_trials(-2); }, grpc::INVALID_ARGUMENT, {"num_trials", "-2"}},
      {"too much work", [](auto* r) { r->set_num_trials(501); }, grpc::RESOURCE_EXHAUSTED,
       {"501 trials", "max_sim_trials 500"}},
      {"unknown gripper", [](auto* r) { r->set_gripper("suction_cup"); }, grpc::NOT_FOUND, {"suction_cup"}},
      {"no grasps", [](auto* r) { r->clear_grasps(); }, grpc::INVALID_ARGUMENT, {"grasps is empty"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    grasp::v1::ShakeTestRequest request = BoxRequest(1, 1);
    c.mutate(&request);
    grasp::v1::ShakeTestResponse response;
    const grpc::Status status = Shake(request, &response);
    EXPECT_EQ(status.error_code(), c.code) << status.error_message();
    for (const std::string& f : c.fragments) EXPECT_THAT(status.error_message(), HasSubstr(f));
  }
  // The server still works afterwards.
  grasp::v1::ShakeTestResponse ok;
  EXPECT_TRUE(Shake(BoxRequest(1, 1), &ok).ok());
}

TEST_F(SimServiceTest, DeadlineStopsTheSimulation) {
  grasp::v1::ShakeTestRequest request = BoxRequest(/*trials=*/100, 1);
  grasp::v1::ShakeTestResponse response;
  const auto start = std::chrono::steady_clock::now();
  const grpc::Status status = Shake(request, &response, std::chrono::milliseconds(300));
  const double waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(status.error_code(), grpc::DEADLINE_EXCEEDED);
  EXPECT_LT(waited_s, 5.0);  // 100 trials take several seconds; the call ends at its deadline
  // The worker is released: the next call runs.
  grasp::v1::ShakeTestResponse ok;
  EXPECT_TRUE(Shake(BoxRequest(1, 1), &ok).ok());
}

TEST(GripperSimdTest, ServesOnlyGripperSimAndStopsOnSigterm) {
  Child child({BinPath("gripper-simd"), "--listen", "127.0.0.1:0", "--log-level", "info"});
  ASSERT_TRUE(child.WaitForOutput("listening on 127.0.0.1:", std::chrono::seconds(20))) << child.output();
  const std::size_t at = child.output().find("listening on 127.0.0.1:") + std::strlen("listening on 127.0.0.1:");
  const int port = std::stoi(child.output().substr(at));
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  auto sim = grasp::v1::GripperSim::NewStub(channel);
  grasp::v1::ShakeTestResponse response;
  auto context = Context();
  ASSERT_TRUE(sim->ShakeTest(context.get(), BoxRequest(1, 2), &response).ok());
  EXPECT_EQ(response.results_size(), 1);
  auto planner = grasp::v1::GraspPlanner::NewStub(channel);
  grasp::v1::ListTasksResponse tasks;
  auto context2 = Context();
  EXPECT_EQ(planner->ListTasks(context2.get(), grasp::v1::ListTasksRequest(), &tasks).error_code(),
            grpc::UNIMPLEMENTED);
  kill(child.pid(), SIGTERM);
  EXPECT_EQ(child.Wait(std::chrono::seconds(20)), 0) << child.output();
}

}  // namespace
}  // namespace graspd::testing
