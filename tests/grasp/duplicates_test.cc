// Duplicate candidates (grasp/synthesis/duplicates.h) against closed forms: the rotation angle of
// a frame turned by theta about one of its axes is theta, and the jaws' half-turn symmetry about
// the approach maps theta to pi - theta for turns about the approach.

#include "grasp/synthesis/duplicates.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "tests/util/grasp_checks.h"

namespace grasp {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

Grasp Base() {
  return testutil::MakeGrasp(Eigen::Vector3d(0.1, -0.05, 0.3), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, -1), 0.04);
}

// `g` with its frame turned by `angle` about its own column `column` (0 closing, 1 axis, 2 approach).
Grasp Turned(const Grasp& g, int column, double angle) {
  Grasp out = g;
  out.rotation = g.rotation * Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(column)).toRotationMatrix();
  return out;
}

TEST(DuplicatesTest, RotationAngleIsTheTurnAndAHalfTurnAboutTheApproachIsNoTurn) {
  const Grasp a = Base();
  EXPECT_NEAR(SymmetricRotationAngle(a, a), 0.0, 1e-7);
  for (double deg : {3.0, 20.0, 60.0}) {
    SCOPED_TRACE(deg);
    EXPECT_NEAR(SymmetricRotationAngle(a, Turned(a, 0, deg * kDeg)), deg * kDeg, 1e-9);  // about closing
    EXPECT_NEAR(SymmetricRotationAngle(a, Turned(a, 1, deg * kDeg)), deg * kDeg, 1e-9);  // about the axis
    // About the approach: theta and pi - theta are the same jaws.
    EXPECT_NEAR(SymmetricRotationAngle(a, Turned(a, 2, deg * kDeg)), deg * kDeg, 1e-9);
    EXPECT_NEAR(SymmetricRotationAngle(a, Turned(a, 2, kPi - deg * kDeg)), deg * kDeg, 1e-9);
  }
  // Reversed closing and axis: the same grasp.
  EXPECT_NEAR(SymmetricRotationAngle(a, Turned(a, 2, kPi)), 0.0, 1e-7);
  EXPECT_TRUE(AreDuplicates(a, Turned(a, 2, kPi), DuplicateTolerance{}));
  // A half turn about the closing direction approaches from the other side: not the same.
  EXPECT_NEAR(SymmetricRotationAngle(a, Turned(a, 0, kPi)), kPi, 1e-7);
}

TEST(DuplicatesTest, EachToleranceDecidesAtItsBound) {
  const DuplicateTolerance t;  // 2 mm, 5 degrees, 2 mm
  const Grasp a = Base();
  auto moved = [&](const Eigen::Vector3d& d) {
    Grasp b = a;
    b.position += d;
    return b;
  };
  // 1.1 mm along each axis is 1.91 mm away, 1.2 mm is 2.08 mm.
  EXPECT_TRUE(AreDuplicates(a, moved(Eigen::Vector3d(0.0011, 0.0011, 0.0011)), t));
  EXPECT_FALSE(AreDuplicates(a, moved(Eigen::Vector3d(0.0012, 0.0012, 0.0012)), t));
  for (int column : {0, 1, 2}) {
    SCOPED_TRACE(column);
    EXPECT_TRUE(AreDuplicates(a, Turned(a, column, 4.9 * kDeg), t));
    EXPECT_FALSE(AreDuplicates(a, Turned(a, column, 5.1 * kDeg), t));
  }
  Grasp wider = a;
  wider.width_m += 0.0019;
  EXPECT_TRUE(AreDuplicates(a, wider, t));
  wider.width_m += 0.0002;
  EXPECT_FALSE(AreDuplicates(a, wider, t));
  // Symmetric in its arguments.
  EXPECT_FALSE(AreDuplicates(wider, a, t));

  DuplicateTolerance off;
  off.angle_rad = -1.0;
  EXPECT_FALSE(off.enabled());
  EXPECT_FALSE(AreDuplicates(a, a, off));
}

// Greedy suppression in the given order: an entry goes when it duplicates one kept before it,
// so the better-ranked copy stays, and a chain a ~ b ~ c with a !~ c keeps a and c.
TEST(DuplicatesTest, KeepDistinctKeepsTheFirstOfEachGroupInOrder) {
  const Grasp a = Base();
  std::vector<Grasp> grasps = {a, a, Turned(a, 2, kPi), a, a};
  grasps[1].position.x() += 0.05;                  // distinct
  grasps[3].position.x() += 0.0015;                // duplicate of 0 (1.5 mm)
  grasps[4].position.x() += 0.003;                 // 3 mm from 0, 1.5 mm from 3
  const std::vector<std::size_t> kept = KeepDistinct(grasps, {3, 2, 1, 0, 4}, DuplicateTolerance{});
  // 3 first; 2 (= 0 turned half about its approach) is 1.5 mm from 3: dropped; 1 kept; 0 dropped (3);
  // 4 is 1.5 mm from 3: dropped.
  EXPECT_EQ(kept, (std::vector<std::size_t>{3, 1}));
  const std::vector<std::size_t> from_zero = KeepDistinct(grasps, {0, 1, 2, 3, 4}, DuplicateTolerance{});
  EXPECT_EQ(from_zero, (std::vector<std::size_t>{0, 1, 4}));  // 4 is 3 mm from 0, and 3 was dropped
  DuplicateTolerance off;
  off.position_m = -1.0;
  EXPECT_EQ(KeepDistinct(grasps, {4, 3, 2, 1, 0}, off), (std::vector<std::size_t>{4, 3, 2, 1, 0}));
}

// The position grid of KeepDistinct changes nothing: the same result as comparing each entry with
// every grasp kept before it, on seeded clusters of near-identical grasps straddling cell borders.
TEST(DuplicatesTest, KeepDistinctMatchesTheAllPairsScan) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Grasp> grasps;
  for (int c = 0; c < 40; ++c) {
    const Eigen::Vector3d centre(0.01 * u(rng), 0.01 * u(rng), 0.3 + 0.01 * u(rng));
    const Grasp base = Turned(Base(), 1, u(rng));
    for (int k = 0; k < 12; ++k) {
      Grasp g = Turned(base, k % 3, 6.0 * kDeg * u(rng));
      g.position = centre + 0.0025 * Eigen::Vector3d(u(rng), u(rng), u(rng));
      g.width_m += 0.002 * u(rng);
      grasps.push_back(g);
    }
  }
  std::vector<std::size_t> order(grasps.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = (i * 97) % order.size();  // 97 coprime to 480
  const DuplicateTolerance t;
  std::vector<std::size_t> brute;
  for (std::size_t i : order) {
    bool duplicate = false;
    for (std::size_t k : brute) duplicate = duplicate || AreDuplicates(grasps[k], grasps[i], t);
    if (!duplicate) brute.push_back(i);
  }
  const std::vector<std::size_t> kept = KeepDistinct(grasps, order, t);
  EXPECT_EQ(kept, brute);
  EXPECT_LT(kept.size(), grasps.size());  // the clusters do hold duplicates
  EXPECT_GT(kept.size(), 40u);            // and more than one grasp per cluster
}

// Positions far outside any cell range (a client's cloud may sit anywhere) are clamped into the
// grid: still compared exactly, no overflow (the ASan/UBSan build runs this too).
TEST(DuplicatesTest, FarAwayGraspsAreStillComparedExactly) {
  Grasp far = Base();
  far.position = Eigen::Vector3d(1e300, -1e300, 3e18);
  Grasp other = far;
  other.position.x() = -1e300;
  const std::vector<Grasp> grasps = {far, far, other};
  EXPECT_EQ(KeepDistinct(grasps, {0, 1, 2}, DuplicateTolerance{}), (std::vector<std::size_t>{0, 2}));
}

}  // namespace
}  // namespace grasp
