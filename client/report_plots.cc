#include "client/report_plots.h"

#include <algorithm>
#include <cmath>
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

// Distinguishable series colours (BGR).
cv::Scalar SeriesColour(std::size_t i) {
  static const cv::Scalar kColours[] = {{200, 80, 30}, {40, 140, 240}, {90, 170, 60}, {60, 60, 200},
                                        {160, 90, 160}, {40, 200, 200}, {120, 120, 120}};
  return kColours[i % (sizeof(kColours) / sizeof(kColours[0]))];
}

}  // namespace

absl::Status PlotGroupedBars(const std::vector<std::string>& categories, const std::vector<std::string>& series,
                             const std::vector<std::vector<double>>& values, double y_max, double target,
                             const std::string& title, const std::string& path) {
  if (categories.empty() || series.empty() || values.size() != series.size() || !(y_max > 0)) {
    return absl::InvalidArgumentError("grouped bars: need categories, series, values[series][category], y_max > 0");
  }
  const int group = 30 + 26 * static_cast<int>(series.size()), margin = 60, plot_h = 300;
  const int width = std::max(480, margin * 2 + group * static_cast<int>(categories.size()));
  const int height = plot_h + 150;
  cv::Mat image(height, width, CV_8UC3, kWhite);
  const int base = 50 + plot_h;
  auto y = [&](double v) { return base - static_cast<int>(std::clamp(v / y_max, 0.0, 1.0) * plot_h); };
  cv::line(image, {margin, base}, {width - 20, base}, kBlack, 1);
  cv::line(image, {margin, base}, {margin, 50}, kBlack, 1);
  for (int k = 0; k <= 4; ++k) {
    const double v = y_max * k / 4.0;
    Text(&image, absl::StrFormat("%.2f", v), {10, y(v) + 4}, 0.35);
    cv::line(image, {margin - 4, y(v)}, {margin, y(v)}, kBlack, 1);
  }
  if (target > 0) {
    for (int x = margin; x < width - 20; x += 12) cv::line(image, {x, y(target)}, {x + 6, y(target)}, kGrey, 1);
  }
  for (std::size_t c = 0; c < categories.size(); ++c) {
    const int x0 = margin + 15 + static_cast<int>(c) * group;
    for (std::size_t s = 0; s < series.size(); ++s) {
      if (c >= values[s].size() || !std::isfinite(values[s][c])) continue;
      const int x = x0 + static_cast<int>(s) * 26;
      cv::rectangle(image, {x, y(values[s][c])}, {x + 22, base}, SeriesColour(s), cv::FILLED);
      Text(&image, absl::StrFormat("%.2f", values[s][c]), {x - 2, y(values[s][c]) - 4}, 0.3);
    }
    Text(&image, categories[c], {x0, base + 18}, 0.4);
  }
  for (std::size_t s = 0; s < series.size(); ++s) {
    const int x = margin + static_cast<int>(s) * 150, yy = height - 40;
    cv::rectangle(image, {x, yy - 10}, {x + 14, yy + 2}, SeriesColour(s), cv::FILLED);
    Text(&image, series[s], {x + 20, yy}, 0.4);
  }
  Text(&image, title, {10, 25}, 0.55);
  return Write(path, image);
}

absl::Status PlotRocCurves(const std::vector<std::vector<models::RocPoint>>& curves,
                           const std::vector<std::string>& labels, const std::string& title, const std::string& path) {
  if (curves.size() != labels.size()) return absl::InvalidArgumentError("ROC curves: one label per curve");
  const int size = 520, margin = 50, plot = size - 2 * margin - 40;
  cv::Mat image(size, size, CV_8UC3, kWhite);
  auto px = [&](double fpr, double tpr) {
    return cv::Point(margin + static_cast<int>(fpr * plot), margin + plot - static_cast<int>(tpr * plot));
  };
  cv::rectangle(image, px(0, 0), px(1, 1), kBlack, 1);
  cv::line(image, px(0, 0), px(1, 1), kGrey, 1, cv::LINE_AA);
  for (std::size_t c = 0; c < curves.size(); ++c) {
    for (std::size_t i = 1; i < curves[c].size(); ++i) {
      cv::line(image, px(curves[c][i - 1].false_positive_rate, curves[c][i - 1].true_positive_rate),
               px(curves[c][i].false_positive_rate, curves[c][i].true_positive_rate), SeriesColour(c), 2, cv::LINE_AA);
    }
    Text(&image, labels[c], {margin + plot / 2, margin + plot - 12 - 16 * static_cast<int>(curves.size() - 1 - c)}, 0.4,
         SeriesColour(c));
  }
  Text(&image, title, {10, 25}, 0.5);
  Text(&image, "false positive rate", {size / 2 - 70, margin + plot + 30});
  return Write(path, image);
}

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
