// CollisionChecker::ApproachClearance against closed-form distances: hand-placed points around
// one grasp, an undownsampled cloud (point spheres of 1 mm), the default 85 mm gripper.
//
// The grasp: centre at the origin, closing +y, approach +x, so G's axes are (y, z, x) of C. With
// open = min(width + 2 x 10 mm, 85 mm), the opened fingers on the approach span
//   |y| in [open/2, open/2 + 10 mm],  x in [-L/2 - d, L/2] = [-70, 20] mm,  |z| <= 10 mm,
// and the palm x in [-90, -20] mm, |y| <= 52.5 mm, |z| <= 10 mm (gripper.h).

#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "grasp/collision/collision_checker.h"
#include "grasp/gripper.h"
#include "tests/util/grasp_checks.h"

namespace grasp {
namespace {

constexpr double kRadius = 0.001;  // point sphere of an undownsampled cloud

// `points` plus a far patch (so normal estimation has neighbours), not downsampled.
std::unique_ptr<PreparedCloud> Cloud(const std::vector<Eigen::Vector3f>& points) {
  PointCloud cloud;
  cloud.points = points;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) cloud.points.emplace_back(0.01f * i, 0.01f * j, 0.5f);
  }
  cloud.viewpoint = Eigen::Vector3f(-1.0f, 0.0f, 0.0f);
  PreprocessOptions o;
  o.voxel_size_m = 0.0;
  absl::StatusOr<std::unique_ptr<PreparedCloud>> p = Preprocess(cloud, o);
  EXPECT_TRUE(p.ok()) << p.status();
  return p.ok() ? *std::move(p) : nullptr;
}

double Clearance(const std::vector<Eigen::Vector3f>& points, double width, double cap = 0.02) {
  const std::unique_ptr<PreparedCloud> cloud = Cloud(points);
  if (cloud == nullptr) return -1.0;
  const CollisionChecker checker(*cloud, Scene{}, GripperSpec{});
  const Grasp grasp = testutil::MakeGrasp(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), width);
  return checker.ApproachClearance(grasp, cap);
}

TEST(ApproachClearanceTest, DistanceToTheOpenedFingerInnerFace) {
  // width 60 mm -> open 80 mm, inner faces at |y| = 40 mm; the point is 8 mm inside.
  EXPECT_NEAR(Clearance({{0.0f, 0.032f, 0.0f}}, 0.06), 0.008 - kRadius, 1e-6);
  // The closing sweep (|y| in [30, 40] mm) is not the approach: a point there counts by its
  // distance to the opened finger.
  EXPECT_NEAR(Clearance({{0.0f, 0.036f, 0.0f}}, 0.06), 0.004 - kRadius, 1e-6);
}

TEST(ApproachClearanceTest, OpeningCappedAtTheGrippersMaximumLeavesLessRoom) {
  // width 80 mm -> open min(100, 85) = 85 mm, inner face at 42.5 mm: a 39 mm half-width object
  // leaves 3.5 mm, not the 10 mm the opening would give below the cap.
  EXPECT_NEAR(Clearance({{0.0f, 0.039f, 0.0f}}, 0.08), 0.0035 - kRadius, 1e-6);
}

TEST(ApproachClearanceTest, NearestOfPalmFingerTipAndCorner) {
  const Eigen::Vector3f side(0.0f, 0.032f, 0.0f);         // 8 mm from the finger
  const Eigen::Vector3f palm(-0.017f, 0.0f, 0.005f);      // 3 mm in front of the palm
  const Eigen::Vector3f tip(0.030f, 0.046f, 0.0f);        // 10 mm past the fingertip
  const Eigen::Vector3f corner(0.023f, 0.053f, 0.0f);     // 3 mm past the tip and the outer face
  EXPECT_NEAR(Clearance({side, palm}, 0.06), 0.003 - kRadius, 1e-6);
  EXPECT_NEAR(Clearance({tip}, 0.06), 0.010 - kRadius, 1e-6);
  EXPECT_NEAR(Clearance({side, corner}, 0.06), std::sqrt(2.0) * 0.003 - kRadius, 1e-6);
}

TEST(ApproachClearanceTest, CappedWhenNothingIsNearAndZeroOnContact) {
  EXPECT_DOUBLE_EQ(Clearance({}, 0.06), 0.02);
  EXPECT_DOUBLE_EQ(Clearance({{0.0f, 0.032f, 0.0f}}, 0.06, /*cap=*/0.005), 0.005);
  EXPECT_DOUBLE_EQ(Clearance({{0.0f, 0.045f, 0.0f}}, 0.06), 0.0);          // inside the finger
  EXPECT_DOUBLE_EQ(Clearance({{0.0f, 0.0405f, 0.0f}}, 0.06), 0.0);         // sphere touches it
}

}  // namespace
}  // namespace grasp
