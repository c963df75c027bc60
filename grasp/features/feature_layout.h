#pragma once
// Column layout of the task feature vector (paper 002 §2.2): 104 columns in 12 named groups.
//
//   offset size group                    columns
//        0    3 shape_primitives         sphere, cylinder, cuboid fit scores in (0, 1]      (global)
//        3    2 elongatedness            middle/major, minor/major extent ratios in [0, 1]  (global)
//        5    1 relative_free_volume     object (convex-hull) volume inside the closing box / object volume
//        6    3 relative_grasp_position  grasp centre along the major/middle/minor axis, 0..1 over the extent
//        9    3 openings                 present {0,1}, angle [rad], signed relative distance
//       12   30 fpfh_bow                 count-normalized histogram over 30 FPFH words      (histogram)
//       42   11 intensity_hist           CNH of point intensity                            (histogram)
//       53   11 gradient1_hist           CNH of 1st-order image-gradient magnitude          (histogram)
//       64   11 gradient2_hist           CNH of 2nd-order image-gradient magnitude          (histogram)
//       75   11 gradient3_hist           CNH of 3rd-order image-gradient magnitude          (histogram)
//       86   15 colour_cnh               CNH of the 15-colour CIELab chart                  (histogram)
//      101    3 colour_uniformity        entropy, mean, variance of colour_cnh
//
// The paper's vector is 104-dimensional too; its exact split is not given, so this one is ours.
// A count-normalized histogram (CNH) over an empty set of points is all zeros ("no evidence"):
// that is also the documented neutral value of every rgb-derived group when the cloud has no rgb.

namespace grasp {
namespace layout {

inline constexpr int kShapePrimitives = 0, kShapePrimitivesSize = 3;
inline constexpr int kElongatedness = 3, kElongatednessSize = 2;
inline constexpr int kFreeVolume = 5, kFreeVolumeSize = 1;
inline constexpr int kGraspPosition = 6, kGraspPositionSize = 3;
inline constexpr int kOpenings = 9, kOpeningsSize = 3;
inline constexpr int kFpfhBow = 12, kFpfhWords = 30;
inline constexpr int kIntensityHist = 42, kImageHistBins = 11;
inline constexpr int kGradient1Hist = 53, kGradient2Hist = 64, kGradient3Hist = 75;
inline constexpr int kColourCnh = 86, kColourChartSize = 15;
inline constexpr int kColourUniformity = 101, kColourUniformitySize = 3;
inline constexpr int kNumFeatures = 104;

static_assert(kColourUniformity + kColourUniformitySize == kNumFeatures, "layout must be contiguous");

}  // namespace layout
}  // namespace grasp
