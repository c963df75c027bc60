#pragma once
// graspctl eval: "are the grasps good?" (issue 5), measured on objects held out by instance.
//
//   graspctl eval --data DIR --out REPORT_DIR [--tasks a,b] [--top 5] [--trials 10] ...
//
// DIR is a `graspctl gen-data` directory made with a seed other than the served models'
// training data, so its object instances were never seen in training (--train-manifest checks
// the instance seeds against a model's DATA_MANIFEST.json and refuses an overlap). It measures:
//   1. LMNN vs Euclidean 5-NN task accuracy over random 70/30 splits of DIR's labelled grasps
//      whose test parts hold whole objects (models/eval/heldout_evaluation.h; paper 002 Fig. 4),
//      LMNN refitted per split in the served model's form (its shrinkage; cross-object pairs
//      when its training option lmnn_cross_group is true);
//   2. GP success AUC with / without t-test selection and for 1..n PCA components on the same
//      kind of splits, with ROC curves (paper 003 Tables 5.1, 5.2);
//   3. through the running graspd (ScoreGrasps + GripperSim.ShakeTest): per cloud of DIR and
//      per served task that applies to the object, the top-1 and top-5 grasps of the task-aware
//      answer, of the task-agnostic geometric answer and of random collision-free candidates,
//      each shake-tested on the object's true mesh and judged by the rule-based teacher
//      (sim/teacher/task_teacher.h) for the task constraint; with the simulator's outcome of
//      every trial (held, slipped, dropped, collided on approach, did not close), pooled per
//      method and binned by approach vs view ray and by occluded fraction (grasp::OcclusionMap
//      over the cloud prepared as the server does) to say why grasps fail;
//   2b. --models DIR: the served models' own k-NN filter and GP on the held-out labelled grasps
//      (client/eval_served.h);
//   4. --real-cloud FILE...: the same three answers on real sensor clouds, shake-tested on a
//      reconstruction of the object from the cloud (table plane removed, 3 mm voxels, convex hull
//      / convex pieces / voxel spheres: --reconstruction). No teacher (no part labels).
// Writes REPORT_DIR/report.json, report.md and PNG plots; the same format for a small CI
// configuration and the full run (scripts/run-eval.sh).
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "client/commands.h"

namespace graspd::client {

struct EvalArgs {
  std::string data_dir;
  std::string out_dir;
  std::vector<std::string> tasks;       ///< empty = every task the server serves
  /// gen-data manifests of the models' training data (a model's DATA_MANIFEST.json, and
  /// GP_DATA_MANIFEST.json when its GP was fitted on other data): refuse shared instances.
  std::vector<std::string> train_manifests;
  int top = 5;                          ///< grasps per answer that are simulated
  int trials = 10;                      ///< shake-test trials per grasp
  int candidates = 0;                   ///< ScoreGrasps num_candidates (0 = server default)
  std::uint64_t seed = 1;
  int max_clouds = 0;                   ///< clouds of DIR used for items 3 (0 = all)
  int knn_splits = 100;                 ///< item 1
  int gp_splits = 10;                   ///< item 2 (0 = skip)
  int threads = 0;                      ///< item 1's splits fitted at once (0 = one per core)
  std::vector<std::string> real_clouds; ///< item 4
  std::string reconstruction = "hull";  ///< hull | pieces | spheres
  /// Task-aware orders compared (ScoreGrasps order: kde, p, combined, rank, combined-rank = the
  /// server default);
  /// each is a method "task:<order>" next to "geometric" and "random".
  /// An order with "+validated" (e.g. "combined+validated") asks ScoreGrasps to shake-test its
  /// top validate_top grasps on the cloud's convex pieces, validate_trials trials each, and reorder them
  /// (grasp.v1.ValidationOptions); the method is "task:combined+validated".
  std::vector<std::string> orders = {"kde", "combined", "combined-rank"};
  int validate_trials = 10;
  int validate_top = 0;                 ///< grasps a +validated order shake-tests (0 = `top`)
  /// > 0: also shake-test every collision-free candidate of each cloud (the pool), this many trials
  /// each (a grasp an answer holds keeps its `trials` result), for the ceiling of any order of the
  /// candidates: the pairs with a candidate that holds and satisfies the task (report
  /// "achievable_candidates" per pair, "achievable" pooled). 0 = off.
  int pool_trials = 0;
  /// Non-empty: the served models' files are read from DIR/<task>/<version>/model.pb and
  /// predicted on the held-out labelled grasps (client/eval_served.h; report "served").
  std::string models_dir;
  /// >= 0: every ScoreGrasps request sets PreprocessingOptions.plane_weak_quantile (0 = the fixed
  /// table band, > 0 = the hysteresis band), and so does the local preparation of the clouds for
  /// the occluded fractions. < 0 = unset: the server's default (and grasp::kDefaultPlaneWeakQuantile
  /// locally).
  double plane_weak_quantile = -1.0;
  std::int64_t sim_timeout_ms = 600'000;
  bool quiet = false;
};

/// Runs the evaluation against options.target; kOk, kRpcFailed or kLocalError.
int RunEval(const ClientOptions& options, const EvalArgs& args, std::ostream& out, std::ostream& err);

}  // namespace graspd::client
