#pragma once
// Intensity and gradient filters of paper 002 §2.2 ("gradient filters of first, second and third
// order over the 2D window containing the object ... and the intensity values").
//
// The prepared cloud is voxel-downsampled, so its organized structure (if any) is gone; the 2-D
// window is rebuilt by projecting the points orthographically along the direction from the
// cloud's viewpoint to the object centroid (along the minor principal axis when the viewpoint
// lies inside the object's bounding box). Pixel pitch = 1.5 voxel (at most 256 pixels a side);
// each pixel takes the intensity of its nearest point (z-buffer);
// empty pixels inside the object are filled by a 5x5 normalized box filter, the background by
// the object's mean intensity (so the silhouette does not dominate the gradients).
// Intensity = (0.299 R + 0.587 G + 0.114 B) / 255 in [0, 1] (the point's own colour).
// Gradient of order k (k = 1, 2: 3x3 Sobel, k = 3: 5x5 Sobel, OpenCV):
//   g_k = sqrt(Gx^2 + Gy^2) / (sqrt(2) S_k) in [0, 1],  Gx = d^k I / dx^k, Gy = d^k I / dy^k,
//   S_k = the largest response of the kernel to an image in [0, 1] (sum of its positive taps),
// read at the point's pixel (occluded points read the surface in front of them).
// Histogram bins (11 each): intensity on [0, 1]; gradients on sqrt(g_k) in [0, 1] (most
// magnitudes are small; the square root spreads them over the bins).

#include <array>
#include <vector>

#include "grasp/types.h"

namespace grasp {

inline constexpr int kImageHistogramBins = 11;

struct PointImageValues {
  std::vector<float> intensity;                 ///< per point, [0, 1]
  std::array<std::vector<float>, 3> gradient;   ///< per point, orders 1..3, [0, 1]
};

/// False (and `out` untouched) when the cloud has no rgb.
bool ComputePointImageValues(const PointCloud& cloud, double voxel_size_m, PointImageValues* out);

int IntensityBin(float intensity);
int GradientBin(float gradient);

}  // namespace grasp
