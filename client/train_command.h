#pragma once
// graspctl train / predict (local, no server): task models from CSV tables.
//   graspctl train --csv FILE --label COLUMN --task T --out ROOT [--success COLUMN] [--metric-prefix m_]
//                  [--ignore a,b] [--group COLUMN] [--version V] [--seed S] [--splits N]
//     writes ROOT/T/V/{model.pb, report.json, MODEL_CARD.md, roc.png, confusion.png, weights.png}.
//     Columns: `label` (0/1 task label), `success` (0/1 shake-test label, optional: no GP without
//     it), metric columns (named "<prefix><metric>", the GP's inputs), ignored columns; every other
//     column is a feature. Histogram features (not standardized, paper 002 §3.2) are recognised
//     by the grasp feature layout's names. --group COLUMN: integer group ids (the object instance,
//     gen-data's `object_index`), not a feature; with it the trainer picks the LMNN shrinkage and
//     the GP's t-test count x PCA components by object-grouped cross-validation
//     (models/task/trainer.h step 5). A column named `object_index` is never a feature, with or
//     without --group (older tables without it train as before).
//   graspctl train --demos DIR --label COLUMN --task T --out ROOT [--remove-plane] ...
//     the same from demonstration clouds + grasps: features and metrics computed by the core
//     (format in client/train_demos.h; a `graspctl gen-data` directory works as it is).
//   graspctl predict --model DIR --csv FILE
//     DIR holds model.pb (or is the file). Columns are taken by the model's feature names (and
//     metric names, with or without the prefix); prints CSV: predicted,p_success,variance,knn_vote,kde_loglik.

#include <cstdint>
#include <ostream>
#include <string>

namespace graspd::client {

struct TrainArgs {
  std::string csv_path;      ///< mode a: a feature table
  std::string demos_dir;     ///< mode b: demonstration clouds + grasps (client/train_demos.h)
  bool remove_plane = false; ///< mode b: remove each cloud's largest plane first
  std::string label_column = "label";
  std::string success_column = "success";
  std::string metric_prefix = "m_";
  std::string ignore;        ///< comma-separated columns
  std::string group_column;  ///< mode a: group ids (object instance); empty = no grouped selection
  /// The GP's rows (metrics + success, + group_column if set) from this table instead of the
  /// --csv / --demos rows, e.g. gen-data's train/success.csv: every labelled grasp, since the
  /// shake-test label does not depend on the task (003 §IV.B classifies success alone).
  std::string gp_csv_path;
  /// The within-object success ranker's rows (trainer step 5d: metrics + success + the
  /// --group column) from this table, apart from the GP's (which caps its rows at 1000).
  std::string ranker_csv_path;
  std::string task;
  std::string out_root;
  std::string version = "1";
  std::string gripper = "parallel_jaw_85";
  std::uint64_t seed = 1;
  int splits = 20;           ///< LMNN vs Euclidean random 70/30 splits (paper 002 §3.2 uses 100)
  std::string created_time;  ///< RFC 3339 stored in the model; empty = now (fix it for bit-identical files)
  /// Step 5d's form: "linear" (the default) or "quadratic" (models/stats/pairwise_ranker.h), and
  /// its L2; or "select": form and L2 chosen by grouped CV over models::RankerSelectionGrid()
  /// (ranker_l2 unused).
  std::string ranker_form = "linear";
  double ranker_l2 = 1e-3;
  double ranker_clip = 6.0;  ///< quadratic form (and select's quadratic candidates): |z| clipped to this
  /// KDE bandwidth floor per dimension in input units (models::KdeOptions::input_floor): the
  /// kernel's sd is at least this many sd of a standardized column / this fraction of a bin.
  double kde_input_floor = 0.0;
  /// Step budget of every LMNN descent (models::LmnnOptions::max_iterations), >= 1.
  int lmnn_max_iterations = 1000;
  bool progress = true;
};
int RunTrain(const TrainArgs& args, std::ostream& out, std::ostream& err);

struct PredictArgs {
  std::string model_path;
  std::string csv_path;
  std::string metric_prefix = "m_";
};
int RunPredict(const PredictArgs& args, std::ostream& out, std::ostream& err);

}  // namespace graspd::client
