#pragma once
// Task features of paper 002 (task-constrained-grasping-lmnn-kde) §2.2, one row per grasp.
// Local features come from the points inside each grasp's closing region (the "bounding box
// around the grasp"); global ones from the whole prepared cloud.

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "grasp/cloud/prepared_cloud.h"
#include "grasp/types.h"

namespace grasp {

/// Named, contiguous groups of the feature vector (for relevance plots and explanations).
struct FeatureGroup {
  std::string name;       ///< e.g. "shape_primitives"
  int offset = 0;         ///< first column
  int size = 0;           ///< number of columns
  bool is_histogram = false;  ///< histograms are not standardized (002 §3.2)
};

/// FPFH bag-of-words codebook: `words` rows are 33-bin FPFH cluster centres.
struct FpfhCodebook {
  Eigen::MatrixXd words;  ///< num_words x 33
  static FpfhCodebook Default();  ///< documented built-in 30-word codebook (used until a model ships one)
};

struct FeatureOptions {
  FpfhCodebook codebook = FpfhCodebook::Default();
  double fpfh_radius_m = 0.015;
};

/// Names of every column, in order; stable across versions of the same layout.
const std::vector<std::string>& FeatureNames();
const std::vector<FeatureGroup>& FeatureGroups();

/// One row per grasp, FeatureNames().size() columns. Pure function of its inputs.
absl::StatusOr<Eigen::MatrixXd> ComputeFeatures(const PreparedCloud& cloud,
                                                const std::vector<Grasp>& grasps,
                                                const GripperSpec& spec,
                                                const FeatureOptions& options);

}  // namespace grasp
