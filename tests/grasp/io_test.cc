#include "grasp/io/cloud_io.h"

#include <cstdlib>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/util/analytic_clouds.h"

namespace grasp {
namespace {

std::string TempPath(const std::string& name) {
  static const std::string dir = [] {
    std::string tmpl = ::testing::TempDir() + "graspd_io_XXXXXX";
    const char* d = ::mkdtemp(tmpl.data());
    return std::string(d ? d : ::testing::TempDir().c_str());
  }();
  return dir + "/" + name;
}

PointCloud ColouredCloud() {
  testutil::SurfaceOptions o;
  o.num_points = 500;
  o.seed = 3;
  o.color = std::array<std::uint8_t, 3>{200, 17, 90};
  PointCloud c = testutil::SampleSphere(0.05, o);
  // distinct colours per point so a permutation or channel swap would be caught
  for (std::size_t i = 0; i < c.size(); ++i) {
    c.rgb[i] = {static_cast<std::uint8_t>(i % 256), static_cast<std::uint8_t>((3 * i) % 256),
                static_cast<std::uint8_t>(255 - i % 256)};
  }
  c.viewpoint = {0.1f, -0.2f, 0.3f};
  return c;
}

void ExpectPointsEqual(const PointCloud& a, const PointCloud& b, float tol) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_TRUE(a.points[i].isApprox(b.points[i], tol) || (a.points[i] - b.points[i]).norm() < tol) << "point " << i;
  }
}

class RoundTripTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RoundTripTest, PointsAndColourSurvive) {
  const PointCloud in = ColouredCloud();
  const std::string path = TempPath("coloured." + GetParam());
  ASSERT_TRUE(WriteCloudFile(path, in).ok());
  const auto out = ReadCloudFile(path);
  ASSERT_TRUE(out.ok()) << out.status();
  ExpectPointsEqual(in, *out, 1e-6f);
  ASSERT_TRUE(out->has_rgb());
  for (std::size_t i = 0; i < in.size(); ++i) ASSERT_EQ(in.rgb[i], out->rgb[i]) << "colour of point " << i;
  if (GetParam() != "xyz") {
    EXPECT_TRUE(out->viewpoint.isApprox(in.viewpoint, 1e-6f)) << out->viewpoint.transpose();
    ASSERT_TRUE(out->has_normals());
    for (std::size_t i = 0; i < in.size(); ++i) ASSERT_TRUE(out->normals[i].isApprox(in.normals[i], 1e-6f));
  }
}

TEST_P(RoundTripTest, CloudWithoutColourHasNoColour) {
  PointCloud in = ColouredCloud();
  in.rgb.clear();
  in.normals.clear();
  const std::string path = TempPath("plain." + GetParam());
  ASSERT_TRUE(WriteCloudFile(path, in).ok());
  const auto out = ReadCloudFile(path);
  ASSERT_TRUE(out.ok()) << out.status();
  ExpectPointsEqual(in, *out, 1e-6f);
  EXPECT_FALSE(out->has_rgb());
  EXPECT_FALSE(out->has_normals());
}

INSTANTIATE_TEST_SUITE_P(Formats, RoundTripTest, ::testing::Values("pcd", "ply", "xyz", "PCD"));

TEST(CloudIoTest, ReadsRealPcdFiles) {
  const auto krylon = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/krylon.pcd");
  ASSERT_TRUE(krylon.ok()) << krylon.status();
  EXPECT_EQ(krylon->size(), 4467u);
  EXPECT_TRUE(krylon->has_rgb());  // the file has an rgb field (all zeros)
  EXPECT_NEAR(krylon->points[0].x(), -0.002724f, 1e-7f);
  EXPECT_NEAR(krylon->points[0].z(), -0.054271f, 1e-7f);

  const auto mug = ReadCloudFile(std::string(GRASPD_TEST_DATA_DIR) + "/table_mug.pcd");
  ASSERT_TRUE(mug.ok()) << mug.status();
  EXPECT_EQ(mug->size(), 104444u);
  EXPECT_FALSE(mug->has_rgb());
  EXPECT_EQ(mug->viewpoint, Eigen::Vector3f::Zero());
  EXPECT_NEAR(mug->points[0].z(), 0.99120998f, 1e-6f);
}

TEST(CloudIoTest, ReadsPcdViewpoint) {
  const std::string path = TempPath("viewpoint.pcd");
  std::ofstream(path) << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
                         "VIEWPOINT 1.5 -2 0.25 1 0 0 0\nPOINTS 2\nDATA ascii\n0 0 1\n0.5 0.25 2\n";
  const auto c = ReadCloudFile(path);
  ASSERT_TRUE(c.ok()) << c.status();
  ASSERT_EQ(c->size(), 2u);
  EXPECT_TRUE(c->viewpoint.isApprox(Eigen::Vector3f(1.5f, -2.0f, 0.25f)));
  EXPECT_TRUE(c->points[1].isApprox(Eigen::Vector3f(0.5f, 0.25f, 2.0f)));
}

TEST(CloudIoTest, XyzSkipsCommentsAndRejectsMalformedLines) {
  const std::string good = TempPath("good.xyz");
  std::ofstream(good) << "# comment\n\n1 2 3\n  4\t5 6  \n";
  const auto c = ReadCloudFile(good);
  ASSERT_TRUE(c.ok()) << c.status();
  ASSERT_EQ(c->size(), 2u);
  EXPECT_TRUE(c->points[1].isApprox(Eigen::Vector3f(4, 5, 6)));

  const std::string bad = TempPath("bad.xyz");
  std::ofstream(bad) << "1 2 3\n1 2 x\n";
  const auto b = ReadCloudFile(bad);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(b.status().message().find("line 2"), std::string::npos) << b.status();

  const std::string mixed = TempPath("mixed.xyz");
  std::ofstream(mixed) << "1 2 3\n1 2 3 4 5 6\n";
  EXPECT_EQ(ReadCloudFile(mixed).status().code(), absl::StatusCode::kInvalidArgument);

  const std::string colour = TempPath("colour.xyz");
  std::ofstream(colour) << "1 2 3 300 0 0\n";
  EXPECT_EQ(ReadCloudFile(colour).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(CloudIoTest, ErrorsNameThePath) {
  const auto missing = ReadCloudFile(TempPath("missing.pcd"));
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("missing.pcd"), std::string::npos);

  EXPECT_EQ(ReadCloudFile(TempPath("cloud.obj")).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteCloudFile(TempPath("cloud.txt"), ColouredCloud()).code(), absl::StatusCode::kInvalidArgument);

  const std::string garbage = TempPath("garbage.pcd");
  std::ofstream(garbage) << "this is not a pcd file\n";
  EXPECT_FALSE(ReadCloudFile(garbage).ok());

  PointCloud inconsistent = ColouredCloud();
  inconsistent.rgb.pop_back();
  EXPECT_EQ(WriteCloudFile(TempPath("x.pcd"), inconsistent).code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace grasp

namespace grasp {
namespace {

TEST(CloudIoTest, CorruptFilesGiveErrorsNotCrashes) {
  PointCloud in = ColouredCloud();
  for (const std::string ext : {"pcd", "ply"}) {
    const std::string path = TempPath("full." + ext);
    ASSERT_TRUE(WriteCloudFile(path, in).ok());
    std::ifstream f(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    // Truncate inside the binary body.
    const std::string cut = TempPath("cut." + ext);
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    EXPECT_FALSE(ReadCloudFile(cut).ok()) << ext;
  }
  const std::string garbage_ply = TempPath("garbage.ply");
  std::ofstream(garbage_ply) << "ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n";
  EXPECT_FALSE(ReadCloudFile(garbage_ply).ok());
}

}  // namespace
}  // namespace grasp
