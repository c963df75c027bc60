#include "tests/util/grasp_checks.h"

#include <algorithm>
#include <cmath>

namespace grasp::testutil {

std::size_t PointsInsideGripper(const std::vector<Eigen::Vector3f>& points, const Grasp& grasp,
                                const GripperSpec& spec) {
  const GripperBoxes b = MakeGripperBoxes(grasp, spec);
  std::size_t n = 0;
  for (const auto& p : points) {
    const Eigen::Vector3d q = p.cast<double>();
    n += BoxContains(b.palm, q) || BoxContains(b.left_finger, q) || BoxContains(b.right_finger, q);
  }
  return n;
}

std::size_t PointsOnApproach(const std::vector<Eigen::Vector3f>& points, const Grasp& grasp, const GripperSpec& spec,
                             double open_clearance_m, int steps) {
  const double open = std::max(grasp.width_m, std::min(grasp.width_m + 2 * open_clearance_m, spec.max_width_m));
  std::vector<GripperBoxes> poses;
  for (int i = 0; i <= steps; ++i) {
    Grasp g = grasp;
    g.width_m = open;
    g.position = grasp.position - grasp.approach() * (spec.pre_grasp_distance_m * i / steps);
    poses.push_back(MakeGripperBoxes(g, spec));
    g = grasp;
    g.width_m = grasp.width_m + (open - grasp.width_m) * i / steps;
    poses.push_back(MakeGripperBoxes(g, spec));
  }
  std::size_t n = 0;
  for (const auto& p : points) {
    const Eigen::Vector3d q = p.cast<double>();
    for (const GripperBoxes& b : poses) {
      if (BoxContains(b.palm, q) || BoxContains(b.left_finger, q) || BoxContains(b.right_finger, q)) {
        ++n;
        break;
      }
    }
  }
  return n;
}

std::size_t PointsInClosingRegion(const std::vector<Eigen::Vector3f>& points, const Grasp& grasp,
                                  const GripperSpec& spec) {
  const GripperBoxes b = MakeGripperBoxes(grasp, spec);
  std::size_t n = 0;
  for (const auto& p : points) n += BoxContains(b.closing_region, p.cast<double>());
  return n;
}

double BoxWidthAlong(const Eigen::Vector3d& size, const Eigen::Matrix3d& R, const Eigen::Vector3d& c) {
  double w = 0;
  for (int k = 0; k < 3; ++k) w += size[k] * std::abs(c.dot(R.col(k)));
  return w;
}

double CylinderWidthAlong(double radius, double height, const Eigen::Vector3d& axis, const Eigen::Vector3d& c) {
  const double ca = std::abs(c.dot(axis));
  return 2.0 * radius * std::sqrt(std::max(0.0, 1.0 - ca * ca)) + height * ca;
}

Grasp MakeGrasp(const Eigen::Vector3d& position, const Eigen::Vector3d& closing, const Eigen::Vector3d& approach,
                double width) {
  Grasp g;
  g.position = position;
  g.rotation.col(0) = closing.normalized();
  g.rotation.col(2) = approach.normalized();
  g.rotation.col(1) = g.rotation.col(2).cross(g.rotation.col(0));
  g.width_m = width;
  return g;
}

}  // namespace grasp::testutil
