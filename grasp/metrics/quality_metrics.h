#pragma once
// The 12 grasp-quality metrics of paper 003 (grasp-quality-gp-classification) Table 4.1,
// adapted to a parallel-jaw gripper from the contacts found by closing the jaws on the cloud.
// Formulas: ../shared/notes/ode-shake-test.md "Metric formulas".

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "grasp/cloud/prepared_cloud.h"
#include "grasp/types.h"

namespace grasp {

struct MetricOptions {
  double friction_coefficient = 0.5;   ///< mu for friction cones
  int friction_cone_edges = 8;         ///< m
  bool compute_hull_metrics = true;    ///< epsilon and wrench-space volume (qhull; costly)
};

/// Contacts found by closing the jaws of `grasp` on the cloud.
struct JawContacts {
  std::vector<Eigen::Vector3d> left_points, right_points;     ///< contact points in C
  std::vector<Eigen::Vector3d> left_normals, right_normals;   ///< inward surface normals in C
  double contact_width_m = 0.0;   ///< distance between the pads once closed on the points
  bool has_contact = false;       ///< both pads touched something
};

JawContacts FindJawContacts(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec);

/// Names in Table 4.1 order: point_arrangement, triangle_size, finger_extension, finger_spread,
/// finger_limit, grasp_energy, parallel_symmetry, skewness, volume_enclosed, wrench_space_volume,
/// perpendicular_symmetry, epsilon.
const std::vector<std::string>& QualityMetricNames();

/// One row per grasp, 12 columns.
absl::StatusOr<Eigen::MatrixXd> ComputeQualityMetrics(const PreparedCloud& cloud,
                                                      const std::vector<Grasp>& grasps,
                                                      const GripperSpec& spec,
                                                      const MetricOptions& options);

}  // namespace grasp
