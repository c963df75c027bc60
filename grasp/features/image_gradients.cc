#include "grasp/features/image_gradients.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace grasp {
namespace {

constexpr int kMaxImageSide = 256;
constexpr int kBorder = 3;

float MaxKernelResponse(int order, int ksize) {
  cv::Mat kx, ky;
  cv::getDerivKernels(kx, ky, order, 0, ksize, /*normalize=*/false, CV_32F);
  // 2-D kernel = ky (smoothing, positive) (x) kx (derivative): its positive taps sum to
  // sum(kx > 0) * sum(ky).
  float pos = 0.0f, smooth = 0.0f;
  for (int i = 0; i < kx.rows * kx.cols; ++i) pos += std::max(0.0f, kx.at<float>(i));
  for (int i = 0; i < ky.rows * ky.cols; ++i) smooth += ky.at<float>(i);
  return pos * smooth;
}

}  // namespace

int IntensityBin(float intensity) {
  return std::clamp(static_cast<int>(intensity * kImageHistogramBins), 0, kImageHistogramBins - 1);
}

int GradientBin(float gradient) {
  return std::clamp(static_cast<int>(std::sqrt(std::max(0.0f, gradient)) * kImageHistogramBins), 0,
                    kImageHistogramBins - 1);
}

bool ComputePointImageValues(const PointCloud& cloud, double voxel_size_m, PointImageValues* out) {
  if (!cloud.has_rgb() || cloud.empty()) return false;
  const std::size_t n = cloud.size();
  out->intensity.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& c = cloud.rgb[i];
    out->intensity[i] = (0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2]) / 255.0f;
  }
  for (auto& g : out->gradient) g.assign(n, 0.0f);

  // Virtual camera at the viewpoint v looking at the centroid: forward f, image axes u, w.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) centroid += p.cast<double>();
  centroid /= static_cast<double>(n);
  const Eigen::Vector3d v = cloud.viewpoint.cast<double>();
  Eigen::Vector3d f = centroid - v;
  const double depth_c = f.norm();
  f = depth_c > 1e-6 ? Eigen::Vector3d(f / depth_c) : Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d helper = std::abs(f.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d u = helper.cross(f).normalized();
  const Eigen::Vector3d w = f.cross(u);

  // Normalized image coordinates (x, y) = (rel.u, rel.w) / (rel.f).
  std::vector<Eigen::Vector2d> xy(n);
  std::vector<double> depth(n);
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300, mean_intensity = 0.0;
  std::size_t visible = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d rel = cloud.points[i].cast<double>() - v;
    depth[i] = rel.dot(f);
    if (depth[i] <= 1e-6) continue;
    xy[i] = {rel.dot(u) / depth[i], rel.dot(w) / depth[i]};
    xmin = std::min(xmin, xy[i].x());
    xmax = std::max(xmax, xy[i].x());
    ymin = std::min(ymin, xy[i].y());
    ymax = std::max(ymax, xy[i].y());
    mean_intensity += out->intensity[i];
    ++visible;
  }
  if (visible == 0) return true;  // nothing in front of the camera: gradients stay 0
  mean_intensity /= static_cast<double>(visible);

  // Pixel pitch (angle) = 1.5 voxel at the centroid's depth, enlarged to fit kMaxImageSide.
  const double pitch_m = 1.5 * std::max(voxel_size_m, 1e-3);
  double pitch = pitch_m / std::max(depth_c, 1e-3);
  const double span = std::max(xmax - xmin, ymax - ymin);
  pitch = std::max(pitch, span / (kMaxImageSide - 2 * kBorder - 1));
  const int width = static_cast<int>((xmax - xmin) / pitch) + 1 + 2 * kBorder;
  const int height = static_cast<int>((ymax - ymin) / pitch) + 1 + 2 * kBorder;

  cv::Mat image(height, width, CV_32F, cv::Scalar(0.0f));
  cv::Mat mask(height, width, CV_32F, cv::Scalar(0.0f));
  cv::Mat zbuf(height, width, CV_64F, cv::Scalar(std::numeric_limits<double>::max()));
  std::vector<cv::Point> pixel(n, cv::Point(-1, -1));
  for (std::size_t i = 0; i < n; ++i) {
    if (depth[i] <= 1e-6) continue;
    const int px = std::clamp(static_cast<int>((xy[i].x() - xmin) / pitch) + kBorder, 0, width - 1);
    const int py = std::clamp(static_cast<int>((xy[i].y() - ymin) / pitch) + kBorder, 0, height - 1);
    pixel[i] = {px, py};
    if (depth[i] < zbuf.at<double>(py, px)) {
      zbuf.at<double>(py, px) = depth[i];
      image.at<float>(py, px) = out->intensity[i];
      mask.at<float>(py, px) = 1.0f;
    }
  }
  // Fill holes: I = box(I M) / box(M) where M = 0 and box(M) > 0; background = mean intensity.
  cv::Mat num, den;
  cv::boxFilter(image.mul(mask), num, CV_32F, cv::Size(5, 5), cv::Point(-1, -1), /*normalize=*/false);
  cv::boxFilter(mask, den, CV_32F, cv::Size(5, 5), cv::Point(-1, -1), /*normalize=*/false);
  for (int r = 0; r < height; ++r) {
    auto* I = image.ptr<float>(r);
    const auto* M = mask.ptr<float>(r);
    const auto* N = num.ptr<float>(r);
    const auto* D = den.ptr<float>(r);
    for (int c = 0; c < width; ++c) {
      if (M[c] > 0.0f) continue;
      I[c] = D[c] > 0.0f ? N[c] / D[c] : static_cast<float>(mean_intensity);
    }
  }

  for (int order = 1; order <= 3; ++order) {
    const int ksize = order < 3 ? 3 : 5;
    cv::Mat gx, gy;
    cv::Sobel(image, gx, CV_32F, order, 0, ksize, 1.0, 0.0, cv::BORDER_REPLICATE);
    cv::Sobel(image, gy, CV_32F, 0, order, ksize, 1.0, 0.0, cv::BORDER_REPLICATE);
    const float scale = 1.0f / (std::sqrt(2.0f) * MaxKernelResponse(order, ksize));
    auto& g = out->gradient[order - 1];
    for (std::size_t i = 0; i < n; ++i) {
      if (pixel[i].x < 0) continue;
      const float a = gx.at<float>(pixel[i]), b = gy.at<float>(pixel[i]);
      g[i] = std::min(1.0f, std::sqrt(a * a + b * b) * scale);
    }
  }
  return true;
}

}  // namespace grasp
