#include "client/report_plots.h"

#include <algorithm>
#include <numeric>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace graspd::client {
namespace {

const cv::Scalar kBlack(0, 0, 0), kGrey(160, 160, 160), kBlue(200, 80, 30), kWhite(255, 255, 255);

absl::Status Write(const std::string& path, const cv::Mat& image) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    return absl::InternalError(absl::StrCat("cannot write '", path, "': ", e.what()));
  }
  return ok ? absl::OkStatus() : absl::InternalError(absl::StrCat("cannot write '", path, "'"));
}

void Text(cv::Mat* image, const std::string& text, cv::Point at, double scale = 0.45, cv::Scalar colour = kBlack) {
  cv::putText(*image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

}  // namespace

absl::Status PlotRoc(const std::vector<models::RocPoint>& roc, double auc, const std::string& title,
                     const std::string& path) {
  const int size = 480, margin = 50, plot = size - 2 * margin;
  cv::Mat image(size, size, CV_8UC3, kWhite);
  auto px = [&](double fpr, double tpr) {
    return cv::Point(margin + static_cast<int>(fpr * plot), size - margin - static_cast<int>(tpr * plot));
  };
  cv::rectangle(image, px(0, 0), px(1, 1), kBlack, 1);
  cv::line(image, px(0, 0), px(1, 1), kGrey, 1, cv::LINE_AA);
  for (std::size_t i = 1; i < roc.size(); ++i) {
    cv::line(image, px(roc[i - 1].false_positive_rate, roc[i - 1].true_positive_rate),
             px(roc[i].false_positive_rate, roc[i].true_positive_rate), kBlue, 2, cv::LINE_AA);
  }
  Text(&image, absl::StrFormat("%s  AUC %.3f", title, auc), {margin, 30}, 0.55);
  Text(&image, "false positive rate", {size / 2 - 70, size - 15});
  Text(&image, "true positive rate", {margin, margin - 8}, 0.4);
  for (int k = 0; k <= 4; ++k) {
    Text(&image, absl::StrFormat("%.2f", k / 4.0), {margin - 12 + k * plot / 4, size - margin + 18}, 0.35);
    Text(&image, absl::StrFormat("%.2f", k / 4.0), {10, size - margin - k * plot / 4 + 4}, 0.35);
  }
  return Write(path, image);
}

absl::Status PlotConfusion(const models::ConfusionMatrix& m, const std::string& title, const std::string& path) {
  const int n = static_cast<int>(m.classes.size());
  if (n == 0) return absl::InvalidArgumentError("empty confusion matrix");
  const int cell = 90, margin = 80, size = margin + n * cell + 20;
  cv::Mat image(size, size, CV_8UC3, kWhite);
  const int max_count = std::max(1, m.counts.maxCoeff());
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const int shade = 255 - static_cast<int>(200.0 * m.counts(r, c) / max_count);
      const cv::Point a(margin + c * cell, margin + r * cell), b(a.x + cell, a.y + cell);
      cv::rectangle(image, a, b, cv::Scalar(shade, shade, shade), cv::FILLED);
      cv::rectangle(image, a, b, kBlack, 1);
      Text(&image, absl::StrCat(m.counts(r, c)), {a.x + cell / 3, a.y + cell / 2 + 5}, 0.6,
           shade < 128 ? kWhite : kBlack);
    }
    Text(&image, absl::StrCat(m.classes[r]), {margin - 25, margin + r * cell + cell / 2 + 5});
    Text(&image, absl::StrCat(m.classes[r]), {margin + r * cell + cell / 2 - 5, margin - 10});
  }
  Text(&image, title, {10, 25}, 0.55);
  Text(&image, "true (rows) / predicted (columns)", {10, 48}, 0.4);
  return Write(path, image);
}

absl::Status PlotWeights(const Eigen::VectorXd& weights, const std::vector<std::string>& names, int top,
                         const std::string& title, const std::string& path) {
  std::vector<int> order(weights.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return weights[a] > weights[b]; });
  if (static_cast<int>(order.size()) > top) order.resize(top);
  if (order.empty()) return absl::InvalidArgumentError("no weights to plot");
  const int row = 22, label_w = 330, bar_w = 360, height = 60 + row * static_cast<int>(order.size());
  cv::Mat image(height, label_w + bar_w + 80, CV_8UC3, kWhite);
  const double max_w = std::max(1e-12, weights[order.front()]);
  for (std::size_t i = 0; i < order.size(); ++i) {
    const int y = 45 + row * static_cast<int>(i);
    const int d = order[i];
    const std::string name = d < static_cast<int>(names.size()) ? names[d] : absl::StrCat("feature_", d);
    Text(&image, name, {10, y + 14}, 0.4);
    const int len = static_cast<int>(bar_w * weights[d] / max_w);
    cv::rectangle(image, {label_w, y + 2}, {label_w + std::max(1, len), y + row - 4}, kBlue, cv::FILLED);
    Text(&image, absl::StrFormat("%.3g", weights[d]), {label_w + len + 5, y + 14}, 0.35);
  }
  Text(&image, title, {10, 25}, 0.55);
  return Write(path, image);
}

}  // namespace graspd::client
