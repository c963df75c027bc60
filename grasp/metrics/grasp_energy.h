#pragma once
// Grasp energy (GraspIt's contact energy; ode-shake-test.md "Metric formulas"), two-jaw form:
//   E = (1/N) sum_i ( |d_i| + 50 (1 - n_i . d_i / |d_i|) ),
// over N = 18 samples, a 3 x 3 grid on each pad face at its closed position (cell centres of the
// finger_width x finger_length face); n_i = the pad's inward normal (+closing for the left pad,
// -closing for the right); d_i = the vector from the sample to the object surface. |d_i| is in
// millimetres, GraspIt's unit, so the weight 50 keeps its meaning. The surface near a sample is
// the nearest point q with normal m: if the sample lies over it (tangential offset <= one voxel,
// at least 1.5 mm) d = ((q - s).m) m (point-to-plane), else d = q - s. A sample on the surface
// (|d| < 0.1 mm) contributes only |d|. Lower is better; 0 = both pads flush with the surface.

#include <cstdint>
#include <vector>

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/types.h"

namespace grasp {

struct EnergyScratch {
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
};

/// left_pad_m / right_pad_m: pad face positions along closing relative to the grasp centre.
double GraspEnergy(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec, double left_pad_m,
                   double right_pad_m, EnergyScratch* scratch);

}  // namespace grasp
