#pragma once
// Task features of paper 002 (task-constrained-grasping-lmnn-kde) §2.2, one row per grasp.
// Local features come from the points inside each grasp's closing region (the "bounding box
// around the grasp"); global ones from the whole prepared cloud.

#include <cstdint>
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
  /// Computed from the cloud's rgb (intensity, image gradients, colour): all zeros, the
  /// "no evidence" value, when the cloud has none (feature_layout.h).
  bool from_rgb = false;
};

/// FPFH bag-of-words codebook: `words` rows are 33-bin FPFH cluster centres.
struct FpfhCodebook {
  Eigen::MatrixXd words;  ///< num_words x 33
  static FpfhCodebook Default();  ///< documented built-in 30-word codebook (used until a model ships one)
};

struct FeatureOptions {
  FpfhCodebook codebook = FpfhCodebook::Default();
  double fpfh_radius_m = 0.015;        ///< FPFH support radius (neighbours farther away are ignored)
  int fpfh_max_neighbours = 12;        ///< FPFH uses at most this many nearest neighbours inside the radius
  int fpfh_max_points_per_grasp = 16;  ///< closing-region points described by FPFH per grasp (0 = all)
  std::uint64_t seed = 0;              ///< seeds the RANSAC circle search of the opening detector
  /// INVALID_ARGUMENT naming the offending field (codebook shape, radius, counts).
  absl::Status Validate() const;
};

/// Names of every column, in order; stable across versions of the same layout.
const std::vector<std::string>& FeatureNames();
const std::vector<FeatureGroup>& FeatureGroups();
/// True if `name` is a column of a histogram group ("<group>/<bin>" with is_histogram).
bool IsHistogramFeature(const std::string& name);
/// The group ("<group>/<column>") of a column, if `name` is one of FeatureNames()' groups.
const FeatureGroup* FeatureGroupOf(const std::string& name);

struct ObjectCells;

/// Builds the process-wide tables the first ComputeFeatures call would otherwise build: the
/// built-in FPFH codebook (seeded k-means) and OpenCV's Lab conversion tables behind
/// ColourChart(). Together ~120-200 ms once; a server calls this before it reports SERVING.
/// Idempotent and thread-safe (function-local statics).
void WarmUpFeatureTables();

/// One row per grasp, FeatureNames().size() columns. Pure function of its inputs.
/// `cells`: BuildObjectCells(cloud) when the caller already has it (the request path builds it
/// once for every stage); null = built here. Same result either way.
absl::StatusOr<Eigen::MatrixXd> ComputeFeatures(const PreparedCloud& cloud,
                                                const std::vector<Grasp>& grasps,
                                                const GripperSpec& spec,
                                                const FeatureOptions& options,
                                                const ObjectCells* cells = nullptr);

/// Builds a `num_words` x 33 FPFH codebook by seeded k-means (k-means++ initialisation, Lloyd
/// iterations) over the FPFH descriptors of up to `max_descriptors_per_cloud` points per cloud
/// (chosen with the seed), using the FPFH parameters of `options`. Same inputs and seed -> same
/// codebook. Errors: INVALID_ARGUMENT for no clouds, clouds without normals or kd-tree, or fewer
/// descriptors than words.
absl::StatusOr<FpfhCodebook> BuildFpfhCodebook(const std::vector<const PreparedCloud*>& clouds, int num_words = 30,
                                               std::uint64_t seed = 0, const FeatureOptions& options = {},
                                               int max_descriptors_per_cloud = 2000);

}  // namespace grasp
