#include "client/train_command.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/commands.h"
#include "client/gen_data_command.h"
#include "client/report_plots.h"
#include "grasp/features/feature_extractor.h"
#include "client/train_demos.h"
#include "models/io/csv_reader.h"
#include "models/task/model_card.h"
#include "models/task/task_predictor.h"
#include "models/task/trainer.h"
#include "server/task_model_file.h"

namespace graspd::client {
namespace {

constexpr char kObjectIndexColumn[] = "object_index";  // gen-data's per-task tables

nlohmann::json ConfusionJson(const models::ConfusionMatrix& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.counts.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.counts.cols(); ++c) row.push_back(m.counts(r, c));
    rows.push_back(row);
  }
  return {{"classes", m.classes}, {"counts", rows}, {"accuracy", m.counts.size() ? m.Accuracy() : 0.0}};
}

nlohmann::json ReportJson(const models::TrainedTaskModel& model, const models::TrainingReport& r) {
  nlohmann::json weights = nlohmann::json::object();
  for (Eigen::Index d = 0; d < r.feature_weights.size(); ++d) {
    weights[d < static_cast<Eigen::Index>(model.feature_names.size()) ? model.feature_names[d]
                                                                      : absl::StrCat("feature_", d)] =
        r.feature_weights[d];
  }
  nlohmann::json roc = nlohmann::json::array();
  for (const models::RocPoint& p : r.gp_roc) roc.push_back({p.false_positive_rate, p.true_positive_rate});
  nlohmann::json selected = nlohmann::json::array();
  for (int j : r.selected_metrics) {
    selected.push_back(j >= 0 && j < static_cast<int>(model.metric_names.size()) ? model.metric_names[j]
                                                                                   : absl::StrCat(j));
  }
  nlohmann::json out = {
      {"task", model.task},
      {"data_hash", model.data_hash},
      {"created_time", model.created_time},
      {"knn",
       {{"lmnn_accuracy_mean", r.knn.lmnn_mean},
        {"lmnn_accuracy_sd", r.knn.lmnn_sd},
        {"euclidean_accuracy_mean", r.knn.euclidean_mean},
        {"euclidean_accuracy_sd", r.knn.euclidean_sd},
        {"splits", r.knn.lmnn_accuracy.size()},
        {"lmnn_confusion", ConfusionJson(r.knn.lmnn_confusion)},
        {"euclidean_confusion", ConfusionJson(r.knn.euclidean_confusion)}}},
      {"lmnn_feature_weights", weights},
      {"lmnn_shrinkage", r.lmnn_shrinkage},
      {"has_gp", r.has_gp}};  // no wall time here: the report is part of the reproducible model directory
  if (r.has_gp) {
    out["gp"] = {{"auc_mean", r.gp_auc_mean},
                 {"auc_sd", r.gp_auc_sd},
                 {"auc_per_split", r.gp_auc},
                 {"roc_fpr_tpr", roc},
                 {"confusion", ConfusionJson(r.gp_confusion)},
                 {"selected_metrics", selected},
                 {"log_marginal_likelihood", r.gp_log_marginal}};
  }
  // Object-grouped model selection (trainer step 5, our addition).
  nlohmann::json selection = {{"knn_folds_used", r.knn_selection_folds_used}, {"gp_folds_used", r.gp_selection_folds_used}};
  if (r.knn_selection_folds_used > 0) {
    nlohmann::json c = nlohmann::json::array();
    for (std::size_t i = 0; i < r.shrinkage_grid.size(); ++i) {
      c.push_back({{"lambda", r.shrinkage_grid[i]}, {"grouped_cv_accuracy", r.shrinkage_cv_accuracy[i]}});
    }
    selection["lmnn_shrinkage_candidates"] = c;
    nlohmann::json t = nlohmann::json::array();
    for (std::size_t i = 0; i < r.vote_threshold_cv_satisfied.size(); ++i) {
      t.push_back({{"min_positive", i + 1},
                   {"grouped_cv_answered", r.vote_threshold_cv_answered[i]},
                   {"grouped_cv_top1_satisfied", r.vote_threshold_cv_satisfied[i]}});
    }
    selection["vote_threshold_candidates"] = t;
  }
  if (r.gp_selection_folds_used > 0) {
    nlohmann::json c = nlohmann::json::array();
    for (std::size_t i = 0; i < r.gp_variants.size(); ++i) {
      nlohmann::json e = {{"num_selected_metrics", r.gp_variants[i].num_selected_metrics},
                          {"num_components", r.gp_variants[i].num_components}};
      e["grouped_cv_auc"] = std::isfinite(r.gp_variant_cv_auc[i]) ? nlohmann::json(r.gp_variant_cv_auc[i]) : nlohmann::json();
      c.push_back(e);
    }
    selection["gp_variant_candidates"] = c;
  }
  selection["lmnn_shrinkage"] = r.lmnn_shrinkage;
  selection["knn_min_positive"] = r.knn_min_positive;  // 0 = majority rule
  selection["gp_num_selected_metrics"] = r.gp_variant.num_selected_metrics;
  selection["gp_num_components"] = r.gp_variant.num_components;
  if (r.rank_weight_objects > 0) {
    nlohmann::json w = nlohmann::json::array();
    for (std::size_t i = 0; i < r.rank_weight_cv_held_satisfied.size(); ++i) {
      w.push_back({{"kde_weight", r.rank_weight_grid[i]},
                   {"grouped_cv_top1_held_satisfied", r.rank_weight_cv_held_satisfied[i]},
                   {"grouped_cv_top1_satisfied", r.rank_weight_cv_satisfied[i]},
                   {"grouped_cv_top1_held", r.rank_weight_cv_held[i]}});
    }
    selection["rank_kde_weight_candidates"] = w;
    selection["rank_kde_weight_objects"] = r.rank_weight_objects;
    selection["rank_kde_weight_best"] = r.rank_weight_best;
    selection["rank_kde_weight_sign_test"] = {
        {"wins", r.rank_weight_wins}, {"losses", r.rank_weight_losses}, {"p", r.rank_weight_sign_test_p}};
  }
  selection["rank_kde_weight"] = r.rank_kde_weight;  // 0.5 when step 5e did not run
  out["grouped_selection"] = selection;
  if (r.has_ranker) {
    nlohmann::json ranker = {{"pairs", r.ranker.pairs}, {"objects", r.ranker.groups_used}};
    if (r.ranker.form == models::RankerForm::kQuadratic) ranker["form"] = "quadratic";  // linear: as before
    ranker["grouped_cv_auc_within_object"] =
        std::isfinite(r.ranker_cv_within_auc) ? nlohmann::json(r.ranker_cv_within_auc) : nlohmann::json();
    if (!r.ranker_candidates.empty()) {  // step 5d's selection (absent: a fixed form, as before)
      nlohmann::json cands = nlohmann::json::array();
      for (std::size_t c = 0; c < r.ranker_candidates.size(); ++c) {
        const double auc = r.ranker_candidate_cv_within_auc[c];
        nlohmann::json cand = {{"form", models::RankerFormName(r.ranker_candidates[c].form)},
                               {"l2", r.ranker_candidates[c].l2},
                               {"grouped_cv_auc_within_object", std::isfinite(auc) ? nlohmann::json(auc) : nlohmann::json()}};
        if (r.ranker_candidates[c].form == models::RankerForm::kQuadratic) cand["clip"] = r.ranker_candidates[c].clip;
        cands.push_back(cand);
      }
      ranker["candidates"] = cands;
      ranker["l2"] = r.ranker_options.l2;
      ranker["chosen"] = r.ranker_chosen;
      ranker["rows"] = r.ranker_rows;
    }
    ranker["weights"] = std::vector<double>(r.ranker.weights.data(), r.ranker.weights.data() + r.ranker.weights.size());
    out["success_ranker"] = ranker;
  }
  return out;
}

// Train's progress (TrainOptions::progress: stage + fraction of the whole fit) drawn with
// gen-data's bar (ProgressBar in gen_data_command.h), on stderr only when it is a terminal
// (a pipe or a log file gets no carriage-return noise); redrawn at most every 100 ms.
class TrainProgressBar {
 public:
  TrainProgressBar(bool wanted, std::ostream& err)
      : on_(wanted && &err == &std::cerr && isatty(STDERR_FILENO) == 1), err_(err),
        start_(std::chrono::steady_clock::now()) {}
  ~TrainProgressBar() { Finish(); }

  models::TrainOptions::ProgressCallback Callback() {
    if (!on_) return {};
    return [this](const std::string& stage, double fraction) { Draw(stage, fraction); };
  }
  void Finish() {
    if (drawn_) err_ << "\n" << std::flush;
    drawn_ = false;
  }

 private:
  void Draw(const std::string& stage, double fraction) {
    const auto now = std::chrono::steady_clock::now();
    if (drawn_ && fraction < 1.0 && now - last_draw_ < std::chrono::milliseconds(100)) return;
    last_draw_ = now;
    const double s = std::chrono::duration<double>(now - start_).count();
    // The "[###...]" part of gen-data's bar, then this command's own text.
    std::string bar = ProgressBar(static_cast<std::size_t>(std::lround(1000.0 * fraction)), 1000, s);
    bar = bar.substr(0, bar.find(']') + 1);
    const std::string eta =
        fraction > 0.02 && fraction < 1.0 ? absl::StrFormat(", ETA %.0f s", s * (1.0 / fraction - 1.0)) : "";
    err_ << "\r" << bar << absl::StrFormat(" %3.0f%% %-16s %.1f s%s   ", 100.0 * fraction, stage, s, eta)
         << std::flush;
    drawn_ = true;
  }

  bool on_;
  std::ostream& err_;
  std::chrono::steady_clock::time_point start_, last_draw_;
  bool drawn_ = false;
};

}  // namespace

// A --group cell as an object id; `where` ("FILE line N") prefixes the error.
static absl::StatusOr<int> GroupId(double g, const std::string& column, const std::string& where) {
  if (g != std::floor(g) || std::abs(g) > 2e9) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": --group column '", column, "' is ", g, ", need an integer id"));
  }
  return static_cast<int>(g);
}

// The training set from --csv (mode a): every column but the label, success, metric and
// ignored columns is a feature.
static absl::StatusOr<models::TrainingSet> TrainingSetFromCsv(const TrainArgs& args) {
  absl::StatusOr<models::NumericTable> table = models::ReadNumericCsv(args.csv_path);
  if (!table.ok()) return table.status();
  models::CsvTrainingColumns columns;
  columns.task_label_column = args.label_column;
  if (table->ColumnIndex(args.success_column) >= 0) columns.success_column = args.success_column;
  else columns.success_column.clear();
  for (absl::string_view c : absl::StrSplit(args.ignore, ',', absl::SkipEmpty())) columns.ignore_columns.emplace_back(c);
  // The group column, and gen-data's object_index even without --group, are never features.
  int group_index = -1;
  if (!args.group_column.empty()) {
    group_index = table->ColumnIndex(args.group_column);
    if (group_index < 0) {
      return absl::InvalidArgumentError(absl::StrCat("--group column '", args.group_column, "' is not a column of ",
                                                     args.csv_path, " (gen-data's tables have 'object_index')"));
    }
    columns.ignore_columns.push_back(args.group_column);
  }
  if (args.group_column != kObjectIndexColumn && table->ColumnIndex(kObjectIndexColumn) >= 0) {
    columns.ignore_columns.push_back(kObjectIndexColumn);
  }
  for (const std::string& c : table->columns) {
    if (!args.metric_prefix.empty() && absl::StartsWith(c, args.metric_prefix)) columns.metric_columns.push_back(c);
    else if (grasp::IsHistogramFeature(c)) columns.histogram_columns.push_back(c);
  }
  if (columns.success_column.empty()) columns.metric_columns.clear();  // no success labels: no GP
  absl::StatusOr<models::TrainingSet> data = models::TrainingSetFromTable(*table, columns, args.csv_path);
  if (!data.ok()) return data.status();
  for (std::string& m : data->metric_names) {
    if (absl::StartsWith(m, args.metric_prefix)) m = m.substr(args.metric_prefix.size());
  }
  if (group_index >= 0) {
    data->groups.resize(table->values.rows());
    for (Eigen::Index r = 0; r < table->values.rows(); ++r) {
      absl::StatusOr<int> g = GroupId(table->values(r, group_index), args.group_column,
                                      absl::StrCat(args.csv_path, " line ", table->lines[static_cast<std::size_t>(r)]));
      if (!g.ok()) return g.status();
      data->groups[r] = *g;
    }
    if (data->metrics.size() > 0) data->metric_groups = data->groups;  // metrics come from the same rows
  }
  if (data->metrics.size() > 0) {  // the feature rows' own metrics and shake tests (trainer step 5e)
    data->feature_metrics = data->metrics;
    data->feature_success = data->success_labels;
  }
  return data;
}

// Metric rows of another table (--gp-csv, --ranker-csv): quality metrics, success labels and
// (with --group) the group of each row.
struct MetricRows {
  Eigen::MatrixXd metrics;
  Eigen::VectorXi labels, groups;
  std::vector<std::string> names;
};

// Its metric columns are `metric_names`, with or without the prefix; with no names, every
// prefixed column (or, if none, every column but the success and group columns and gen-data's
// object_index). `flag` names the option in errors.
static absl::StatusOr<MetricRows> ReadMetricRowsCsv(const TrainArgs& args, const std::string& flag, const std::string& src,
                                                    const std::vector<std::string>& metric_names) {
  absl::StatusOr<models::NumericTable> table = models::ReadNumericCsv(src);
  if (!table.ok()) return table.status();
  const int success = table->ColumnIndex(args.success_column);
  if (success < 0) {
    return absl::InvalidArgumentError(absl::StrCat(flag, " ", src, ": no success column '", args.success_column, "'"));
  }
  const int group = args.group_column.empty() ? -1 : table->ColumnIndex(args.group_column);
  if (!args.group_column.empty() && group < 0) {
    return absl::InvalidArgumentError(absl::StrCat(flag, " ", src, ": no --group column '", args.group_column,
                                                   "' (gen-data writes object_index into train/success.csv)"));
  }
  std::vector<int> cols;
  MetricRows rows;
  if (!metric_names.empty()) {
    for (const std::string& n : metric_names) {
      int c = table->ColumnIndex(n);
      if (c < 0) c = table->ColumnIndex(args.metric_prefix + n);
      if (c < 0) {
        return absl::InvalidArgumentError(
            absl::StrCat(flag, " ", src, ": no column for metric '", n, "' (nor '", args.metric_prefix, n, "')"));
      }
      cols.push_back(c);
      rows.names.push_back(n);
    }
  } else {
    bool prefixed = false;
    for (const std::string& c : table->columns) prefixed = prefixed || absl::StartsWith(c, args.metric_prefix);
    for (int c = 0; c < static_cast<int>(table->columns.size()); ++c) {
      const std::string& n = table->columns[static_cast<std::size_t>(c)];
      if (c == success || c == group || n == kObjectIndexColumn) continue;
      if (prefixed && !absl::StartsWith(n, args.metric_prefix)) continue;
      cols.push_back(c);
      rows.names.push_back(prefixed ? n.substr(args.metric_prefix.size()) : n);
    }
    if (cols.empty()) return absl::InvalidArgumentError(absl::StrCat(flag, " ", src, ": no metric columns"));
  }
  const Eigen::Index n = table->values.rows();
  if (n == 0) return absl::InvalidArgumentError(absl::StrCat(flag, " ", src, ": no rows"));
  rows.metrics.resize(n, static_cast<Eigen::Index>(cols.size()));
  rows.labels.resize(n);
  rows.groups.resize(group >= 0 ? n : 0);
  for (Eigen::Index r = 0; r < n; ++r) {
    const int line = table->lines[static_cast<std::size_t>(r)];
    for (std::size_t j = 0; j < cols.size(); ++j) rows.metrics(r, static_cast<Eigen::Index>(j)) = table->values(r, cols[j]);
    const double y = table->values(r, success);
    if (y != 0.0 && y != 1.0) {
      return absl::InvalidArgumentError(
          absl::StrCat(flag, " ", src, " line ", line, ": success '", args.success_column, "' is ", y, ", not 0 or 1"));
    }
    rows.labels[r] = static_cast<int>(y);
    if (group >= 0) {
      absl::StatusOr<int> g = GroupId(table->values(r, group), args.group_column, absl::StrCat(flag, " ", src, " line ", line));
      if (!g.ok()) return g.status();
      rows.groups[r] = *g;
    }
  }
  return rows;
}

// --gp-csv: replaces data's GP rows (metrics, success labels, metric groups) by those of
// another table; a training set without metrics takes the table's metric columns.
static absl::Status ReplaceGpRowsFromCsv(const TrainArgs& args, models::TrainingSet* data) {
  absl::StatusOr<MetricRows> rows = ReadMetricRowsCsv(args, "--gp-csv", args.gp_csv_path, data->metric_names);
  if (!rows.ok()) return rows.status();
  data->metrics = std::move(rows->metrics);
  data->success_labels = std::move(rows->labels);
  data->metric_names = std::move(rows->names);
  data->metric_groups = std::move(rows->groups);
  return absl::OkStatus();
}

// --ranker-csv: the success ranker's own rows (trainer step 5d), in the GP's metric columns.
static absl::Status SetRankerRowsFromCsv(const TrainArgs& args, models::TrainingSet* data) {
  if (args.group_column.empty()) {
    return absl::InvalidArgumentError("--ranker-csv needs --group: the ranker pairs grasps of one object");
  }
  if (data->metric_names.empty()) {
    return absl::InvalidArgumentError("--ranker-csv needs the GP's metric columns (m_* in --csv, or --gp-csv)");
  }
  absl::StatusOr<MetricRows> rows = ReadMetricRowsCsv(args, "--ranker-csv", args.ranker_csv_path, data->metric_names);
  if (!rows.ok()) return rows.status();
  data->ranker_metrics = std::move(rows->metrics);
  data->ranker_success = std::move(rows->labels);
  data->ranker_groups = std::move(rows->groups);
  return absl::OkStatus();
}

int RunTrain(const TrainArgs& args, std::ostream& out, std::ostream& err) {
  if (args.task.empty()) {
    err << "graspctl train: --task is required (the model's task name)\n";
    return kLocalError;
  }
  if (!args.demos_dir.empty() && !args.group_column.empty()) {
    err << "graspctl train: --group works with --csv only\n";
    return kLocalError;
  }
  absl::StatusOr<models::TrainingSet> data;
  if (!args.demos_dir.empty()) {
    // Mode b: demonstration clouds + grasps, features and metrics by the core.
    DemoDirOptions demo;
    demo.label_column = args.label_column;
    demo.success_column = args.success_column;
    demo.remove_table_plane = args.remove_plane;
    demo.seed = args.seed;
    DemoDirSummary summary;
    data = TrainingSetFromDemoDir(args.demos_dir, demo, &summary);
    if (data.ok()) {
      out << "read " << summary.rows << " demonstrations on " << summary.clouds << " clouds from " << args.demos_dir
          << " (" << summary.skipped << " rows without a label skipped, " << summary.colliding
          << " demonstrations the collision check rejects, kept)\n";
    }
  } else {
    data = TrainingSetFromCsv(args);
  }
  if (data.ok() && !args.gp_csv_path.empty()) {
    if (absl::Status s = ReplaceGpRowsFromCsv(args, &*data); !s.ok()) data = s;
  }
  if (data.ok() && !args.ranker_csv_path.empty()) {
    if (absl::Status s = SetRankerRowsFromCsv(args, &*data); !s.ok()) data = s;
  }
  if (!data.ok()) {
    err << "graspctl train: " << data.status().message() << "\n";
    return kLocalError;
  }
  models::TrainOptions options;
  options.task = args.task;
  options.gripper = args.gripper;
  options.seed = args.seed;
  options.evaluation_splits = args.splits;
  options.created_time = args.created_time;
  if (args.ranker_form == "quadratic") {
    options.ranker.form = models::RankerForm::kQuadratic;
  } else if (args.ranker_form == "select") {
    options.ranker_candidates = models::RankerSelectionGrid();
  } else if (args.ranker_form != "linear") {
    err << "graspctl train: --ranker-form must be linear, quadratic or select, got '" << args.ranker_form << "'\n";
    return kLocalError;
  }
  if (!(args.ranker_l2 > 0.0) || !(args.ranker_clip > 0.0)) {
    err << "graspctl train: --ranker-l2 and --ranker-clip must be > 0, got " << args.ranker_l2 << " and " << args.ranker_clip
        << "\n";
    return kLocalError;
  }
  options.ranker.l2 = args.ranker_l2;
  options.ranker.clip = args.ranker_clip;
  for (models::PairwiseRankerOptions& c : options.ranker_candidates) c.clip = args.ranker_clip;
  if (!std::isfinite(args.kde_input_floor) || args.kde_input_floor < 0.0) {
    err << "graspctl train: --kde-input-floor must be finite and >= 0, got " << args.kde_input_floor << "\n";
    return kLocalError;
  }
  options.kde.input_floor = args.kde_input_floor;
  if (args.lmnn_max_iterations < 1) {
    err << "graspctl train: --lmnn-max-iterations must be >= 1, got " << args.lmnn_max_iterations << "\n";
    return kLocalError;
  }
  options.lmnn.max_iterations = args.lmnn_max_iterations;
  TrainProgressBar bar(args.progress, err);
  options.progress = bar.Callback();
  absl::StatusOr<models::TrainResult> result = models::Train(*data, options);
  bar.Finish();
  if (!result.ok()) {
    err << "graspctl train: " << result.status().message() << "\n";
    return kLocalError;
  }
  if (!args.group_column.empty()) result->model.training_options["group_column"] = args.group_column;
  if (!args.gp_csv_path.empty()) {
    result->model.training_options["gp_csv"] = std::filesystem::path(args.gp_csv_path).filename().string();
  }
  if (!args.ranker_csv_path.empty()) {
    result->model.training_options["ranker_csv"] = std::filesystem::path(args.ranker_csv_path).filename().string();
  }
  const std::filesystem::path dir = std::filesystem::path(args.out_root) / args.task / args.version;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    err << "graspctl train: cannot create '" << dir.string() << "': " << ec.message() << "\n";
    return kLocalError;
  }
  if (absl::Status s = server::SaveTaskModel(result->model, (dir / "model.pb").string()); !s.ok()) {
    err << "graspctl train: " << s.message() << "\n";
    return kLocalError;
  }
  const models::TrainingReport& report = result->report;
  std::ofstream((dir / "report.json")) << ReportJson(result->model, report).dump(2) << "\n";
  std::ofstream((dir / "MODEL_CARD.md")) << models::ModelCardMarkdown(result->model, report);
  std::vector<absl::Status> plots;
  plots.push_back(PlotWeights(report.feature_weights, result->model.feature_names, 25,
                              absl::StrCat(args.task, ": LMNN feature weights"), (dir / "weights.png").string()));
  if (report.knn.lmnn_confusion.counts.size() > 0) {
    plots.push_back(PlotConfusion(report.knn.lmnn_confusion, absl::StrCat(args.task, ": LMNN 5-NN, pooled test splits"),
                                  (dir / "confusion.png").string()));
  }
  if (report.has_gp && !report.gp_roc.empty()) {
    plots.push_back(PlotRoc(report.gp_roc, report.gp_auc_mean, absl::StrCat(args.task, ": GP P(success)"),
                            (dir / "roc.png").string()));
  }
  for (const absl::Status& s : plots) {
    if (!s.ok()) err << "graspctl train: plot: " << s.message() << "\n";
  }
  out << "wrote " << dir.string() << "/model.pb (" << data->features.rows() << " demonstrations, "
      << data->features.cols() << " features" << (report.has_gp ? absl::StrCat(", GP on ", data->metrics.rows(), " rows") : ", no GP")
      << ")\n";
  if (!report.knn.lmnn_accuracy.empty()) {
    out << absl::StrFormat("  5-NN accuracy over %d random 70/30 splits: LMNN %.3f +- %.3f, Euclidean %.3f +- %.3f\n",
                           report.knn.lmnn_accuracy.size(), report.knn.lmnn_mean, report.knn.lmnn_sd,
                           report.knn.euclidean_mean, report.knn.euclidean_sd);
  }
  if (report.knn_selection_folds_used > 0) {
    out << "  grouped CV (" << report.knn_selection_folds_used << " folds by " << args.group_column
        << ") 5-NN accuracy by LMNN shrinkage:";
    for (std::size_t i = 0; i < report.shrinkage_grid.size(); ++i) {
      out << absl::StrFormat(" %g:%.3f", report.shrinkage_grid[i], report.shrinkage_cv_accuracy[i]);
    }
    out << absl::StrFormat(" -> lambda %g\n", report.lmnn_shrinkage);
    if (!report.vote_threshold_cv_satisfied.empty()) {
      out << "  grouped CV top-1 satisfied by vote threshold:";
      for (std::size_t i = 0; i < report.vote_threshold_cv_satisfied.size(); ++i) {
        out << absl::StrFormat(" %d:%.3f", i + 1, report.vote_threshold_cv_satisfied[i]);
      }
      out << " -> " << report.knn_min_positive << " of " << report.vote_threshold_cv_satisfied.size() << "\n";
    }
  }
  if (report.gp_selection_folds_used > 0) {
    out << "  grouped CV GP AUC by metrics x components:";
    for (std::size_t i = 0; i < report.gp_variants.size(); ++i) {
      out << absl::StrFormat(" %dx%d:%.3f", report.gp_variants[i].num_selected_metrics, report.gp_variants[i].num_components,
                             report.gp_variant_cv_auc[i]);
    }
    out << absl::StrFormat(" -> %dx%d\n", report.gp_variant.num_selected_metrics, report.gp_variant.num_components);
  }
  if (report.has_gp) out << absl::StrFormat("  GP AUC %.3f +- %.3f\n", report.gp_auc_mean, report.gp_auc_sd);
  if (report.has_ranker) {
    out << absl::StrFormat("  within-object success ranker on %d objects: grouped CV AUC within objects %.3f\n",
                           report.ranker.groups_used, report.ranker_cv_within_auc);
  }
  if (!report.ranker_candidates.empty()) {
    out << "  grouped CV ranker AUC within objects by form and L2:";
    for (std::size_t i = 0; i < report.ranker_candidates.size(); ++i) {
      out << absl::StrFormat(" %s:%g:%.3f", models::RankerFormName(report.ranker_candidates[i].form),
                             report.ranker_candidates[i].l2, report.ranker_candidate_cv_within_auc[i]);
    }
    out << absl::StrFormat(" -> %s %g (%lld rows)\n", models::RankerFormName(report.ranker_options.form),
                           report.ranker_options.l2, report.ranker_rows);
  }
  if (report.rank_weight_objects > 0) {
    out << "  grouped CV top-1 held and satisfied by KDE weight in combined-rank:";
    for (std::size_t i = 0; i < report.rank_weight_cv_held_satisfied.size(); ++i) {
      out << absl::StrFormat(" %g:%.3f", report.rank_weight_grid[i], report.rank_weight_cv_held_satisfied[i]);
    }
    out << absl::StrFormat(" -> %g (%d objects; best %g wins %d, loses %d against 0.5, sign test p %.3g)\n",
                           report.rank_kde_weight, report.rank_weight_objects, report.rank_weight_best,
                           report.rank_weight_wins, report.rank_weight_losses, report.rank_weight_sign_test_p);
  }
  out << absl::StrFormat("  trained in %.1f s\n", report.seconds);
  return kOk;
}

int RunPredict(const PredictArgs& args, std::ostream& out, std::ostream& err) {
  std::string path = args.model_path;
  if (std::filesystem::is_directory(path)) path = (std::filesystem::path(path) / "model.pb").string();
  absl::StatusOr<models::TrainedTaskModel> model = server::LoadTaskModel(path);
  if (!model.ok()) {
    err << "graspctl predict: " << model.status().message() << "\n";
    return kLocalError;
  }
  absl::StatusOr<models::TaskPredictor> predictor = models::TaskPredictor::Create(*model);
  if (!predictor.ok()) {
    err << "graspctl predict: " << predictor.status().message() << "\n";
    return kLocalError;
  }
  absl::StatusOr<models::NumericTable> table = models::ReadNumericCsv(args.csv_path);
  if (!table.ok()) {
    err << "graspctl predict: " << table.status().message() << "\n";
    return kLocalError;
  }
  auto take = [&](const std::vector<std::string>& names, bool metrics, Eigen::MatrixXd* m) -> bool {
    m->resize(table->values.rows(), static_cast<Eigen::Index>(names.size()));
    for (std::size_t j = 0; j < names.size(); ++j) {
      int c = table->ColumnIndex(names[j]);
      if (c < 0 && metrics) c = table->ColumnIndex(args.metric_prefix + names[j]);
      if (c < 0) {
        err << "graspctl predict: " << args.csv_path << " has no column '" << names[j] << "' (the model's "
            << (metrics ? "metric" : "feature") << " " << j << ")\n";
        return false;
      }
      m->col(static_cast<Eigen::Index>(j)) = table->values.col(c);
    }
    return true;
  };
  Eigen::MatrixXd features, metrics;
  if (!take(model->feature_names, false, &features)) return kLocalError;
  bool have_metrics = !model->metric_names.empty();
  for (const std::string& n : model->metric_names) {
    have_metrics = have_metrics && (table->ColumnIndex(n) >= 0 || table->ColumnIndex(args.metric_prefix + n) >= 0);
  }
  if (have_metrics && !take(model->metric_names, true, &metrics)) return kLocalError;
  models::PredictOptions options;
  options.score_rejected = true;
  absl::StatusOr<models::TaskPredictionBatch> batch = predictor->Predict(features, metrics, options);
  if (!batch.ok()) {
    err << "graspctl predict: " << batch.status().message() << "\n";
    return kLocalError;
  }
  auto num = [](double v) { return std::isfinite(v) ? absl::StrFormat("%.9g", v) : std::string(); };
  out << "predicted,p_success,variance,knn_vote,kde_loglik,success_rank\n";
  for (Eigen::Index i = 0; i < features.rows(); ++i) {
    out << batch->knn_label[i] << "," << (batch->has_gp ? num(batch->p_success[i]) : "") << ","
        << (batch->has_gp ? num(batch->latent_variance[i]) : "") << "," << num(batch->knn_vote[i]) << ","
        << num(batch->kde_log_likelihood[i]) << "," << (batch->has_gp ? num(batch->success_rank[i]) : "") << "\n";
  }
  return kOk;
}

}  // namespace graspd::client
