#pragma once
// Colour quantization and colour uniformity of paper 002 §2.2.
//
// Each point's 8-bit sRGB colour is converted to CIELab with OpenCV (cv::cvtColor,
// COLOR_RGB2Lab on float RGB in [0, 1]: L in [0, 100], a and b roughly [-128, 127], D65) and
// assigned the nearest of 15 chart colours (CIE76 distance, |Lab - Lab_k|). The paper segments the
// image first ([17]) and quantizes each segment; we quantize per point (the points are already
// voxel-averaged), which is the same for uniformly coloured patches.
//
// The chart (name: sRGB): black 0,0,0; dark_grey 64,64,64; grey 128,128,128; light_grey
// 192,192,192; white 255,255,255; red 200,30,30; orange 240,130,20; yellow 240,220,40;
// green 40,160,60; cyan 40,180,200; blue 30,60,200; purple 120,50,160; pink 240,140,180;
// brown 120,70,30; beige 220,200,160. Lab values are computed from these with OpenCV at first use.
//
// Colour uniformity, literally "the entropy, mean and variance of the CNH": for the 15-bin CNH
// h (sum 1) of a grasp's points,
//   entropy  = -sum_k h_k ln h_k / ln 15   in [0, 1]   (0: one colour),
//   mean     = (1/15) sum_k h_k            = 1/15 when the region has colour, 0 otherwise,
//   variance = (1/15) sum_k (h_k - mean)^2 in [0, 14/225] (largest for one colour).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace grasp {

inline constexpr int kNumChartColours = 15;

struct ChartColour {
  std::string name;
  std::array<std::uint8_t, 3> srgb;
  Eigen::Vector3f lab;
};

/// The 15 chart colours, in CNH bin order. The first call runs OpenCV's Lab conversion, whose
/// one-time table set-up costs ~100 ms: servers should warm it up (any ComputeFeatures call on
/// a cloud with rgb, or this function) before taking traffic.
const std::vector<ChartColour>& ColourChart();

/// The chart colour names alone (no OpenCV set-up), in CNH bin order.
const std::vector<std::string>& ColourChartNames();

/// CIELab of 8-bit sRGB colours (OpenCV).
std::vector<Eigen::Vector3f> RgbToLab(const std::vector<std::array<std::uint8_t, 3>>& rgb);

/// Nearest chart colour (CIE76) of a Lab colour; ties -> lowest index.
int QuantizeLab(const Eigen::Vector3f& lab);

/// Entropy, mean and variance of a 15-bin CNH (see above).
Eigen::Vector3d ColourUniformity(const Eigen::Matrix<double, kNumChartColours, 1>& cnh);

}  // namespace grasp
