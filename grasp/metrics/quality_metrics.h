#pragma once
// The 12 grasp-quality metrics of paper 003 (grasp-quality-gp-classification) Table 4.1,
// adapted to a parallel-jaw gripper from the contacts found by closing the jaws on the cloud,
// and two of ours (12, 13) on how the pads meet those contacts.
// Formulas: ../shared/notes/ode-shake-test.md "Metric formulas".
//
// Notation: grasp frame G with closing b, axis y, approach a (columns of R_CG), centre p, opening
// w = grasp.width_m; gripper w_max, w_min, finger length l_f; object frame O with centroid c,
// principal axes e1 (major), e2, e3 and extents L1, L2, L3 along them. Contacts (FindJawContacts):
// centroids c_l, c_r of the left/right pad contacts, contact width w_c, g = (c_l + c_r) / 2.
// Without contact (empty closing region) the jaws close to w_min at p: c_l, c_r = p -+ b w_min/2.
//
//  #  name                    formula (two-jaw adaptation)                                   range
//  0  point_arrangement       |(c_l - c_r).a| / l_f: contacts off a common plane parallel to  [0, 1]
//                             the palm (0 = both at the same depth)
//  1  triangle_size           area(c_l, c_r, p_palm) / (w_max l_f / 2), p_palm = p - a l_f/2  [0, 1]
//                             (the prism of fingertips and palm, x finger width, normalized)
//  2  finger_extension        (w - w_c) / w_max: mean pad travel before contact ("flexion")   [0, 1]
//  3  finger_spread           w_c / w_max (notes)                                             [0, 1]
//  4  finger_limit            min(w_c - w_min, w_max - w_c) / ((w_max - w_min)/2): distance   [0, 1]
//                             to the nearer joint limit (0 = fully open or closed)
//  5  grasp_energy            GraspIt: mean over 3x3 samples per closed pad of                [0, inf)
//                             |d_i| [mm] + 50 (1 - n_i.d_i/|d_i|), d_i = sample -> surface,
//                             n_i = pad's inward normal (lower = pads conform to the surface)
//  6  parallel_symmetry       |(g - c).e1| / (L1/2): offset ALONG the principal axis           [0, ~1]
//  7  skewness                min_j acos|a.e_j| (notes)                                       [0, 0.955]
//  8  volume_enclosed         object voxels inside the closing box / all object voxels        [0, 1]
//  9  wrench_space_volume     6-D volume of the grasp wrench space (wrench_space.h)            [0, inf)
// 10  perpendicular_symmetry  |(g - c) - ((g - c).e1) e1| / (sqrt(L2^2 + L3^2)/2): offset      [0, ~1]
//                             ACROSS the principal axis
// 11  epsilon                 radius of the largest origin-centred ball in the GWS             [0, inf)
// 12  pad_contact_cos         min over pads of mean |n_i . b| over the pad's contacts (PadGripOf [0, 1]
//                             in jaw_contacts.h; 1 = the surface faces the pad squarely)
// 13  pad_contact_depth       min over pads of (L/2 - min_i a.(q_i - p)) / l_f: how far past   [0, 1]
//                             the fingertip edge the deepest contact lies (0 without contact)
//
// Why 12 and 13 (not in Table 4.1): in the reduced held-out evaluation of 7eb2d07 (bench/README,
// "Evaluation"), top-5 grasps whose weaker pad met the cloud at cos in [0.7, 0.95) held 98.7-99.2 %
// of their shake trials, those below 0.7 held 77 %; contact depth decided DID_NOT_CLOSE
// (grip_check.h). None of the 12 metrics of Table 4.1 sees the contact normals' angle to the pads,
// so without them the GP cannot learn it. The trainer's grouped CV chooses whether they are used
// (t-test selection, PCA components).
//
// Paper 003 Table 4.1 describes "parallel symmetry" as the distance perpendicular to the principal
// axis and "perpendicular symmetry" as the distance along it, which contradicts the names; we
// follow the notes (parallel = along e1, perpendicular = across), as the names say.
// Voxels for volume_enclosed: the prepared cloud is voxel-downsampled, so each point is one
// occupied voxel and the ratio is a point count ratio (with downsampling disabled it is the
// share of points).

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
  /// Pad contact tolerance: points within this distance of the first point a pad reaches are
  /// its contacts. <= 0: max(voxel size, 2 mm).
  double contact_tolerance_m = 0.0;
  /// Contacts per pad in the wrench space: 1 = the pad's contact centroid (a soft-finger patch),
  /// > 1 = that many contacts spread over the patch (farthest-point sampling). Hull cost grows
  /// steeply: 2 pads x 1 contact x (m + 2) = 20 wrenches take ~0.5 ms, 40 take ~2 ms.
  int hull_contacts_per_pad = 1;
  /// Soft-finger model: each contact also resists a torque about its normal up to
  /// (2/3) mu r f_n (uniformly loaded disc of radius r, the pad's patch). Without it two jaws
  /// with one contact each cannot resist a torque about the closing axis (epsilon = 0).
  bool soft_finger = true;
  /// INVALID_ARGUMENT naming the offending field.
  absl::Status Validate() const;
};

/// Contacts found by closing the jaws of `grasp` on the cloud.
struct JawContacts {
  std::vector<Eigen::Vector3d> left_points, right_points;     ///< contact points in C
  std::vector<Eigen::Vector3d> left_normals, right_normals;   ///< inward surface normals in C
  double contact_width_m = 0.0;   ///< distance between the pads once closed on the points
  bool has_contact = false;       ///< both pads touched something
  /// Pad face positions along `closing` relative to the grasp centre once closed [m]
  /// (left <= right); +-min_width/2 without contact.
  double left_pad_m = 0.0, right_pad_m = 0.0;
};

/// Closing model: the pads start at -+w/2 along `closing` and move inward until they reach the
/// first point of the closing region; a pad's contacts are the region points within
/// `contact_tolerance_m` of where it stopped. Inward normals: the cloud normal flipped to point
/// away from the pad that touches it (a pad can only touch a surface facing it), or +-closing
/// when the cloud has no normals. Partial clouds: a single visible surface is pinched from both
/// sides (contact width ~ 0, which finger_spread exposes).
JawContacts FindJawContacts(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec,
                            double contact_tolerance_m);
/// As above with the default tolerance max(voxel size, 2 mm).
JawContacts FindJawContacts(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec);

/// Names in Table 4.1 order: point_arrangement, triangle_size, finger_extension, finger_spread,
/// finger_limit, grasp_energy, parallel_symmetry, skewness, volume_enclosed, wrench_space_volume,
/// perpendicular_symmetry, epsilon; then pad_contact_cos, pad_contact_depth.
const std::vector<std::string>& QualityMetricNames();

/// One row per grasp, 14 columns. Epsilon and wrench-space volume are 0 when
/// !options.compute_hull_metrics, when a pad has no contact, or when the wrenches span < 6 dims.
struct ObjectCells;

/// `cells`: BuildObjectCells(cloud) when the caller already has it; null = built here.
absl::StatusOr<Eigen::MatrixXd> ComputeQualityMetrics(const PreparedCloud& cloud,
                                                      const std::vector<Grasp>& grasps,
                                                      const GripperSpec& spec,
                                                      const MetricOptions& options,
                                                      const ObjectCells* cells = nullptr);

}  // namespace grasp
