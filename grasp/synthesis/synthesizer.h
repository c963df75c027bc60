#pragma once
// Candidate synthesis of paper 002 §2.3: slice the cloud with a plane through a sampled point,
// approach orthogonal to the plane, width = minimum point spread of the two in-plane directions,
// random height (depth along the approach). Deterministic for a given seed.

#include <cstdint>
#include <vector>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/types.h"

namespace grasp {

struct SynthesisOptions {
  int num_candidates = 500;          ///< planes sampled (one candidate per plane at most)
  std::uint64_t seed = 0;
  double slice_thickness_m = 0.0;    ///< <= 0: 1.5 x voxel size
  double width_margin_m = 0.01;      ///< added to the measured spread before closing
};

/// Candidates in C. Their `id`s are 0..n-1 in generation order.
std::vector<Grasp> SynthesizeGrasps(const PreparedCloud& cloud, const GripperSpec& spec,
                                    const SynthesisOptions& options);

}  // namespace grasp
