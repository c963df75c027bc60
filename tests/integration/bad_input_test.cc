// Every malformed request over gRPC: the status code AND the offending value in the message.
// The server runs in-process on 127.0.0.1:0 and is called through the generated stub.

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/integration/test_server.h"

namespace graspd::testing {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using grasp::v1::PointField;

// Three finite points, packed.
grasp::v1::PointCloud ThreePoints() {
  grasp::PointCloud cloud;
  cloud.frame_id = "camera";
  cloud.points = {{0.0f, 0.0f, 0.5f}, {0.01f, 0.0f, 0.5f}, {0.0f, 0.01f, 0.5f}};
  return PackedCloud(cloud);
}

// The same three points as a PointCloud2 with x, y, z FLOAT32 at 0, 4, 8 and point_step 12.
grasp::v1::PointCloud ThreePointsCloud2() {
  grasp::v1::PointCloud proto = ThreePoints();
  const std::string xyz = proto.packed().xyz();
  grasp::v1::PointCloud2* c = proto.mutable_cloud2();  // replaces the packed layout
  const char* names[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    PointField* f = c->add_fields();
    f->set_name(names[k]);
    f->set_offset(4 * k);
    f->set_datatype(PointField::FLOAT32);
    f->set_count(1);
  }
  c->set_width(3);
  c->set_height(1);
  c->set_point_step(12);
  c->set_row_step(36);
  c->set_is_dense(true);
  c->set_data(xyz);
  return proto;
}

void SetFloat(std::string* bytes, std::size_t float_index, float value) {
  std::memcpy(&(*bytes)[4 * float_index], &value, 4);
}

struct Case {
  const char* name;
  std::function<void(grasp::v1::ScoreGraspsRequest*)> mutate;
  grpc::StatusCode code;
  std::vector<std::string> message_parts;
};

class BadInputTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server::ServerOptions options = TestOptions();
    options.limits.max_candidates = 5000;
    options.limits.max_grasps = 100;
    options.limits.max_points = 1000;
    server_ = new TestServer(TestServer::Start(options));
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }

  grpc::Status Score(const grasp::v1::ScoreGraspsRequest& request) {
    grasp::v1::ScoreGraspsResponse response;
    auto context = Context();
    return server_->planner->ScoreGrasps(context.get(), request, &response);
  }
  grpc::Status Evaluate(const grasp::v1::EvaluateGraspsRequest& request) {
    grasp::v1::EvaluateGraspsResponse response;
    auto context = Context();
    return server_->planner->EvaluateGrasps(context.get(), request, &response);
  }

  static TestServer* server_;
};
TestServer* BadInputTest::server_ = nullptr;

void ExpectStatus(const grpc::Status& status, grpc::StatusCode code, const std::vector<std::string>& parts,
                  const std::string& label) {
  EXPECT_EQ(status.error_code(), code) << label << ": " << status.error_message();
  for (const std::string& part : parts) {
    EXPECT_THAT(status.error_message(), HasSubstr(part)) << label;
  }
}

TEST_F(BadInputTest, ScoreGraspsRejectsEveryMalformedRequest) {
  const float kNaN = std::numeric_limits<float>::quiet_NaN();
  const float kInf = std::numeric_limits<float>::infinity();
  const std::vector<Case> cases = {
      {"no cloud", [](auto* r) { r->clear_cloud(); }, grpc::INVALID_ARGUMENT, {"cloud is empty"}},
      {"empty xyz", [](auto* r) { r->mutable_cloud()->mutable_packed()->clear_xyz(); }, grpc::INVALID_ARGUMENT,
       {"cloud is empty", "0 bytes"}},
      {"NaN coordinate names the index",
       [&](auto* r) { SetFloat(r->mutable_cloud()->mutable_packed()->mutable_xyz(), 2 * 3 + 1, kNaN); },
       grpc::INVALID_ARGUMENT, {"cloud point 2", "non-finite", "nan"}},
      {"Inf coordinate names the index",
       [&](auto* r) { SetFloat(r->mutable_cloud()->mutable_packed()->mutable_xyz(), 1 * 3 + 2, kInf); },
       grpc::INVALID_ARGUMENT, {"cloud point 1", "inf"}},
      {"xyz not a multiple of 12 bytes", [](auto* r) { r->mutable_cloud()->mutable_packed()->mutable_xyz()->append("x"); },
       grpc::INVALID_ARGUMENT, {"37 bytes", "not a multiple of 12", "multiple of 3"}},
      {"xyz a whole number of floats but not of points",
       [](auto* r) { r->mutable_cloud()->mutable_packed()->mutable_xyz()->append(4, '\0'); }, grpc::INVALID_ARGUMENT,
       {"40 bytes", "10 floats"}},
      {"normals size mismatch", [](auto* r) { r->mutable_cloud()->mutable_packed()->set_normals(std::string(24, '\0')); },
       grpc::INVALID_ARGUMENT, {"normals has 24 bytes", "expected 12 x 3 points = 36"}},
      {"rgb size mismatch", [](auto* r) { r->mutable_cloud()->mutable_packed()->set_rgb(std::string(4, '\0')); },
       grpc::INVALID_ARGUMENT, {"rgb has 4 bytes", "expected 3 x 3 points = 9"}},
      {"num_candidates negative", [](auto* r) { r->set_num_candidates(-1); }, grpc::INVALID_ARGUMENT,
       {"num_candidates", "got -1"}},
      {"num_candidates above the cap", [](auto* r) { r->set_num_candidates(5001); }, grpc::RESOURCE_EXHAUSTED,
       {"num_candidates 5001", "max_candidates 5000"}},
      {"max_grasps negative", [](auto* r) { r->set_max_grasps(-3); }, grpc::INVALID_ARGUMENT, {"max_grasps", "got -3"}},
      {"max_grasps above the cap", [](auto* r) { r->set_max_grasps(101); }, grpc::RESOURCE_EXHAUSTED,
       {"max_grasps 101", "max_grasps 100"}},
      {"workspace min > max",
       [](auto* r) {
         r->mutable_workspace()->mutable_min()->set_y(0.5);
         r->mutable_workspace()->mutable_max()->set_y(0.1);
       },
       grpc::INVALID_ARGUMENT, {"workspace.min.y = 0.5 > workspace.max.y = 0.1"}},
      {"workspace not finite", [&](auto* r) { r->mutable_workspace()->mutable_max()->set_x(std::nan("")); },
       grpc::INVALID_ARGUMENT, {"workspace", "finite"}},
      {"unknown task", [](auto* r) { r->set_task("pouring"); }, grpc::NOT_FOUND,
       {"task 'pouring' is not loaded", "no task models loaded"}},
      {"unknown gripper", [](auto* r) { r->set_gripper("robotiq_140"); }, grpc::NOT_FOUND,
       {"unknown gripper 'robotiq_140'", "parallel_jaw_85"}},
      {"negative voxel size", [](auto* r) { r->mutable_preprocessing()->set_voxel_size_m(-0.01); },
       grpc::INVALID_ARGUMENT, {"voxel_size_m", "-0.01"}},
      {"absurd voxel size", [](auto* r) { r->mutable_preprocessing()->set_voxel_size_m(5.0); }, grpc::INVALID_ARGUMENT,
       {"voxel_size_m", "got 5"}},
      {"scene box without size", [](auto* r) { r->mutable_scene()->add_boxes()->mutable_size()->set_x(0.1); },
       grpc::INVALID_ARGUMENT, {"scene.boxes[0].size (0.1, 0, 0)"}},
      {"scene box with a non-unit orientation",
       [](auto* r) {
         auto* b = r->mutable_scene()->add_boxes();
         b->mutable_size()->set_x(0.1);
         b->mutable_size()->set_y(0.1);
         b->mutable_size()->set_z(0.1);
         b->mutable_orientation()->set_w(3.0);
       },
       grpc::INVALID_ARGUMENT, {"scene.boxes[0].orientation", "norm 3"}},
      {"table plane with a zero normal", [](auto* r) { r->mutable_scene()->mutable_table()->set_offset(1.0); },
       grpc::INVALID_ARGUMENT, {"scene.table", "non-zero normal"}},
      {"viewpoint not finite", [&](auto* r) { r->mutable_cloud()->mutable_viewpoint()->set_z(kInf); },
       grpc::INVALID_ARGUMENT, {"cloud.viewpoint", "inf"}},
  };
  for (const Case& c : cases) {
    grasp::v1::ScoreGraspsRequest request;
    *request.mutable_cloud() = ThreePoints();
    c.mutate(&request);
    ExpectStatus(Score(request), c.code, c.message_parts, c.name);
  }
}

TEST_F(BadInputTest, ScoreGraspsRejectsInconsistentPointCloud2) {
  const std::vector<Case> cases = {
      {"missing z field", [](auto* r) { r->mutable_cloud()->mutable_cloud2()->mutable_fields()->RemoveLast(); },
       grpc::INVALID_ARGUMENT, {"no field 'z'", "fields: [x, y]"}},
      {"field past point_step",
       [](auto* r) {
         r->mutable_cloud()->mutable_cloud2()->mutable_fields(2)->set_datatype(PointField::FLOAT64);
       },
       grpc::INVALID_ARGUMENT, {"field 'z'", "ends at byte 16 > point_step 12"}},
      {"offset past point_step", [](auto* r) { r->mutable_cloud()->mutable_cloud2()->mutable_fields(0)->set_offset(10); },
       grpc::INVALID_ARGUMENT, {"field 'x'", "offset 10", "ends at byte 14 > point_step 12"}},
      {"row_step x height != data size", [](auto* r) { r->mutable_cloud()->mutable_cloud2()->mutable_data()->pop_back(); },
       grpc::INVALID_ARGUMENT, {"row_step 36 x height 1 = 36 bytes != data size 35"}},
      {"row_step shorter than a row", [](auto* r) {
         auto* c = r->mutable_cloud()->mutable_cloud2();
         c->set_row_step(12);
         c->set_height(3);
       },
       grpc::INVALID_ARGUMENT, {"row_step 12 < width 3 x point_step 12 = 36"}},
      {"integer coordinates", [](auto* r) { r->mutable_cloud()->mutable_cloud2()->mutable_fields(1)->set_datatype(PointField::INT16); },
       grpc::INVALID_ARGUMENT, {"field 'y'", "unsupported datatype INT16"}},
      {"unknown datatype code",
       [](auto* r) { r->mutable_cloud()->mutable_cloud2()->mutable_fields(0)->set_datatype(static_cast<PointField::Datatype>(42)); },
       grpc::INVALID_ARGUMENT, {"field 'x'", "unsupported datatype 42"}},
      {"big endian", [](auto* r) { r->mutable_cloud()->mutable_cloud2()->set_is_bigendian(true); },
       grpc::INVALID_ARGUMENT, {"is_bigendian", "little-endian"}},
      {"zero width", [](auto* r) {
         auto* c = r->mutable_cloud()->mutable_cloud2();
         c->set_width(0);
         c->set_row_step(0);
         c->clear_data();
       },
       grpc::INVALID_ARGUMENT, {"cloud is empty", "width 0 x height 1"}},
      {"duplicate field", [](auto* r) { *r->mutable_cloud()->mutable_cloud2()->add_fields() = r->cloud().cloud2().fields(0); },
       grpc::INVALID_ARGUMENT, {"field 'x' appears twice"}},
      {"only two normal fields",
       [](auto* r) {
         auto* c = r->mutable_cloud()->mutable_cloud2();
         for (const char* n : {"normal_x", "normal_y"}) {
           PointField* f = c->add_fields();
           f->set_name(n);
           f->set_offset(0);
           f->set_datatype(PointField::FLOAT32);
         }
       },
       grpc::INVALID_ARGUMENT, {"2 of the 3 fields normal_x, normal_y, normal_z"}},
      {"NaN in a dense PointCloud2 names the index",
       [](auto* r) { SetFloat(r->mutable_cloud()->mutable_cloud2()->mutable_data(), 2 * 3, std::nanf("")); },
       grpc::INVALID_ARGUMENT, {"cloud point 2", "non-finite"}},
      {"all points non-finite in a non-dense PointCloud2",
       [](auto* r) {
         auto* c = r->mutable_cloud()->mutable_cloud2();
         c->set_is_dense(false);
         for (int i = 0; i < 3; ++i) SetFloat(c->mutable_data(), 3 * i, std::nanf(""));
       },
       grpc::INVALID_ARGUMENT, {"all 3 points", "non-finite"}},
  };
  for (const Case& c : cases) {
    grasp::v1::ScoreGraspsRequest request;
    *request.mutable_cloud() = ThreePointsCloud2();
    c.mutate(&request);
    ExpectStatus(Score(request), c.code, c.message_parts, c.name);
  }
}

TEST_F(BadInputTest, MorePointsThanTheCapIsResourceExhausted) {
  grasp::PointCloud cloud;
  cloud.points.assign(1001, Eigen::Vector3f(0.0f, 0.0f, 0.5f));
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(cloud);
  ExpectStatus(Score(request), grpc::RESOURCE_EXHAUSTED, {"1001 points", "max_points 1000"}, "packed");
  grasp::v1::EvaluateGraspsRequest evaluate;
  *evaluate.mutable_cloud() = PackedCloud(cloud);
  evaluate.add_grasps()->mutable_orientation()->set_w(1.0);
  ExpectStatus(Evaluate(evaluate), grpc::RESOURCE_EXHAUSTED, {"1001 points", "max_points 1000"}, "evaluate");
}

grasp::v1::Grasp UnitGrasp() {
  grasp::v1::Grasp g;
  g.set_id(7);
  g.mutable_position()->set_z(0.5);
  g.mutable_orientation()->set_w(1.0);
  g.set_width_m(0.03);
  return g;
}

TEST_F(BadInputTest, EvaluateGraspsRejectsBadPoses) {
  using Mutate = std::function<void(grasp::v1::EvaluateGraspsRequest*)>;
  struct EvalCase {
    const char* name;
    Mutate mutate;
    grpc::StatusCode code;
    std::vector<std::string> parts;
  };
  const std::vector<EvalCase> cases = {
      {"non-unit quaternion", [](auto* r) { r->mutable_grasps(1)->mutable_orientation()->set_w(2.0); },
       grpc::INVALID_ARGUMENT, {"grasps[1] (id 7)", "(0, 0, 0, 2)", "norm 2"}},
      {"zero quaternion", [](auto* r) { r->mutable_grasps(0)->mutable_orientation()->set_w(0.0); },
       grpc::INVALID_ARGUMENT, {"grasps[0]", "norm 0"}},
      {"unset orientation", [](auto* r) { r->mutable_grasps(0)->clear_orientation(); }, grpc::INVALID_ARGUMENT,
       {"grasps[0]", "orientation is unset"}},
      {"NaN quaternion", [](auto* r) { r->mutable_grasps(0)->mutable_orientation()->set_x(std::nan("")); },
       grpc::INVALID_ARGUMENT, {"grasps[0]", "nan"}},
      {"NaN position", [](auto* r) { r->mutable_grasps(1)->mutable_position()->set_y(std::nan("")); },
       grpc::INVALID_ARGUMENT, {"grasps[1] (id 7): position (0, nan, 0.5) is not finite"}},
      {"negative width", [](auto* r) { r->mutable_grasps(0)->set_width_m(-0.01); }, grpc::INVALID_ARGUMENT,
       {"grasps[0]", "width_m", "-0.01"}},
      {"no grasps", [](auto* r) { r->clear_grasps(); }, grpc::INVALID_ARGUMENT, {"grasps is empty"}},
      {"unknown task", [](auto* r) { r->set_task("handover"); }, grpc::NOT_FOUND, {"task 'handover' is not loaded"}},
      {"unknown gripper", [](auto* r) { r->set_gripper("suction"); }, grpc::NOT_FOUND, {"unknown gripper 'suction'"}},
      {"bad cloud", [](auto* r) { r->mutable_cloud()->mutable_packed()->mutable_xyz()->resize(5); },
       grpc::INVALID_ARGUMENT, {"5 bytes", "not a multiple of 12"}},
      {"workspace min > max",
       [](auto* r) {
         r->mutable_workspace()->mutable_min()->set_z(2.0);
         r->mutable_workspace()->mutable_max()->set_z(1.0);
       },
       grpc::INVALID_ARGUMENT, {"workspace.min.z = 2 > workspace.max.z = 1"}},
  };
  for (const EvalCase& c : cases) {
    grasp::v1::EvaluateGraspsRequest request;
    *request.mutable_cloud() = ThreePoints();
    *request.add_grasps() = UnitGrasp();
    *request.add_grasps() = UnitGrasp();
    c.mutate(&request);
    ExpectStatus(Evaluate(request), c.code, c.parts, c.name);
  }
}

TEST(BadInputCapsTest, EvaluateGraspsAboveTheCandidateCapIsResourceExhausted) {
  server::ServerOptions options = TestOptions();
  options.limits.max_candidates = 3;
  options.defaults.num_candidates = 3;
  TestServer t = TestServer::Start(options);
  ASSERT_NE(t.server, nullptr);
  grasp::v1::EvaluateGraspsRequest request;
  *request.mutable_cloud() = ThreePoints();
  for (int i = 0; i < 4; ++i) *request.add_grasps() = UnitGrasp();
  grasp::v1::EvaluateGraspsResponse response;
  auto context = Context();
  const grpc::Status status = t.planner->EvaluateGrasps(context.get(), request, &response);
  EXPECT_EQ(status.error_code(), grpc::RESOURCE_EXHAUSTED);
  EXPECT_THAT(status.error_message(), AllOf(HasSubstr("4 grasps"), HasSubstr("max_candidates 3")));
}

}  // namespace
}  // namespace graspd::testing
