// proto <-> core conversion: quaternions, PointCloud2 decoding with rgb and normals, logging
// escapes. (Bad input over gRPC is in tests/integration/bad_input_test.cc.)

#include "server/convert.h"

#include <cstring>

#include <gtest/gtest.h>

#include "client/cloud_convert.h"
#include "server/logging.h"
#include "server/validate.h"

namespace graspd::server {
namespace {

TEST(ConvertTest, RotationRoundTripKeepsWNonNegative) {
  // R = rotation of 200 degrees about (1, 2, 3)/|.|: its quaternion has w < 0 one way round.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(200.0 * M_PI / 180.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  grasp::v1::Quaternion q;
  RotationToProto(R, &q);
  EXPECT_GE(q.w(), 0.0);
  EXPECT_NEAR(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w(), 1.0, 1e-12);
  EXPECT_TRUE(RotationFromProto(q).isApprox(R, 1e-12));
  // A slightly non-unit quaternion is normalized.
  q.set_w(q.w() * 1.0005);
  EXPECT_TRUE(RotationFromProto(q).isUnitary(1e-12));
}

TEST(ConvertTest, PointCloud2WithRgbAndNormalsDecodesLikePacked) {
  grasp::PointCloud cloud;
  cloud.frame_id = "cam";
  cloud.viewpoint = {0.1f, 0.2f, 0.3f};
  cloud.points = {{0, 0, 1}, {1, 2, 3}, {-1, 0.5f, 2}};
  cloud.normals = {{0, 0, -1}, {1, 0, 0}, {0, 1, 0}};
  cloud.rgb = {{{255, 0, 10}}, {{1, 2, 3}}, {{200, 100, 50}}};

  // A PointCloud2 with x y z, rgb (FLOAT32-packed) and normals, point_step 32, and 8 bytes of
  // padding at the end of the row.
  grasp::v1::PointCloud proto;
  proto.set_frame_id("cam");
  proto.mutable_viewpoint()->set_x(0.1);
  proto.mutable_viewpoint()->set_y(0.2);
  proto.mutable_viewpoint()->set_z(0.3);
  auto* c = proto.mutable_cloud2();
  const std::pair<const char*, int> fields[] = {{"x", 0}, {"y", 4}, {"z", 8}, {"rgb", 12},
                                                {"normal_x", 16}, {"normal_y", 20}, {"normal_z", 24}};
  for (const auto& [name, offset] : fields) {
    auto* f = c->add_fields();
    f->set_name(name);
    f->set_offset(offset);
    f->set_datatype(grasp::v1::PointField::FLOAT32);
    f->set_count(1);
  }
  c->set_width(3);
  c->set_height(1);
  c->set_point_step(32);
  c->set_row_step(3 * 32 + 8);
  c->set_is_dense(true);
  std::string data(c->row_step(), '\0');
  for (int i = 0; i < 3; ++i) {
    std::memcpy(&data[32 * i], cloud.points[i].data(), 12);
    const std::uint32_t word = (cloud.rgb[i][0] << 16) | (cloud.rgb[i][1] << 8) | cloud.rgb[i][2];
    std::memcpy(&data[32 * i + 12], &word, 4);
    std::memcpy(&data[32 * i + 16], cloud.normals[i].data(), 12);
  }
  c->set_data(data);

  auto layout = CheckCloudLayout(proto, 100);
  ASSERT_TRUE(layout.ok()) << layout.status();
  EXPECT_TRUE(layout->has_normals);
  EXPECT_TRUE(layout->has_rgb);
  std::size_t dropped = 0;
  auto decoded = DecodeCloud(proto, *layout, &dropped);
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  EXPECT_EQ(dropped, 0u);

  grasp::v1::PointCloud packed;
  client::EncodePacked(cloud, &packed);
  auto packed_layout = CheckCloudLayout(packed, 100);
  ASSERT_TRUE(packed_layout.ok()) << packed_layout.status();
  auto from_packed = DecodeCloud(packed, *packed_layout, &dropped);
  ASSERT_TRUE(from_packed.ok());

  for (const grasp::PointCloud* d : {&*decoded, &*from_packed}) {
    EXPECT_EQ(d->frame_id, "cam");
    EXPECT_TRUE(d->viewpoint.isApprox(cloud.viewpoint));
    ASSERT_EQ(d->size(), 3u);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(d->points[i], cloud.points[i]);
      EXPECT_EQ(d->normals[i], cloud.normals[i]);
      EXPECT_EQ(d->rgb[i], cloud.rgb[i]);
    }
  }
}

TEST(ConvertTest, GraspToProtoDerivesAxesAndPreGrasp) {
  grasp::Grasp g;
  g.id = 4;
  g.position = {0.1, 0.2, 0.3};
  g.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()).toRotationMatrix();
  g.width_m = 0.04;
  grasp::GripperSpec spec;
  spec.pre_grasp_distance_m = 0.1;
  grasp::v1::Grasp out;
  GraspToProto(g, spec, &out);
  EXPECT_EQ(out.id(), 4u);
  EXPECT_DOUBLE_EQ(out.width_m(), 0.04);
  const Eigen::Vector3d approach(out.approach().x(), out.approach().y(), out.approach().z());
  EXPECT_TRUE(approach.isApprox(g.rotation.col(2)));
  const Eigen::Vector3d pre(out.pre_grasp_position().x(), out.pre_grasp_position().y(), out.pre_grasp_position().z());
  EXPECT_TRUE(pre.isApprox(g.position - 0.1 * g.rotation.col(2)));
  const grasp::Grasp back = GraspFromProto(out);
  EXPECT_TRUE(back.rotation.isApprox(g.rotation, 1e-12));
  EXPECT_TRUE(back.position.isApprox(g.position));
}

TEST(ConvertTest, AbslCodesMapOneToOne) {
  EXPECT_EQ(ToGrpcStatus(absl::InvalidArgumentError("x")).error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(ToGrpcStatus(absl::ResourceExhaustedError("x")).error_code(), grpc::RESOURCE_EXHAUSTED);
  EXPECT_EQ(ToGrpcStatus(absl::NotFoundError("x")).error_code(), grpc::NOT_FOUND);
  EXPECT_EQ(ToGrpcStatus(absl::DeadlineExceededError("x")).error_code(), grpc::DEADLINE_EXCEEDED);
  EXPECT_EQ(ToGrpcStatus(absl::NotFoundError("abc")).error_message(), "abc");
  EXPECT_TRUE(ToGrpcStatus(absl::OkStatus()).ok());
}

TEST(LoggingTest, JsonEscapeHandlesQuotesAndControlCharacters) {
  EXPECT_EQ(JsonEscape("a\"b\\c\nd\te\x01"), "a\\\"b\\\\c\\nd\\te\\u0001");
  EXPECT_TRUE(ConfigureLogging("json", "info").ok());
  EXPECT_FALSE(ConfigureLogging("xml", "info").ok());
  EXPECT_FALSE(ConfigureLogging("text", "loud").ok());
  EXPECT_TRUE(ConfigureLogging("text", "warn").ok());
}

}  // namespace
}  // namespace graspd::server
