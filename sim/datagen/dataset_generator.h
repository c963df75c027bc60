#pragma once
// A reproducible training-data generator (DESIGN.md "Training data"; issue 4): procedural,
// part-labelled objects → virtual depth camera clouds (partial, noisy, coloured, on a table) →
// graspd's own geometric pipeline (preprocess with table-plane removal, synthesis, FCL collision,
// features of paper 002 §2.2, metrics of paper 003 Table 4.1) → a seeded sample of the
// collision-free candidates → task labels from the rule-based teacher (sim/teacher) and success
// labels from the ODE shake test (paper 003 §IV.A: success rate over N perturbed trials).
//
// Frames: every object rests on the table z = 0 of the world frame W at the origin; the camera
// renders in W, so the clouds, the grasps and the meshes share W (the cloud files carry the
// camera position as their viewpoint).
//
// Output directory:
//   manifest.json            options, seeds, counts, columns, per-object and per-view records
//   grasps.csv               one row per labelled grasp: ids, pose, geometric score, one
//                            label_<task> column per task (1 / 0 / empty when the task does not
//                            apply to the object), success_rate, success, then the features
//                            ("f_<name>") and metrics ("m_<name>")
//   train/<task>.csv         the rows where the task applies: features (named as
//                            grasp::FeatureNames()), metrics ("m_<name>"), `label` (the task
//                            label), `success` and `object_index` (k of the object "o<k>", the
//                            group for object-grouped model selection, never a feature) — the
//                            input of `graspctl train --csv train/<task>.csv --label label
//                            --task <task> --group object_index`
//   train/success.csv        metrics + `success` + `object_index`: every labelled grasp, the GP's
//                            training set (graspctl train --gp-csv; the labels do not depend on the task)
//   clouds/o<k>_v<j>.pcd     the rendered clouds (table included, as a sensor sees it)
//   meshes/o<k>.ply          the labelled meshes (face labels, class and colours in the header)
//
// Determinism: everything derives from options.seed through SplitMix64 streams keyed by
// (object, view, purpose); the files are identical for the same options on any thread count.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "grasp/cloud/prepared_cloud.h"
#include "grasp/types.h"
#include "sim/camera/depth_camera.h"
#include "sim/objects/part_label.h"
#include "sim/shake_options.h"

namespace graspd::sim {

struct DatasetOptions {
  std::uint64_t seed = 1;
  std::vector<ObjectClass> classes = ProceduralObjectClasses();
  int objects_per_class = 2;
  int views_per_object = 2;
  int candidates_per_view = 300;   ///< synthesized per cloud
  int grasps_per_view = 16;        ///< collision-free candidates labelled per cloud (seeded sample)
  /// Of those, up to this many per task are drawn first from the candidates the teacher labels
  /// positive for it (sim/datagen/grasp_sampling.h), so that rare parts (a bottle's cap) get
  /// demonstrations; the rest is the uniform sample. 0 = uniform only. It biases the task
  /// classes toward positives (the manifest records it); success labels are unaffected.
  int task_positives_per_view = 0;
  int shake_trials = 10;           ///< trials per grasp (paper 003: ten)
  double success_threshold = 0.5;  ///< success = success_rate >= threshold
  double depth_noise_m = 0.001;    ///< axial depth noise sigma of the camera
  /// grasp::PreprocessOptions::plane_weak_quantile of the request path the candidates are
  /// synthesized on: 0 = the fixed table band, > 0 = the hysteresis band (the default, as
  /// models/zoo's data). Models trained on such data should be served with the same value
  /// (PreprocessingOptions.plane_weak_quantile / graspd defaults.plane_weak_quantile).
  double plane_weak_quantile = grasp::kDefaultPlaneWeakQuantile;
  /// Turn each object about the vertical through its bounding-box centre by a seeded yaw
  /// ~ U[0, 2 pi) before anything else sees it (mesh file, camera, teacher, shake test). Off, every
  /// procedural object lies along the same world direction (a tool's handle always toward -x),
  /// which a robot's scene does not promise; the manifest records each object's yaw_rad.
  bool random_yaw = false;
  CameraIntrinsics intrinsics;     ///< 320 x 240 Kinect-like by default
  ViewSphere views;                ///< viewpoints (distance, elevation) around the object
  grasp::GripperSpec gripper;
  ShakeOptions shake;              ///< protocol/physics; num_trials and seed are set per grasp
  int threads = 2;                 ///< shake tests of one view run on this many threads
  absl::Status Validate() const;
};

struct DatasetSummary {
  int objects = 0, views = 0;
  /// Views whose cloud the request path refuses (INVALID_ARGUMENT from PlanGrasps, e.g. nothing
  /// left after removing the table plane); listed in the manifest under the object's
  /// "skipped_views" with the reason, and not counted in `views`.
  int views_skipped = 0;
  std::size_t candidates = 0;         ///< synthesized
  std::size_t collision_free = 0;
  std::size_t labelled = 0;           ///< rows of grasps.csv
  std::size_t successes = 0;          ///< rows with success = 1
  std::vector<std::size_t> positives; ///< per task (AllTasks() order): rows labelled 1
  std::vector<std::size_t> applicable;
  double seconds = 0.0;
};

/// `progress(done, total)` is called after each labelled grasp (from the calling thread).
/// Creates `out_dir` (and its subfolders); INVALID_ARGUMENT for bad options, INTERNAL when a
/// file cannot be written.
absl::StatusOr<DatasetSummary> GenerateDataset(const DatasetOptions& options, const std::string& out_dir,
                                               const std::function<void(std::size_t, std::size_t)>& progress = nullptr);

}  // namespace graspd::sim
