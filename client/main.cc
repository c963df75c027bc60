// graspctl: command-line client of graspd. Only flags live here; see commands.h.
//   graspctl --target HOST:PORT [--timeout-ms N] health [--service S]
//   graspctl ... tasks [--json] [--names]
//   graspctl ... score --cloud FILE [--task T] [--top K] [--candidates N] [--seed S]
//                      [--remove-plane [--table-from-plane]] [--voxel M] [--features] [--metrics] [--json]
//   graspctl ... evaluate --cloud FILE --grasps JSON_FILE [--task T] [--json]
//   graspctl eval-diff --a REPORT_DIR --b REPORT_DIR [--method task:combined] [--json]
//   graspctl ... sim (--mesh FILE | --cloud FILE) (--grasp G... | --grasps JSON | --from-score [--task T] [--top K])
//                    [--trials N] [--seed S] [--json]
//   graspctl gen-data --out DIR [--seed S] [--classes mug,knife,...] [--objects N] [--views V] ...

#include <iostream>

#include <CLI/CLI.hpp>

#include "absl/strings/str_split.h"

#include "client/commands.h"
#include "client/eval_command.h"
#include "client/eval_diff.h"
#include "client/gen_data_command.h"
#include "client/sim_command.h"
#include "client/train_command.h"

int main(int argc, char** argv) {
  using namespace graspd::client;
  CLI::App app{"graspctl: talk to graspd (grasp.v1.GraspPlanner)"};
  app.require_subcommand(1);
  ClientOptions options;
  app.add_option("--target", options.target, "graspd address HOST:PORT")->capture_default_str();
  CLI::Option* timeout = app.add_option("--timeout-ms", options.timeout_ms,
                                        "per-call deadline in milliseconds (sim: 300000 unless given)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);

  std::string health_service;
  CLI::App* health = app.add_subcommand("health", "grpc.health.v1 check (exit 0 if SERVING, 3 if not)");
  health->add_option("--service", health_service, "service name; empty = the whole server");

  bool tasks_json = false, tasks_names = false;
  CLI::App* tasks = app.add_subcommand("tasks", "list the loaded task models");
  tasks->add_flag("--json", tasks_json, "print the ListTasksResponse as proto3 JSON");
  tasks->add_flag("--names", tasks_names, "print only the names of serving tasks, one a line");

  ScoreArgs score_args;
  double score_voxel = -1;
  CLI::App* score = app.add_subcommand("score", "synthesize and score grasps on a cloud file");
  score->add_option("--cloud", score_args.cloud_path, ".pcd, .ply or .xyz file")->required()->check(CLI::ExistingFile);
  score->add_option("--task", score_args.task, "task model; empty = task-agnostic geometric grasps");
  score->add_option("--top", score_args.top, "grasps to return (0 = server default)")->check(CLI::NonNegativeNumber);
  score->add_option("--candidates", score_args.candidates, "candidates to synthesize (0 = server default)")
      ->check(CLI::NonNegativeNumber);
  score->add_option("--seed", score_args.seed, "random seed (same seed, same answer)");
  score->add_option("--gripper", score_args.gripper, "gripper name (empty = server default)");
  score->add_option("--frame-id", score_args.frame_id, "frame name of the cloud (default 'cloud')");
  score->add_flag("--remove-plane", score_args.remove_plane, "remove the largest plane (table) first");
  score->add_flag("--table-from-plane", score_args.plane_as_table,
                  "with --remove-plane: the removed plane is the table (an obstacle; candidates near it come from above)");
  score->add_option("--voxel", score_voxel, "voxel size in metres (0 = no downsampling)")->check(CLI::NonNegativeNumber);
  score->add_flag("--features", score_args.features, "return the feature vector of each grasp");
  score->add_flag("--metrics", score_args.metrics, "return the 14 quality metrics of each grasp (Table 4.1 and the pad contacts)");
  score->add_flag("--json", score_args.json, "print the ScoreGraspsResponse as proto3 JSON");
  score->add_option("--order", score_args.order,
                    "task-aware order: combined-rank (default: Borda count of KDE and the model's within-object success "
                    "ranker, weighted per task by the model), combined (Borda count of KDE and P(success)), kde, p (P(success)), rank (the ranker)")
      ->check(CLI::IsMember({"kde", "p", "combined", "rank", "combined-rank"}));
  score->add_flag("--keep-order", score_args.keep_order,
                  "with --task: the model's order as it is, without moving the grasps with the safer approach ahead");
  score->add_option("--explain", score_args.explain,
                    "with --task: list the N features that separate each grasp from its nearest demonstration")
      ->check(CLI::NonNegativeNumber);
  score->add_option("--validate", score_args.validate,
                    "shake-test the best K grasps on a reconstruction of the cloud and reorder them by how often they "
                    "held (use with --remove-plane; ~20 ms per trial on one core, 5 x 10 trials ~0.56 s on two)")
      ->check(CLI::NonNegativeNumber);
  score->add_option("--validate-trials", score_args.validate_trials, "with --validate: trials per grasp (0 = 10)")
      ->check(CLI::NonNegativeNumber);
  score->add_option("--validate-model", score_args.validate_model,
                    "with --validate: the reconstruction (default pieces: convex hulls of slabs)")
      ->check(CLI::IsMember({"hull", "pieces", "spheres"}));

  EvaluateArgs eval_args;
  double eval_voxel = -1;
  CLI::App* evaluate = app.add_subcommand("evaluate", "score grasps you already have on a cloud file");
  evaluate->add_option("--cloud", eval_args.cloud_path, ".pcd, .ply or .xyz file")->required()->check(CLI::ExistingFile);
  evaluate->add_option("--grasps", eval_args.grasps_path, "JSON: {\"grasps\": [...]} (e.g. score --json) or [...]")
      ->required()
      ->check(CLI::ExistingFile);
  evaluate->add_option("--task", eval_args.task, "task model; empty = geometric score only");
  evaluate->add_option("--explain", eval_args.explain, "with --task: explain each grasp with N features")
      ->check(CLI::NonNegativeNumber);
  evaluate->add_option("--gripper", eval_args.gripper, "gripper name (empty = server default)");
  evaluate->add_option("--frame-id", eval_args.frame_id, "frame name of the cloud (default 'cloud')");
  evaluate->add_flag("--remove-plane", eval_args.remove_plane, "remove the largest plane (table) first");
  evaluate->add_flag("--table-from-plane", eval_args.plane_as_table,
                     "with --remove-plane: the removed plane is the table (collisions with it count)");
  evaluate->add_option("--voxel", eval_voxel, "voxel size in metres (0 = no downsampling)")->check(CLI::NonNegativeNumber);
  evaluate->add_flag("--features", eval_args.features, "return the feature vector of each grasp");
  evaluate->add_flag("--metrics", eval_args.metrics, "return the 14 quality metrics of each grasp (Table 4.1 and the pad contacts)");
  evaluate->add_flag("--json", eval_args.json, "print the EvaluateGraspsResponse as proto3 JSON");

  SimArgs sim_args;
  CLI::App* sim = app.add_subcommand("sim", "shake-test grasps in GripperSim (ODE) and print their success rates");
  sim->add_option("--mesh", sim_args.mesh_path, "object mesh (.ply or .obj)")->check(CLI::ExistingFile);
  sim->add_option("--mesh-scale", sim_args.mesh_scale, "scale of the mesh coordinates (0.001 for millimetres)")
      ->check(CLI::PositiveNumber);
  sim->add_option("--cloud", sim_args.cloud_path, "object cloud (and the sensor cloud for --from-score)")
      ->check(CLI::ExistingFile);
  sim->add_option("--cloud-model", sim_args.cloud_model, "how a cloud object collides: hull, pieces, spheres")
      ->check(CLI::IsMember({"hull", "pieces", "spheres"}));
  sim->add_flag("--remove-plane", sim_args.remove_plane, "remove the largest plane (table) from the cloud first");
  sim->add_option("--grasp", sim_args.grasps, "x,y,z,qx,qy,qz,qw,width (repeatable)");
  sim->add_option("--grasps", sim_args.grasps_path, "JSON grasps file (e.g. score --json)")->check(CLI::ExistingFile);
  sim->add_flag("--from-score", sim_args.from_score, "simulate the top --top grasps of ScoreGrasps on --cloud");
  sim->add_option("--task", sim_args.task, "--from-score: task model (empty = geometric order)");
  sim->add_option("--top", sim_args.top, "--from-score: grasps to simulate")->check(CLI::PositiveNumber);
  sim->add_option("--candidates", sim_args.candidates, "--from-score: candidates to synthesize");
  sim->add_option("--gripper", sim_args.gripper, "gripper name (empty = server default)");
  sim->add_option("--trials", sim_args.trials, "perturbed trials per grasp")->capture_default_str()
      ->check(CLI::PositiveNumber);
  sim->add_option("--seed", sim_args.seed, "random seed (same seed, same result)");
  sim->add_option("--density", sim_args.density_kg_m3, "object density in kg/m^3")->check(CLI::PositiveNumber);
  sim->add_option("--contact-model", sim_args.contact_model,
                  "pad (one contact per pad, the default) or point (up to 4 point contacts per pad: ~2.5x slower)")
      ->check(CLI::IsMember({"", "point", "pad"}));
  sim->add_flag("--json", sim_args.json, "print the ShakeTestResponse as proto3 JSON");

  GenDataArgs gen_args;
  graspd::sim::DatasetOptions& gen = gen_args.options;
  CLI::App* gen_data = app.add_subcommand("gen-data", "generate a labelled training set from procedural objects (local)");
  gen_data->add_option("--out", gen_args.out_dir, "output directory")->required();
  gen_data->add_option("--seed", gen.seed, "seed of everything (same seed, same files)")->capture_default_str();
  gen_data->add_option("--classes", gen_args.classes, "comma-separated: mug,glass,bottle,knife,hammer,screwdriver,pen");
  gen_data->add_option("--objects", gen.objects_per_class, "objects per class")->capture_default_str()
      ->check(CLI::PositiveNumber);
  gen_data->add_option("--views", gen.views_per_object, "camera views per object")->capture_default_str()
      ->check(CLI::PositiveNumber);
  gen_data->add_option("--candidates", gen.candidates_per_view, "candidates synthesized per view")
      ->capture_default_str()->check(CLI::PositiveNumber);
  gen_data->add_option("--grasps", gen.grasps_per_view, "collision-free candidates labelled per view")
      ->capture_default_str()->check(CLI::PositiveNumber);
  gen_data->add_option("--task-positives", gen.task_positives_per_view,
                       "of --grasps, up to this many per task drawn from the teacher's positives first (0 = uniform)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  gen_data->add_option("--trials", gen.shake_trials, "shake-test trials per grasp")->capture_default_str()
      ->check(CLI::PositiveNumber);
  gen_data->add_option("--threads", gen.threads, "threads for the shake tests")->capture_default_str()
      ->check(CLI::PositiveNumber);
  gen_data->add_option("--noise", gen.depth_noise_m, "depth noise sigma [m]")->capture_default_str();
  gen_data->add_option("--plane-weak-quantile", gen.plane_weak_quantile,
                       "table band of the request path: 0 = fixed, q > 0 = hysteresis (serve the models with the same)")
      ->capture_default_str();
  gen_data->add_option("--success-threshold", gen.success_threshold, "success = success rate >= this")
      ->capture_default_str();
  gen_data->add_flag("--random-yaw", gen.random_yaw,
                     "turn each object by a seeded yaw about the vertical (default: all along one world direction)");
  bool gen_quiet = false;
  gen_data->add_flag("--quiet", gen_quiet, "no progress bar");

  TrainArgs train_args;
  CLI::App* train = app.add_subcommand("train", "train a task model from a CSV table (local)");
  CLI::Option* train_csv = train->add_option("--csv", train_args.csv_path, "training table (features as columns)")
                               ->check(CLI::ExistingFile);
  CLI::Option* train_demos =
      train->add_option("--demos", train_args.demos_dir, "demonstration directory: grasps.csv + clouds (features by the core)")
          ->check(CLI::ExistingDirectory);
  train_csv->excludes(train_demos);
  train->add_flag("--remove-plane", train_args.remove_plane, "--demos: remove each cloud's largest plane (table) first");
  train->add_option("--label", train_args.label_column, "task label column (0/1)")->capture_default_str();
  train->add_option("--task", train_args.task, "task name of the model")->required();
  train->add_option("--out", train_args.out_root, "model repository root: writes ROOT/TASK/VERSION/")->required();
  train->add_option("--version", train_args.version, "model version directory")->capture_default_str();
  train->add_option("--success", train_args.success_column, "shake-test success column (0/1; absent = no GP)")
      ->capture_default_str();
  train->add_option("--metric-prefix", train_args.metric_prefix, "prefix of the GP's metric columns")
      ->capture_default_str();
  train->add_option("--ignore", train_args.ignore, "comma-separated columns to ignore");
  train->add_option("--group", train_args.group_column,
                    "--csv: column of integer group ids (object instance, e.g. object_index): never a feature; "
                    "selects the LMNN shrinkage and the GP inputs by object-grouped cross-validation");
  train->add_option("--gp-csv", train_args.gp_csv_path,
                    "train the GP on this table's rows (metrics, success, the --group column) instead of the "
                    "task's rows, e.g. gen-data's train/success.csv (every labelled grasp)")
      ->check(CLI::ExistingFile);
  train->add_option("--ranker-csv", train_args.ranker_csv_path,
                    "fit the within-object success ranker (step 5d) on this table's rows (the GP's metric columns, "
                    "success, the --group column), e.g. a larger gen-data set's train/success.csv")
      ->check(CLI::ExistingFile);
  train->add_option("--gripper", train_args.gripper, "gripper the data was recorded with")->capture_default_str();
  train->add_option("--seed", train_args.seed, "seed of every random choice")->capture_default_str();
  train->add_option("--splits", train_args.splits, "LMNN vs Euclidean evaluation splits")->capture_default_str();
  train->add_option("--created-time", train_args.created_time, "RFC 3339 time stored in the model (default now)");
  train->add_option("--ranker-form", train_args.ranker_form,
                    "within-object success ranker (step 5d): linear, quadratic (squares and products of the metrics), or "
                    "select (form and L2 by object-grouped CV: linear and quadratic at L2 0.001, 0.01, 0.03, 0.1)")
      ->capture_default_str();
  train->add_option("--ranker-l2", train_args.ranker_l2, "the ranker's L2 penalty (> 0; not with select)")->capture_default_str();
  train->add_option("--ranker-clip", train_args.ranker_clip,
                    "quadratic ranker: the metrics' z-scores are clipped to +-this before squares and products (> 0)")
      ->capture_default_str();
  train->add_option("--kde-input-floor", train_args.kde_input_floor,
                    "KDE: each kernel sd >= this in input units (sd of a standardized feature, fraction of a "
                    "histogram bin; 0 = off; models/metric/kde_ranker.h)")
      ->capture_default_str();
  train->add_option("--lmnn-max-iterations", train_args.lmnn_max_iterations,
                    "step budget of each LMNN descent (>= 1); the model card says whether the final fit converged")
      ->capture_default_str();
  bool train_quiet = false;
  train->add_flag("--quiet", train_quiet, "no progress indicator");
  PredictArgs predict_args;
  CLI::App* predict = app.add_subcommand("predict", "predict with a task model on a CSV table (local)");
  predict->add_option("--model", predict_args.model_path, "model directory (with model.pb) or file")->required();
  predict->add_option("--csv", predict_args.csv_path, "table with the model's feature columns")->required()
      ->check(CLI::ExistingFile);
  predict->add_option("--metric-prefix", predict_args.metric_prefix, "prefix of metric columns")->capture_default_str();

  EvalArgs ev;
  std::string ev_tasks;
  CLI::App* eval = app.add_subcommand(
      "eval", "measure the served models on a held-out gen-data set: k-NN, GP AUC, shake test, teacher (report)");
  eval->add_option("--data", ev.data_dir, "gen-data directory of held-out objects")->required()->check(CLI::ExistingDirectory);
  eval->add_option("--out", ev.out_dir, "report directory (report.json, report.md, PNGs)")->required();
  eval->add_option("--tasks", ev_tasks, "comma-separated tasks (default: every served task)");
  eval->add_option("--train-manifest", ev.train_manifests,
                   "training data manifest: refuse shared object instances (repeat for every data set the models "
                   "saw, e.g. DATA_MANIFEST.json and GP_DATA_MANIFEST.json)")
      ->check(CLI::ExistingFile);
  eval->add_option("--top", ev.top, "grasps per answer to shake-test")->capture_default_str()->check(CLI::PositiveNumber);
  eval->add_option("--trials", ev.trials, "shake-test trials per grasp")->capture_default_str()->check(CLI::PositiveNumber);
  eval->add_option("--candidates", ev.candidates, "ScoreGrasps num_candidates (0 = server default)")
      ->check(CLI::NonNegativeNumber);
  eval->add_option("--seed", ev.seed, "seed of every random choice")->capture_default_str();
  eval->add_option("--max-clouds", ev.max_clouds, "clouds of --data to run through the service (0 = all)")
      ->check(CLI::NonNegativeNumber);
  eval->add_option("--knn-splits", ev.knn_splits, "LMNN vs Euclidean splits by object")->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  eval->add_option("--threads", ev.threads, "k-NN splits fitted at once (0 = one per core; same result for any)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  eval->add_option("--gp-splits", ev.gp_splits, "GP AUC splits by object (0 = skip)")->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  eval->add_option("--real-cloud", ev.real_clouds, "real sensor cloud (repeatable)")->check(CLI::ExistingFile);
  eval->add_option("--reconstruction", ev.reconstruction, "real-cloud object for the shake test: hull, pieces, spheres")
      ->check(CLI::IsMember({"hull", "pieces", "spheres"}))
      ->capture_default_str();
  std::string ev_orders = "kde,combined,combined-rank";
  eval->add_option("--orders", ev_orders,
                   "task-aware orders compared: kde, p, combined, rank, combined-rank, each optionally +validated (the server reorders its "
                   "top grasps by shake tests on the cloud's reconstruction), comma-separated")
      ->capture_default_str();
  eval->add_option("--plane-weak-quantile", ev.plane_weak_quantile,
                   "table band of every ScoreGrasps request: 0 = fixed, q > 0 = hysteresis (unset = the server's default)");
  eval->add_option("--validate-trials", ev.validate_trials, "trials per grasp of a +validated order's server-side shake test")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  eval->add_option("--validate-top", ev.validate_top,
                   "grasps a +validated order shake-tests before the answer's --top are chosen (0 = --top)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  eval->add_option("--pool-trials", ev.pool_trials,
                   "also shake-test every collision-free candidate, this many trials each: the ceiling of any order "
                   "(pairs with a candidate that holds and satisfies the task; 0 = off)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  eval->add_option("--models", ev.models_dir,
                   "model repository of the served models (e.g. models/zoo): also predict the held-out labelled grasps "
                   "with their own files")
      ->check(CLI::ExistingDirectory);
  eval->add_flag("--quiet", ev.quiet, "no progress lines");

  EvalDiffArgs diff_args;
  CLI::App* eval_diff = app.add_subcommand(
      "eval-diff", "paired difference B - A of two eval reports on the same clouds, with bootstrap intervals (local)");
  eval_diff->add_option("--a", diff_args.a, "report A: an eval --out directory or its report.json")->required()
      ->check(CLI::ExistingPath);
  eval_diff->add_option("--b", diff_args.b, "report B (same data and tasks)")->required()->check(CLI::ExistingPath);
  eval_diff->add_option("--method", diff_args.method, "method compared (task:combined, task:kde, geometric, random)")
      ->capture_default_str();
  eval_diff->add_option("--method-b", diff_args.method_b,
                        "B's method when it differs (e.g. task:combined+validated against --method task:combined; B "
                        "may be the same report as A)");
  eval_diff->add_option("--seed", diff_args.seed, "bootstrap seed")->capture_default_str();
  eval_diff->add_flag("--json", diff_args.json, "print JSON instead of a markdown table");

  CLI11_PARSE(app, argc, argv);
  if (*train && train_args.csv_path.empty() && train_args.demos_dir.empty()) {
    std::cerr << "graspctl train: give --csv FILE or --demos DIR\n";
    return kLocalError;
  }
  if (!ev_tasks.empty()) ev.tasks = absl::StrSplit(ev_tasks, ',', absl::SkipEmpty());
  ev.orders = absl::StrSplit(ev_orders, ',', absl::SkipEmpty());
  gen_args.progress = !gen_quiet;
  train_args.progress = !train_quiet;
  if (*sim && timeout->count() == 0) options.timeout_ms = 300'000;
  if (score_voxel >= 0) score_args.voxel_m = score_voxel;
  if (eval_voxel >= 0) eval_args.voxel_m = eval_voxel;

  if (*health) return RunHealth(options, health_service, std::cout, std::cerr);
  if (*tasks) return RunTasks(options, tasks_json, tasks_names, std::cout, std::cerr);
  if (*score) return RunScore(options, score_args, std::cout, std::cerr);
  if (*evaluate) return RunEvaluate(options, eval_args, std::cout, std::cerr);
  if (*sim) return RunSim(options, sim_args, std::cout, std::cerr);
  if (*gen_data) return RunGenData(gen_args, std::cout, std::cerr);
  if (*train) return RunTrain(train_args, std::cout, std::cerr);
  if (*predict) return RunPredict(predict_args, std::cout, std::cerr);
  if (*eval) return RunEval(options, ev, std::cout, std::cerr);
  if (*eval_diff) return RunEvalDiff(diff_args, std::cout, std::cerr);
  return kLocalError;
}
