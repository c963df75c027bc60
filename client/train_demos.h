#pragma once
// Training data from a directory of labelled demonstrations (graspctl train --demos DIR; issue
// 3 mode b): clouds + grasps, with the features (paper 002 §2.2) and metrics (paper 003 Table
// 4.1) computed by the core (grasp::EvaluateGrasps), not read from a table.
//
// DIR/grasps.csv, one row per demonstration, header names the columns (any order):
//   cloud                  cloud file (.pcd/.ply/.xyz) relative to DIR, in the grasp's frame;
//                          or, for a `graspctl gen-data` directory, `object` + `view` columns
//                          (cloud = clouds/<object>_v<view>.pcd)
//   px,py,pz,qx,qy,qz,qw   grasp pose p_CG [m], R_CG as a unit quaternion (x, y, z, w)
//   width_m                opening between the pads [m]
//   <label column>         1 = the grasp suits the task, 0 = it does not, empty = skip the row
//   success (optional)     1 = held in a shake test, 0 = dropped: the GP's labels (no GP without)
// Other columns are ignored. Clouds are read once each; preprocessing drops their non-finite points.
#include <cstdint>
#include <ostream>
#include <string>

#include "absl/status/statusor.h"
#include "models/task/trainer.h"

namespace graspd::client {

struct DemoDirOptions {
  std::string label_column = "label";
  std::string success_column = "success";
  bool remove_table_plane = false;  ///< RANSAC-remove the largest plane of each cloud first
  std::uint64_t seed = 1;           ///< preprocessing and feature sampling seed
};

struct DemoDirSummary {
  std::size_t rows = 0, skipped = 0, clouds = 0;
  std::size_t colliding = 0;  ///< demonstrations the collision check rejects (kept, counted)
};

/// Reads DIR (see above); INVALID_ARGUMENT / NOT_FOUND naming the file, line and column.
absl::StatusOr<models::TrainingSet> TrainingSetFromDemoDir(const std::string& dir, const DemoDirOptions& options,
                                                           DemoDirSummary* summary = nullptr);

}  // namespace graspd::client
