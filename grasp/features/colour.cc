#include "grasp/features/colour.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace grasp {

std::vector<Eigen::Vector3f> RgbToLab(const std::vector<std::array<std::uint8_t, 3>>& rgb) {
  std::vector<Eigen::Vector3f> lab(rgb.size());
  if (rgb.empty()) return lab;
  // One row of float RGB pixels in [0, 1]; float input gives L in [0, 100], a, b unscaled.
  cv::Mat src(1, static_cast<int>(rgb.size()), CV_32FC3);
  auto* px = src.ptr<cv::Vec3f>(0);
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    px[i] = cv::Vec3f(rgb[i][0] / 255.0f, rgb[i][1] / 255.0f, rgb[i][2] / 255.0f);
  }
  cv::Mat dst;
  cv::cvtColor(src, dst, cv::COLOR_RGB2Lab);
  const auto* out = dst.ptr<cv::Vec3f>(0);
  for (std::size_t i = 0; i < rgb.size(); ++i) lab[i] = {out[i][0], out[i][1], out[i][2]};
  return lab;
}

namespace {

// Names and sRGB only; Lab is filled in by ColourChart().
const std::vector<ChartColour>& ColourChartSrgb() {
  static const std::vector<ChartColour>* const kSrgb = new std::vector<ChartColour>{
        {"black", {0, 0, 0}, {}},         {"dark_grey", {64, 64, 64}, {}},   {"grey", {128, 128, 128}, {}},
        {"light_grey", {192, 192, 192}, {}}, {"white", {255, 255, 255}, {}}, {"red", {200, 30, 30}, {}},
        {"orange", {240, 130, 20}, {}},   {"yellow", {240, 220, 40}, {}},    {"green", {40, 160, 60}, {}},
        {"cyan", {40, 180, 200}, {}},     {"blue", {30, 60, 200}, {}},       {"purple", {120, 50, 160}, {}},
        {"pink", {240, 140, 180}, {}},    {"brown", {120, 70, 30}, {}},      {"beige", {220, 200, 160}, {}},
  };
  return *kSrgb;
}

}  // namespace

const std::vector<ChartColour>& ColourChart() {
  static const std::vector<ChartColour>* const kChart = [] {
    auto* chart = new std::vector<ChartColour>(ColourChartSrgb());
    std::vector<std::array<std::uint8_t, 3>> srgb;
    for (const auto& c : *chart) srgb.push_back(c.srgb);
    const std::vector<Eigen::Vector3f> lab = RgbToLab(srgb);
    for (std::size_t k = 0; k < chart->size(); ++k) (*chart)[k].lab = lab[k];
    return chart;
  }();
  return *kChart;
}

const std::vector<std::string>& ColourChartNames() {
  static const std::vector<std::string>* const kNames = [] {
    auto* names = new std::vector<std::string>;
    for (const auto& c : ColourChartSrgb()) names->push_back(c.name);
    return names;
  }();
  return *kNames;
}

int QuantizeLab(const Eigen::Vector3f& lab) {
  const auto& chart = ColourChart();
  int best = 0;
  float best_d2 = std::numeric_limits<float>::max();
  for (int k = 0; k < static_cast<int>(chart.size()); ++k) {
    const float d2 = (chart[k].lab - lab).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = k;
    }
  }
  return best;
}

Eigen::Vector3d ColourUniformity(const Eigen::Matrix<double, kNumChartColours, 1>& cnh) {
  double entropy = 0.0;
  for (int k = 0; k < kNumChartColours; ++k) {
    if (cnh[k] > 0.0) entropy -= cnh[k] * std::log(cnh[k]);
  }
  // Clamp: for h = (1 - eps, ...) rounding leaves -h ln h a hair below 0.
  entropy = std::clamp(entropy / std::log(static_cast<double>(kNumChartColours)), 0.0, 1.0);
  const double mean = cnh.mean();
  const double variance = (cnh.array() - mean).square().mean();
  return {entropy, mean, variance};
}

}  // namespace grasp
