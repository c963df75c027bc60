#pragma once
// Candidate synthesis of paper 002 §2.3: slice the cloud with a plane through a sampled point,
// approach orthogonal to the plane, width = minimum point spread of the two in-plane directions,
// random height (depth along the approach). Deterministic for a given seed.
//
// Construction (details and rationale in synthesizer.cc):
//   - sample point p with normal n; random tangent t (angle uniform in [0, pi));
//   - slicing plane through p spanned by n and t, plane normal m = n x t (so the plane cuts
//     across the object's body: for a cylinder or sphere it contains a diameter);
//   - slab = points within slice_thickness/2 of the plane and within max_width (+ finger width)
//     of p; closing = the in-plane direction of minimum width of the slab (rotating calipers on
//     its 2-D convex hull), axis = the orthogonal in-plane direction, approach = +-m;
//   - width = slab extent along closing + width_margin; position = centre of the slab's extent
//     along closing and axis, shifted along the approach by the random height.

#include <cstdint>
#include <optional>
#include <vector>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/types.h"

namespace grasp {

struct SynthesisOptions {
  int num_candidates = 500;          ///< planes sampled (one candidate per plane at most)
  std::uint64_t seed = 0;
  double slice_thickness_m = 0.0;    ///< <= 0: 1.5 x voxel size (4.5 mm if the cloud was not downsampled)
  double width_margin_m = 0.01;      ///< added to the measured spread before closing
  int num_threads = 1;               ///< > 1 splits the candidates over that many threads (same output)
  /// Share of candidates sliced by the tangent plane at the sample (approach = -normal; see
  /// synthesizer.cc), the rest by cross-section planes that contain the normal. 0 = paper-only.
  double tangent_fraction = 0.25;
  /// Index of the first sampled plane: the output holds candidates first_index ..
  /// first_index + num_candidates - 1 (PlanGrasps' further rounds continue the sequence).
  std::uint32_t first_index = 0;
  /// The surface the object rests on (a table), free side n.x + d > 0; PlanGrasps sets it from
  /// Scene::table when level_to_table. When set, a candidate that would close within 45 degrees of
  /// the plane normal, or approach within 45 degrees of straight down, and whose palm or fingers
  /// reach below support_clearance_m above the plane, is rebuilt as a top-down candidate at the
  /// same sample (synthesizer.cc, "Levelling"). Unset: paper 002 §2.3 as above.
  std::optional<Plane> support_plane;
  double support_clearance_m = 0.002;  ///< fingertips of a levelled candidate stay this far above the plane
};

/// What synthesis dropped (each sampled plane yields one candidate or one drop).
struct SynthesisStats {
  std::size_t sampled = 0;
  std::size_t too_wide = 0;     ///< width + margin > spec.max_width_m
  std::size_t degenerate = 0;   ///< fewer than 3 points in the slab
  std::size_t levelled = 0;     ///< candidates rebuilt top-down on support_plane (among the output)
};

/// Candidates in C. A candidate's `id` is the index of its sampled plane (first_index + 0..num_candidates-1),
/// so it does not depend on which other planes were dropped; ids are increasing in the output.
/// Candidate i depends only on (seed, i) and the cloud, not on num_candidates.
std::vector<Grasp> SynthesizeGrasps(const PreparedCloud& cloud, const GripperSpec& spec,
                                    const SynthesisOptions& options, SynthesisStats* stats = nullptr);

/// The slice thickness SynthesizeGrasps uses for `cloud` (resolves the <= 0 default).
double EffectiveSliceThickness(const PreparedCloud& cloud, const SynthesisOptions& options);

/// How one candidate was built (tests, debugging, visualisation).
struct SliceInfo {
  enum class Outcome { kGrasp, kTooWide, kDegenerate };
  Outcome outcome = Outcome::kDegenerate;
  std::uint32_t sample = 0;                              ///< sampled point (index into cloud.cloud.points)
  Eigen::Vector3d plane_normal = Eigen::Vector3d::Zero();  ///< m = n x t (tangent slice: m = n); the plane passes through the sample
  std::size_t slab_points = 0;
  double height_m = 0.0;        ///< how far the fingertips reach past the slicing plane
  double spread_m = 0.0;        ///< slab extent along closing (width before the margin)
  bool levelled = false;        ///< rebuilt top-down on SynthesisOptions::support_plane
};

/// Candidate `i` alone (what SynthesizeGrasps computes for index i); nullopt when dropped.
/// @pre cloud has normals and a tree.
std::optional<Grasp> SynthesizeCandidate(const PreparedCloud& cloud, const GripperSpec& spec,
                                         const SynthesisOptions& options, std::uint32_t i, SliceInfo* info = nullptr);

}  // namespace grasp
