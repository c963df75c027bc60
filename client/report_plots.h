#pragma once
// PNG plots of a training report, drawn with OpenCV (cv::line/putText/imwrite): the GP's ROC
// curve, a confusion matrix, and the LMNN feature weights (paper 002 Fig. 7).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "models/eval/confusion_matrix.h"
#include "models/eval/roc.h"

namespace graspd::client {

/// ROC curve (false- vs true-positive rate) with the chance diagonal and the AUC in the title.
absl::Status PlotRoc(const std::vector<models::RocPoint>& roc, double auc, const std::string& title,
                     const std::string& path);

/// Confusion matrix as a grey-scale grid with the counts written in the cells.
absl::Status PlotConfusion(const models::ConfusionMatrix& m, const std::string& title, const std::string& path);

/// Horizontal bars of the `top` largest weights, labelled with the feature names.
absl::Status PlotWeights(const Eigen::VectorXd& weights, const std::vector<std::string>& names, int top,
                         const std::string& title, const std::string& path);

/// Grouped vertical bars in [0, y_max]: one group per category, one bar per series (legend),
/// with a dashed line at `target` when target > 0. values[s][c] (NaN = no bar).
absl::Status PlotGroupedBars(const std::vector<std::string>& categories, const std::vector<std::string>& series,
                             const std::vector<std::vector<double>>& values, double y_max, double target,
                             const std::string& title, const std::string& path);
/// Several ROC curves on one chart, one colour each, labelled in a legend.
absl::Status PlotRocCurves(const std::vector<std::vector<models::RocPoint>>& curves,
                           const std::vector<std::string>& labels, const std::string& title, const std::string& path);
}  // namespace graspd::client
