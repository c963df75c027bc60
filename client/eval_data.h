#pragma once
// A `graspctl gen-data` directory read back for evaluation (graspctl eval, issue 5):
// manifest.json (objects, their meshes and camera views) and grasps.csv (one row per labelled
// grasp with its object, task labels, shake-test success, features f_* and metrics m_*).
// Layout: sim/datagen/dataset_generator.h.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace graspd::client {

struct EvalView {
  int view = 0;
  std::string cloud_path;  ///< absolute
};

struct EvalObject {
  std::string name;        ///< "o3"
  std::string object_class;
  std::uint64_t seed = 0;  ///< procedural instance seed (identifies the instance)
  std::string mesh_path;   ///< absolute
  std::vector<EvalView> views;
};

/// The labelled grasps of grasps.csv as matrices (rows in file order).
struct EvalGraspTable {
  std::vector<std::string> feature_names;   ///< without the "f_" prefix
  std::vector<std::string> metric_names;    ///< without the "m_" prefix
  std::vector<bool> histogram_mask;         ///< per feature
  Eigen::MatrixXd features;                 ///< rows x features
  Eigen::MatrixXd metrics;                  ///< rows x metrics
  Eigen::VectorXi success;                  ///< 0/1
  Eigen::VectorXi object;                   ///< index into EvalDataset::objects
  /// Per task name: -1 = the task does not apply to the row's object, else 0/1.
  std::map<std::string, Eigen::VectorXi> task_labels;
};

struct EvalDataset {
  std::string dir;
  std::uint64_t seed = 0;                   ///< gen-data --seed
  double success_threshold = 0.5;
  std::vector<EvalObject> objects;
  EvalGraspTable grasps;
};

/// Reads DIR/manifest.json and DIR/grasps.csv; INVALID_ARGUMENT / NOT_FOUND naming the file,
/// line and column of the first problem.
absl::StatusOr<EvalDataset> ReadEvalDataset(const std::string& dir);

/// Object instance seeds listed in a gen-data manifest (e.g. a shipped model's DATA_MANIFEST.json).
absl::StatusOr<std::vector<std::uint64_t>> ReadManifestObjectSeeds(const std::string& path);

}  // namespace graspd::client
