#pragma once
// The geometric half of the request path (DESIGN.md steps 2-5): preprocess once, synthesize,
// collide, describe. The task models (models/) consume PlanResult's feature/metric matrices.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "grasp/cloud/prepared_cloud.h"
#include "grasp/collision/collision_checker.h"
#include "grasp/features/feature_extractor.h"
#include "grasp/metrics/quality_metrics.h"
#include "grasp/synthesis/duplicates.h"
#include "grasp/synthesis/synthesizer.h"
#include "grasp/types.h"

namespace grasp {

/// Returns a non-OK status (DEADLINE_EXCEEDED / CANCELLED) when the request should stop.
/// Checked between stages.
using StopCheck = std::function<absl::Status()>;

/// Given the feature matrix of the described grasps, the rows whose quality metrics a later
/// stage needs (ascending, each in [0, rows)). Lets a task model that filters on features skip
/// the costly hull metrics of the grasps it will reject (DESIGN.md: hull metrics only for the
/// candidates that survive the task filter).
using MetricRowSelector = std::function<absl::StatusOr<std::vector<int>>(const Eigen::MatrixXd& features)>;

struct PlanOptions {
  PreprocessOptions preprocess;
  SynthesisOptions synthesis;
  /// Use Scene::table as synthesis.support_plane (levelled top-down candidates, synthesizer.cc)
  /// when synthesis.support_plane is not set.
  bool level_to_table = true;
  /// With preprocess.remove_table_plane and no Scene::table: the removed plane
  /// (PreprocessStats::table_plane, oriented toward the viewpoint) is the scene's table for the
  /// collision check, the table retreat and levelling.
  bool table_from_removed_plane = false;
  FeatureOptions features;
  MetricOptions metrics;
  CollisionOptions collision;       ///< approach/closing sweep check (on by default)
  int max_grasps = 10;              ///< 0 = all surviving candidates
  /// Collision-free candidates that duplicate a better-scored one (grasp/synthesis/duplicates.h)
  /// are dropped before max_grasps applies, and counted in PlanResult::rejected_duplicate.
  /// A negative tolerance keeps them all.
  DuplicateTolerance duplicates;
  /// Further synthesis rounds for clouds few candidates fit: while fewer than min_collision_free
  /// distinct candidates (collision-free and no duplicates, see `duplicates`) survive and fewer
  /// than max_synthesis_rounds rounds ran,
  /// another synthesis.num_candidates planes are sampled, continuing the sequence (ids and seeds
  /// n, n + 1, ...; so round 1 is unchanged and the answer stays a function of the seed).
  /// 0 / 1 = one round.
  int min_collision_free = 0;
  int max_synthesis_rounds = 1;
  bool compute_features = true;     ///< features are needed by task models
  bool compute_metrics = true;
  /// With compute_features and compute_metrics: when set, metrics are computed only for the
  /// rows it returns; the other rows of PlanResult::metrics are NaN.
  MetricRowSelector metric_rows;
};

/// Wall time per stage in milliseconds.
struct StageTimings {
  double preprocess_ms = 0, synthesis_ms = 0, collision_ms = 0, features_ms = 0, metrics_ms = 0, total_ms = 0;
};

struct PlannedGrasp {
  Grasp grasp;
  double geometric_score = 0.0;   ///< task-agnostic score (documented in pipeline.cc), higher is better
  int row = -1;                   ///< row in PlanResult::features / metrics
  /// The largest share of the palm's or a finger's volume (the swept boxes with
  /// CollisionOptions::check_approach) that lies in space hidden behind the observed surface
  /// (CollisionChecker::OccludedFraction), in [0, collision.max_occluded_fraction] for a kept
  /// grasp. 0 = the hand moves only through space the sensor saw empty.
  double occluded_fraction = 0.0;
  /// CollisionChecker::ApproachClearance, capped at kApproachClearanceCapM: how far the opened
  /// palm and fingers pass from the cloud on their way in.
  double approach_clearance_m = 0.0;
};

/// Cap of PlannedGrasp::approach_clearance_m: past 2 cm the approach's room no longer matters
/// (GripperSim's pose noise is 2 mm + 2 mm).
inline constexpr double kApproachClearanceCapM = 0.02;

struct PlanResult {
  std::vector<PlannedGrasp> grasps;      ///< collision-free, sorted by geometric_score descending
  Eigen::MatrixXd features;              ///< grasps.size() x FeatureNames().size() (empty if not asked)
  Eigen::MatrixXd metrics;               ///< grasps.size() x 12 (empty if not asked)
  std::size_t candidates_synthesized = 0;
  std::size_t candidates_levelled = 0;   ///< of those, rebuilt top-down on the table (SynthesisStats::levelled)
  int synthesis_rounds = 0;              ///< rounds of synthesis.num_candidates planes (PlanOptions)
  std::size_t rejected_cloud_collision = 0, rejected_scene_collision = 0, rejected_too_wide = 0,
              rejected_empty = 0;
  std::size_t rejected_duplicate = 0;    ///< collision-free, but a duplicate of a better-scored grasp
  PreprocessStats preprocess;
  ObjectFrame object_frame;
  StageTimings timings;
  /// The cloud the grasps were planned on (after preprocessing), for later stages that need the
  /// points themselves (e.g. a shake test on its reconstruction). Shared, read-only.
  std::shared_ptr<const PreparedCloud> prepared;
};

/// Synthesizes, filters and describes grasps on `cloud`. Keeps all collision-free candidates
/// when max_grasps == 0, else the top max_grasps by geometric score (features/metrics are
/// computed only for the kept ones unless a later stage needs more: see `describe_all`).
absl::StatusOr<PlanResult> PlanGrasps(const PointCloud& cloud, const Scene& scene, const GripperSpec& spec,
                                      const PlanOptions& options, const StopCheck& stop = nullptr);

/// Describes grasps the caller already has (no synthesis); each is also collision-checked and
/// the reason reported. Output rows align with `grasps`.
struct EvaluateResult {
  std::vector<RejectReason> reasons;
  std::vector<double> geometric_scores;
  /// PlannedGrasp::occluded_fraction and approach_clearance_m of each grasp, rejected or not
  /// (a grasp that collides leaves 0 room).
  std::vector<double> occluded_fractions, approach_clearances_m;
  Eigen::MatrixXd features, metrics;
  PreprocessStats preprocess;
  StageTimings timings;
};
absl::StatusOr<EvaluateResult> EvaluateGrasps(const PointCloud& cloud, const Scene& scene, const GripperSpec& spec,
                                              const std::vector<Grasp>& grasps, const PlanOptions& options,
                                              const StopCheck& stop = nullptr);

}  // namespace grasp
