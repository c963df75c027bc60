#include "grasp/features/image_gradients.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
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

  // Virtual camera looking from the viewpoint v at the centroid c: forward f, image axes u, w.
  // Orthographic (the object is small against its distance from the sensor, so this differs
  // from the perspective view by a few per cent). A viewpoint inside the object's bounding box
  // (a merged or synthetic cloud) says nothing about a view: then look along the minor
  // principal axis of the points.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) centroid += p.cast<double>();
  centroid /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : cloud.points) {
    const Eigen::Vector3d d = p.cast<double>() - centroid;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);  // ascending: col(0) = minor axis
  const Eigen::Matrix3d R_CO = eig.eigenvectors();
  const Eigen::Vector3d v = cloud.viewpoint.cast<double>();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const auto& p : cloud.points) {
    const Eigen::Vector3d q = R_CO.transpose() * (p.cast<double>() - centroid);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const Eigen::Vector3d v_O = R_CO.transpose() * (v - centroid);
  const bool viewpoint_inside = (v_O.array() >= lo.array()).all() && (v_O.array() <= hi.array()).all();
  Eigen::Vector3d f = centroid - v;
  f = (viewpoint_inside || f.norm() < 1e-9) ? Eigen::Vector3d(R_CO.col(0)) : Eigen::Vector3d(f.normalized());
  const Eigen::Vector3d helper = std::abs(f.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d u = helper.cross(f).normalized();
  const Eigen::Vector3d w = f.cross(u);

  // Image coordinates (x, y) = (rel.u, rel.w), depth = rel.f, rel = p - c.
  std::vector<Eigen::Vector2d> xy(n);
  std::vector<double> depth(n);
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300, mean_intensity = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d rel = cloud.points[i].cast<double>() - centroid;
    depth[i] = rel.dot(f);
    xy[i] = {rel.dot(u), rel.dot(w)};
    xmin = std::min(xmin, xy[i].x());
    xmax = std::max(xmax, xy[i].x());
    ymin = std::min(ymin, xy[i].y());
    ymax = std::max(ymax, xy[i].y());
    mean_intensity += out->intensity[i];
  }
  mean_intensity /= static_cast<double>(n);

  // Pixel pitch = 1.5 voxel, enlarged so the image is at most kMaxImageSide a side.
  double pitch = 1.5 * std::max(voxel_size_m, 1e-3);
  const double span = std::max(xmax - xmin, ymax - ymin);
  pitch = std::max(pitch, span / (kMaxImageSide - 2 * kBorder - 1));
  const int width = static_cast<int>((xmax - xmin) / pitch) + 1 + 2 * kBorder;
  const int height = static_cast<int>((ymax - ymin) / pitch) + 1 + 2 * kBorder;

  cv::Mat image(height, width, CV_32F, cv::Scalar(0.0f));
  cv::Mat mask(height, width, CV_32F, cv::Scalar(0.0f));
  cv::Mat zbuf(height, width, CV_64F, cv::Scalar(std::numeric_limits<double>::max()));
  std::vector<cv::Point> pixel(n, cv::Point(-1, -1));
  for (std::size_t i = 0; i < n; ++i) {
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
