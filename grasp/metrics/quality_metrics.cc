// ComputeQualityMetrics: the 12 metrics of paper 003 Table 4.1 and our two pad-contact metrics,
// two-jaw forms documented in quality_metrics.h. Per-call precomputation: rho (max point distance from the centroid).

#include "grasp/metrics/quality_metrics.h"

#include <optional>
#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "grasp/features/closing_region.h"
#include "grasp/features/object_cells.h"
#include "grasp/gripper.h"
#include "grasp/metrics/grasp_energy.h"
#include "grasp/metrics/jaw_contacts.h"
#include "grasp/metrics/wrench_space.h"

namespace grasp {
namespace {

enum Metric {
  kPointArrangement = 0,
  kTriangleSize,
  kFingerExtension,
  kFingerSpread,
  kFingerLimit,
  kGraspEnergy,
  kParallelSymmetry,
  kSkewness,
  kVolumeEnclosed,
  kWrenchSpaceVolume,
  kPerpendicularSymmetry,
  kEpsilon,
  kPadContactCos,
  kPadContactDepth,
  kNumMetrics
};

Eigen::Vector3d Mean(const std::vector<Eigen::Vector3d>& v) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (const auto& p : v) m += p;
  return v.empty() ? m : Eigen::Vector3d(m / static_cast<double>(v.size()));
}

// Up to k of `points` by farthest-point sampling, starting from the one nearest their centroid.
std::vector<int> SpreadSample(const std::vector<Eigen::Vector3d>& points, int k) {
  std::vector<int> chosen;
  if (points.empty() || k <= 0) return chosen;
  const Eigen::Vector3d m = Mean(points);
  int first = 0;
  for (int i = 1; i < static_cast<int>(points.size()); ++i) {
    if ((points[i] - m).squaredNorm() < (points[first] - m).squaredNorm()) first = i;
  }
  chosen.push_back(first);
  std::vector<double> d2(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) d2[i] = (points[i] - points[first]).squaredNorm();
  while (static_cast<int>(chosen.size()) < std::min<int>(k, static_cast<int>(points.size()))) {
    const int next = static_cast<int>(std::max_element(d2.begin(), d2.end()) - d2.begin());
    if (d2[next] <= 0.0) break;
    chosen.push_back(next);
    for (std::size_t i = 0; i < points.size(); ++i) d2[i] = std::min(d2[i], (points[i] - points[next]).squaredNorm());
  }
  return chosen;
}

// The wrench-space contacts of one pad (see MetricOptions::hull_contacts_per_pad, soft_finger).
void PadWrenchContacts(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                       const Eigen::Vector3d& closing, const GripperSpec& spec, double voxel,
                       const MetricOptions& options, std::vector<WrenchContact>* out) {
  if (points.empty()) return;
  const Eigen::Vector3d centroid = Mean(points);
  // Patch radius r = sqrt(2) * rms distance from the centroid in the pad plane (a uniform disc
  // of radius r has rms radius r / sqrt(2)), clamped to [max(voxel/2, 1 mm), half the pad].
  double sum_sq = 0.0;
  for (const auto& p : points) {
    const Eigen::Vector3d d = p - centroid;
    sum_sq += (d - d.dot(closing) * closing).squaredNorm();
  }
  const double r_lo = std::max(0.5 * voxel, 1e-3);
  const double r_hi = std::max(r_lo, 0.5 * std::min(spec.finger_width_m, spec.finger_length_m));
  const double patch_radius = std::clamp(std::sqrt(2.0 * sum_sq / points.size()), r_lo, r_hi);
  const int k = std::max(1, options.hull_contacts_per_pad);
  // gamma = (2/3) mu r; with k contacts each takes an equal share of the patch area (r / sqrt(k)).
  const double gamma =
      options.soft_finger ? (2.0 / 3.0) * options.friction_coefficient * patch_radius / std::sqrt(double(k)) : 0.0;
  if (k == 1) {
    Eigen::Vector3d n = Mean(normals);
    if (n.norm() < 1e-9) n = normals.front();
    out->push_back({centroid, n.normalized(), gamma});
    return;
  }
  for (int i : SpreadSample(points, k)) out->push_back({points[i], normals[i].normalized(), gamma});
}

}  // namespace

absl::Status MetricOptions::Validate() const {
  if (!std::isfinite(friction_coefficient) || friction_coefficient <= 0.0 || friction_coefficient > 10.0) {
    return absl::InvalidArgumentError(
        absl::StrCat("metrics.friction_coefficient must be in (0, 10], got ", friction_coefficient));
  }
  if (friction_cone_edges < 3 || friction_cone_edges > 64) {
    return absl::InvalidArgumentError(
        absl::StrCat("metrics.friction_cone_edges must be in [3, 64], got ", friction_cone_edges));
  }
  if (!std::isfinite(contact_tolerance_m) || contact_tolerance_m > 0.05) {
    return absl::InvalidArgumentError(
        absl::StrCat("metrics.contact_tolerance_m must be finite and <= 0.05, got ", contact_tolerance_m));
  }
  if (hull_contacts_per_pad < 1 || hull_contacts_per_pad > 8) {
    return absl::InvalidArgumentError(
        absl::StrCat("metrics.hull_contacts_per_pad must be in [1, 8], got ", hull_contacts_per_pad));
  }
  return absl::OkStatus();
}

const std::vector<std::string>& QualityMetricNames() {
  static const std::vector<std::string>* const kNames = new std::vector<std::string>{
      "point_arrangement", "triangle_size",  "finger_extension",    "finger_spread",
      "finger_limit",      "grasp_energy",   "parallel_symmetry",   "skewness",
      "volume_enclosed",   "wrench_space_volume", "perpendicular_symmetry", "epsilon",
      "pad_contact_cos",   "pad_contact_depth"};
  return *kNames;
}

absl::StatusOr<Eigen::MatrixXd> ComputeQualityMetrics(const PreparedCloud& prepared, const std::vector<Grasp>& grasps,
                                                      const GripperSpec& spec, const MetricOptions& options,
                                                      const ObjectCells* given_cells) {
  if (auto s = options.Validate(); !s.ok()) return s;
  if (auto s = ValidateGripperSpec(spec); !s.ok()) return s;
  for (std::size_t g = 0; g < grasps.size(); ++g) {
    if (auto s = ValidateGrasp(grasps[g]); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("grasps[", g, "]: ", s.message()));
    }
  }
  const PointCloud& cloud = prepared.cloud;
  if (cloud.empty()) return absl::InvalidArgumentError("ComputeQualityMetrics: the prepared cloud is empty");
  if (!prepared.tree) return absl::InvalidArgumentError("ComputeQualityMetrics: the prepared cloud has no kd-tree");

  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(grasps.size()), kNumMetrics);
  const ObjectFrame& frame = prepared.frame;
  const Eigen::Vector3d c = frame.centroid;
  const Eigen::Vector3d e1 = frame.axes.col(0);
  const Eigen::Vector3d L = frame.extents().cwiseAbs();
  const double half_L1 = std::max(0.5 * L[0], 1e-9);
  const double half_Lperp = std::max(0.5 * std::hypot(L[1], L[2]), 1e-9);
  // rho = max_i |p_i - c| (GraspIt's characteristic length).
  double rho = 0.0;
  for (const auto& p : cloud.points) rho = std::max(rho, (p.cast<double>() - c).norm());
  const double tolerance =
      options.contact_tolerance_m > 0.0 ? options.contact_tolerance_m : std::max(prepared.voxel_size_m, 0.002);
  const double total_voxels = static_cast<double>(cloud.size());
  const double w_max = spec.max_width_m, w_min = spec.min_width_m, l_f = spec.finger_length_m;

  std::optional<ObjectCells> own_cells;  // for the closing-region queries
  if (given_cells == nullptr) own_cells = BuildObjectCells(prepared);
  const ObjectCells& cells = given_cells != nullptr ? *given_cells : *own_cells;
  std::vector<std::uint32_t> region;
  RegionScratch scratch;
  EnergyScratch energy_scratch;
  std::vector<WrenchContact> wrench_contacts;
  for (std::size_t g = 0; g < grasps.size(); ++g) {
    const Grasp& grasp = grasps[g];
    auto row = M.row(static_cast<Eigen::Index>(g));
    const Eigen::Vector3d a = grasp.approach(), b = grasp.closing(), p = grasp.position;
    PointsInClosingRegion(prepared, grasp, spec, &region, &scratch, &cells);
    const JawContacts jc = JawContactsInRegion(prepared, grasp, spec, region, tolerance);
    const Eigen::Vector3d c_l = jc.left_points.empty() ? Eigen::Vector3d(p + jc.left_pad_m * b) : Mean(jc.left_points);
    const Eigen::Vector3d c_r = jc.right_points.empty() ? Eigen::Vector3d(p + jc.right_pad_m * b) : Mean(jc.right_points);
    const Eigen::Vector3d g_c = 0.5 * (c_l + c_r);
    const double w_c = jc.contact_width_m;

    // 0: |(c_l - c_r).a| / l_f
    row(kPointArrangement) = std::min(1.0, std::abs((c_l - c_r).dot(a)) / l_f);
    // 1: area(c_l, c_r, p_palm) / (w_max l_f / 2), p_palm = p - a l_f / 2
    const Eigen::Vector3d p_palm = p - 0.5 * l_f * a;
    const double area = 0.5 * (c_l - p_palm).cross(c_r - p_palm).norm();
    row(kTriangleSize) = std::min(1.0, area / (0.5 * w_max * l_f));
    // 2: (w - w_c) / w_max
    row(kFingerExtension) = std::clamp((grasp.width_m - w_c) / w_max, 0.0, 1.0);
    // 3: w_c / w_max
    row(kFingerSpread) = std::clamp(w_c / w_max, 0.0, 1.0);
    // 4: min(w_c - w_min, w_max - w_c) / ((w_max - w_min) / 2)
    const double half_range = 0.5 * (w_max - w_min);
    row(kFingerLimit) = half_range > 0.0 ? std::clamp(std::min(w_c - w_min, w_max - w_c) / half_range, 0.0, 1.0) : 0.0;
    // 5: GraspIt energy at the closed pads.
    row(kGraspEnergy) = GraspEnergy(prepared, grasp, spec, jc.left_pad_m, jc.right_pad_m, &energy_scratch);
    // 6: |(g - c).e1| / (L1/2)     10: |(g - c) - ((g - c).e1) e1| / (sqrt(L2^2 + L3^2)/2)
    const Eigen::Vector3d d = g_c - c;
    row(kParallelSymmetry) = std::abs(d.dot(e1)) / half_L1;
    row(kPerpendicularSymmetry) = (d - d.dot(e1) * e1).norm() / half_Lperp;
    // 7: min_j acos|a.e_j|
    double skew = 10.0;
    for (int j = 0; j < 3; ++j) skew = std::min(skew, std::acos(std::min(1.0, std::abs(a.dot(frame.axes.col(j))))));
    row(kSkewness) = skew;
    // 8: voxels in the closing box / all voxels (one point per voxel after downsampling).
    row(kVolumeEnclosed) = static_cast<double>(region.size()) / total_voxels;
    // 12, 13: the weaker pad's mean contact |n . b| and its contact depth / l_f (PadGripOf).
    const PadGrip pads = PadGripOf(jc, grasp, spec);
    row(kPadContactCos) = pads.contact_cos;
    row(kPadContactDepth) = pads.contact_depth_m / l_f;

    // 9, 11: wrench space.
    if (options.compute_hull_metrics && jc.has_contact) {
      wrench_contacts.clear();
      PadWrenchContacts(jc.left_points, jc.left_normals, b, spec, prepared.voxel_size_m, options, &wrench_contacts);
      PadWrenchContacts(jc.right_points, jc.right_normals, b, spec, prepared.voxel_size_m, options, &wrench_contacts);
      const WrenchSpaceQuality q = EvaluateWrenchHull(
          ContactWrenches(wrench_contacts, options.friction_coefficient, options.friction_cone_edges, c, rho));
      row(kWrenchSpaceVolume) = q.volume;
      row(kEpsilon) = q.epsilon;
    }
  }
  return M;
}

}  // namespace grasp
