#include "models/task/trainer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <random>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "models/eval/group_splits.h"
#include "models/eval/random_splits.h"
#include "models/eval/split_rows.h"
#include "models/metric/knn_classifier.h"
#include "models/metric/standardizer.h"
#include "models/stats/incomplete_beta.h"
#include "models/stats/pca.h"
#include "models/task/task_predictor.h"

namespace graspd::models {
namespace {

// Seeds of the independent random streams, all derived from TrainOptions::seed.
constexpr std::uint64_t kLmnnStream = 101, kKnnSplitStream = 202, kGpStream = 303, kGpSplitStream = 404,
                        kGpSubsetStream = 505, kKnnFoldStream = 606, kGpFoldStream = 707;

// Labels must be 0/1 with both classes; `min_per_class` of each.
absl::Status CheckBinaryLabels(const Eigen::VectorXi& labels, const char* what, int min_per_class) {
  int ones = 0;
  for (Eigen::Index i = 0; i < labels.size(); ++i) {
    if (labels[i] != 0 && labels[i] != 1) {
      return absl::InvalidArgumentError(absl::StrCat(what, " row ", i, " is ", labels[i], " (need 0 or 1)"));
    }
    ones += labels[i];
  }
  const int n = static_cast<int>(labels.size());
  if (ones == 0 || ones == n) {
    return absl::InvalidArgumentError(absl::StrCat(what, ": all ", n, " rows are class ", ones == 0 ? 0 : 1,
                                                   "; training needs both classes (0 and 1)"));
  }
  if (ones < min_per_class || n - ones < min_per_class) {
    return absl::InvalidArgumentError(absl::StrCat(what, ": ", ones, " rows of class 1 and ", n - ones,
                                                   " of class 0; need at least ", min_per_class, " of each"));
  }
  return absl::OkStatus();
}

double MinorityFraction(const Eigen::VectorXi& labels) {
  const double ones = labels.sum();
  return std::min(ones, labels.size() - ones) / static_cast<double>(labels.size());
}

std::vector<std::string> NamesOr(const std::vector<std::string>& names, Eigen::Index count, const char* prefix) {
  if (!names.empty()) return names;
  std::vector<std::string> out;
  for (Eigen::Index d = 0; d < count; ++d) out.push_back(absl::StrCat(prefix, d));
  return out;
}

// Overall progress of Train over weighted stages (TrainOptions::progress). Each stage holds
// `units` sub-fits of `weight` each; a sub-fit reports its own fraction and then exactly 1.
class TrainProgress {
 public:
  struct Stage {
    std::string name;
    int units = 0;        // sub-fits (LMNN or GP fits) in the stage
    double weight = 0.0;  // cost of one sub-fit
  };
  TrainProgress(const TrainOptions::ProgressCallback& callback, std::vector<Stage> stages)
      : callback_(callback), stages_(std::move(stages)) {
    for (const Stage& st : stages_) total_ += st.units * st.weight;
  }
  // Enters stage `name` (reports its start).
  void Begin(const std::string& name) {
    for (std::size_t i = 0; i < stages_.size(); ++i) {
      if (stages_[i].name == name) current_ = static_cast<int>(i);
    }
    unit_ = 0;
    Report(0.0);
  }
  // A sub-fit of the current stage reached `fraction` (1 = that sub-fit finished).
  void Unit(double fraction) {
    Report(fraction);
    if (fraction >= 1.0) ++unit_;
  }
  // A callback for LmnnOptions / GpClassifierOptions (empty when no progress is wanted).
  std::function<void(double)> UnitCallback() {
    if (!callback_) return {};
    return [this](double f) { Unit(f); };
  }
  void Finish() {
    if (callback_) callback_(current_ >= 0 ? stages_[current_].name : "done", 1.0);
  }

 private:
  void Report(double fraction) {
    if (!callback_ || current_ < 0 || !(total_ > 0.0)) return;
    double done = 0.0;
    for (int i = 0; i < current_; ++i) done += stages_[i].units * stages_[i].weight;
    const Stage& st = stages_[current_];
    done += std::min(static_cast<double>(st.units), unit_ + std::min(1.0, std::max(0.0, fraction))) * st.weight;
    // Monotone and < 1 until Finish (a stage may run fewer sub-fits than planned).
    last_ = std::max(last_, std::min(0.999, done / total_));
    callback_(st.name, last_);
  }

  TrainOptions::ProgressCallback callback_;
  std::vector<Stage> stages_;
  double total_ = 0.0, last_ = 0.0;
  int current_ = -1, unit_ = 0;
};

// Step 4 of the header: t-test selection -> PCA -> GP, on one set of metric rows.
struct GpPipeline {
  std::vector<WelchTTestResult> tests;
  std::vector<int> selected;
  Pca pca;
  GpClassifier gp;
  Eigen::VectorXd labels;  // +-1 of the GP's training rows
};

absl::StatusOr<GpPipeline> FitGpPipeline(const Eigen::MatrixXd& metrics, const Eigen::VectorXi& success,
                                         const TrainOptions& options, std::uint64_t seed,
                                         const std::function<void(double)>& progress) {
  GpPipeline out;
  absl::StatusOr<std::vector<WelchTTestResult>> tests = WelchTTestPerColumn(metrics, success);
  if (!tests.ok()) return tests.status();
  out.tests = *std::move(tests);
  out.selected = SelectSmallestP(out.tests, options.num_selected_metrics);
  const Eigen::MatrixXd selected = SelectColumns(metrics, out.selected);
  PcaOptions pca_options;
  pca_options.standardize = true;
  pca_options.num_components = options.num_components;
  absl::StatusOr<Pca> pca = Pca::Fit(selected, pca_options);
  if (!pca.ok()) return pca.status();
  out.pca = *std::move(pca);
  Eigen::MatrixXd U = out.pca.Transform(selected);
  Eigen::VectorXi s = success;
  // Seeded subset of gp_max_points rows (ascending row order) when there are more.
  if (options.gp_max_points > 0 && U.rows() > options.gp_max_points) {
    std::vector<int> order(static_cast<std::size_t>(U.rows()));
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::mt19937_64 rng(seed + kGpSubsetStream);
    std::shuffle(order.begin(), order.end(), rng);
    order.resize(static_cast<std::size_t>(options.gp_max_points));
    std::sort(order.begin(), order.end());
    U = SelectRows(U, order);
    s = SelectEntries(success, order);
    if (absl::Status st = CheckBinaryLabels(s, "GP training subset", 1); !st.ok()) return st;
  }
  // y = 2 s - 1 in {-1, +1}.
  out.labels = (2 * s.array() - 1).cast<double>().matrix();
  GpClassifierOptions gp_options = options.gp;
  gp_options.seed = seed + kGpStream;
  gp_options.progress = progress;
  absl::StatusOr<GpClassifier> gp = GpClassifier::Fit(U, out.labels, gp_options);
  if (!gp.ok()) return gp.status();
  if (!gp->posterior().converged) {
    return absl::InternalError("GP: the Laplace mode did not converge at the chosen hyperparameters");
  }
  out.gp = *std::move(gp);
  return out;
}

Eigen::VectorXd PredictPipeline(const GpPipeline& p, const Eigen::MatrixXd& metrics) {
  return p.gp.Predict(p.pca.Transform(SelectColumns(metrics, p.selected))).probability;
}

bool HasBothClasses(const Eigen::VectorXi& labels, int min_per_class) {
  const int ones = labels.sum();
  return ones >= min_per_class && labels.size() - ones >= min_per_class;
}

// One held-out row of the grouped CV, as steps 5c and 5e need it: its feature row, its object,
// its label, how many of its k neighbours are positive, and its KDE log-likelihood (Eq. 1)
// under the fold's fit.
struct OutOfFoldVote {
  int row = 0;
  int group = 0;
  int label = 0;
  int positives = 0;
  double kde = 0.0;
};

// Step 5c (our addition, see the header): for every threshold t = 1..k, the share of held-out
// objects whose best accepted row by KDE (ties: the earlier row) is task-compatible; an object
// with no accepted row counts as not satisfied, like an empty answer.
void ScoreVoteThresholds(const std::vector<OutOfFoldVote>& rows, int k, TrainingReport* report) {
  std::vector<int> groups;
  for (const OutOfFoldVote& r : rows) groups.push_back(r.group);
  std::sort(groups.begin(), groups.end());
  groups.erase(std::unique(groups.begin(), groups.end()), groups.end());
  report->vote_threshold_cv_satisfied.assign(static_cast<std::size_t>(k), 0.0);
  report->vote_threshold_cv_answered.assign(static_cast<std::size_t>(k), 0.0);
  if (groups.empty()) return;
  for (int t = 1; t <= k; ++t) {
    int satisfied = 0, answered = 0;
    for (int g : groups) {
      const OutOfFoldVote* best = nullptr;
      for (const OutOfFoldVote& r : rows) {
        if (r.group == g && r.positives >= t && (best == nullptr || r.kde > best->kde)) best = &r;
      }
      answered += best != nullptr;
      satisfied += best != nullptr && best->label == 1;
    }
    report->vote_threshold_cv_satisfied[static_cast<std::size_t>(t - 1)] =
        static_cast<double>(satisfied) / static_cast<double>(groups.size());
    report->vote_threshold_cv_answered[static_cast<std::size_t>(t - 1)] =
        static_cast<double>(answered) / static_cast<double>(groups.size());
  }
  // The majority (002's rule) unless a lower threshold satisfies strictly more objects; among
  // those, the strictest. Stricter thresholds are reported, never chosen (see the header).
  const int majority = k / 2 + 1;
  int chosen = majority;
  for (int t = majority - 1; t >= 1; --t) {
    if (report->vote_threshold_cv_satisfied[static_cast<std::size_t>(t - 1)] >
        report->vote_threshold_cv_satisfied[static_cast<std::size_t>(chosen - 1)]) {
      chosen = t;
    }
  }
  report->knn_min_positive = chosen;
}

// Step 5a (our addition, see the header): pooled out-of-fold k-NN accuracy of every shrinkage
// candidate on object-grouped folds; LMNN (002 §2.1) fitted per fold on the training part.
// Also collects step 5c's out-of-fold votes and KDE values per candidate; the chosen
// candidate's go to `chosen_votes` (for step 5e).
absl::Status SelectShrinkage(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels, const Eigen::VectorXi& groups,
                             const std::vector<bool>& mask, const LmnnOptions& lmnn, const TrainOptions& options,
                             TrainingReport* report, std::vector<OutOfFoldVote>* chosen_votes) {
  absl::StatusOr<std::vector<TrainTestSplit>> folds =
      GroupKFolds(groups, options.selection_folds, options.seed + kKnnFoldStream);
  if (!folds.ok()) return folds.status();
  const std::vector<double>& grid = options.lmnn_shrinkage_grid;
  std::vector<long> correct(grid.size(), 0);
  std::vector<std::vector<OutOfFoldVote>> votes(grid.size());
  KdeOptions kde_options = options.kde;
  kde_options.k = options.k;
  long tested = 0;
  for (std::size_t f = 0; f < folds->size(); ++f) {
    const TrainTestSplit& fold = (*folds)[f];
    const Eigen::VectorXi ytr = SelectEntries(labels, fold.train);
    if (!HasBothClasses(ytr, 1) || static_cast<int>(fold.train.size()) < options.k) {
      if (lmnn.progress) lmnn.progress(1.0);  // the planned unit is done
      continue;
    }
    const Eigen::VectorXi yte = SelectEntries(labels, fold.test);
    const Eigen::MatrixXd Xtr_raw = SelectRows(X, fold.train);
    absl::StatusOr<Standardizer> standardizer = Standardizer::Fit(Xtr_raw, mask);
    if (!standardizer.ok()) return standardizer.status();
    const Eigen::MatrixXd Ztr = standardizer->Transform(Xtr_raw);
    const Eigen::MatrixXd Zte = standardizer->Transform(SelectRows(X, fold.test));
    LmnnOptions o = lmnn;
    o.seed = lmnn.seed + 7919 * (f + 1);
    const Eigen::VectorXi gtr = options.lmnn_cross_group ? SelectEntries(groups, fold.train) : Eigen::VectorXi();
    absl::StatusOr<LmnnResult> fit = FitLmnnDiagonal(Ztr, ytr, o, gtr);
    if (!fit.ok()) return fit.status();
    std::vector<int> train_positives;
    for (Eigen::Index i = 0; i < ytr.size(); ++i) {
      if (ytr[i] == 1) train_positives.push_back(static_cast<int>(i));
    }
    for (std::size_t c = 0; c < grid.size(); ++c) {
      const Eigen::VectorXd diagonal = ShrinkTowardEuclidean(fit->diagonal, Ztr, grid[c]);
      absl::StatusOr<KnnClassifier> knn = KnnClassifier::Create(Ztr, ytr, diagonal, options.k);
      if (!knn.ok()) return knn.status();
      const NeighbourTable nb = knn->index().Search(Zte, knn->k());
      const KnnPrediction predicted = knn->PredictFromNeighbours(nb);
      correct[c] += (predicted.labels.array() == yte.array()).count();
      if (!options.select_vote_threshold) continue;
      absl::StatusOr<KdeRanker> kde = KdeRanker::Fit(SelectRows(Ztr, train_positives), diagonal, kde_options);
      if (!kde.ok()) return kde.status();
      const Eigen::VectorXd log_lik = kde->LogLikelihood(Zte);
      const int positive_column = knn->ClassColumn(1);
      for (Eigen::Index i = 0; i < yte.size(); ++i) {
        const double vote = positive_column < 0 ? 0.0 : predicted.votes(i, positive_column);
        const int row = fold.test[static_cast<std::size_t>(i)];
        votes[c].push_back({row, groups[row], yte[i], static_cast<int>(std::lround(vote * nb.k())), log_lik[i]});
      }
    }
    tested += static_cast<long>(yte.size());
    ++report->knn_selection_folds_used;
  }
  report->shrinkage_grid = grid;
  report->shrinkage_cv_accuracy.assign(grid.size(), std::numeric_limits<double>::quiet_NaN());
  if (tested == 0) return absl::OkStatus();  // no usable fold: keep options.lmnn_shrinkage
  int best = 0;
  for (std::size_t c = 0; c < grid.size(); ++c) {
    report->shrinkage_cv_accuracy[c] = static_cast<double>(correct[c]) / static_cast<double>(tested);
    if (correct[c] > correct[static_cast<std::size_t>(best)]) best = static_cast<int>(c);  // ties: smaller lambda
  }
  report->lmnn_shrinkage = grid[static_cast<std::size_t>(best)];
  if (options.select_vote_threshold) ScoreVoteThresholds(votes[static_cast<std::size_t>(best)], options.k, report);
  *chosen_votes = std::move(votes[static_cast<std::size_t>(best)]);
  return absl::OkStatus();
}

// Step 5b (our addition): pooled out-of-fold AUC of every GP input variant (003 §V.B, §V.C) on
// object-grouped folds of the metric rows.
absl::Status SelectGpVariant(const Eigen::MatrixXd& metrics, const Eigen::VectorXi& success,
                             const Eigen::VectorXi& groups, const TrainOptions& options,
                             const std::function<void(double)>& progress, TrainingReport* report) {
  const int M = static_cast<int>(metrics.cols());
  report->gp_variants.clear();
  for (GpInputVariant v : options.gp_variant_grid) {
    v.num_selected_metrics = std::min(v.num_selected_metrics, M);
    v.num_components = std::min(v.num_components, v.num_selected_metrics);
    bool seen = false;
    for (const GpInputVariant& u : report->gp_variants) {
      seen = seen || (u.num_selected_metrics == v.num_selected_metrics && u.num_components == v.num_components);
    }
    if (!seen) report->gp_variants.push_back(v);
  }
  report->gp_variant_cv_auc.assign(report->gp_variants.size(), std::numeric_limits<double>::quiet_NaN());
  report->gp_variant_cv_within_auc = report->gp_variant_cv_auc;
  absl::StatusOr<std::vector<TrainTestSplit>> folds =
      GroupKFolds(groups, options.selection_folds, options.seed + kGpFoldStream);
  if (!folds.ok()) return folds.status();
  std::vector<bool> usable(folds->size());
  for (std::size_t f = 0; f < folds->size(); ++f) {
    usable[f] = HasBothClasses(SelectEntries(success, (*folds)[f].train), 2);
    report->gp_selection_folds_used += usable[f] ? 1 : 0;
  }
  double best_auc = -1.0;
  for (std::size_t v = 0; v < report->gp_variants.size(); ++v) {
    TrainOptions o = options;
    o.num_selected_metrics = report->gp_variants[v].num_selected_metrics;
    o.num_components = report->gp_variants[v].num_components;
    std::vector<double> scores;
    std::vector<int> truth, strata;
    bool failed = false;
    for (std::size_t f = 0; f < folds->size(); ++f) {
      if (!usable[f] || failed) {
        if (progress) progress(1.0);
        continue;
      }
      const TrainTestSplit& fold = (*folds)[f];
      absl::StatusOr<GpPipeline> fit =
          FitGpPipeline(SelectRows(metrics, fold.train), SelectEntries(success, fold.train), o,
                        options.seed + 100000 + 1000 * f, progress);
      if (!fit.ok()) {
        failed = true;
        continue;
      }
      const Eigen::VectorXd p = PredictPipeline(*fit, SelectRows(metrics, fold.test));
      const Eigen::VectorXi y = SelectEntries(success, fold.test);
      scores.insert(scores.end(), p.data(), p.data() + p.size());
      truth.insert(truth.end(), y.data(), y.data() + y.size());
      for (int r : fold.test) strata.push_back(groups[r]);
    }
    if (failed || scores.empty()) continue;
    absl::StatusOr<double> within = StratifiedMannWhitneyAuc(
        Eigen::Map<const Eigen::VectorXd>(scores.data(), static_cast<Eigen::Index>(scores.size())),
        Eigen::Map<const Eigen::VectorXi>(truth.data(), static_cast<Eigen::Index>(truth.size())), strata);
    if (within.ok()) report->gp_variant_cv_within_auc[v] = *within;
    absl::StatusOr<double> auc =
        MannWhitneyAuc(Eigen::Map<const Eigen::VectorXd>(scores.data(), static_cast<Eigen::Index>(scores.size())),
                       Eigen::Map<const Eigen::VectorXi>(truth.data(), static_cast<Eigen::Index>(truth.size())));
    if (!auc.ok()) continue;
    report->gp_variant_cv_auc[v] = *auc;
    if (*auc > best_auc) {  // ties: the earlier grid entry
      best_auc = *auc;
      report->gp_variant_chosen = static_cast<int>(v);
    }
  }
  if (report->gp_variant_chosen >= 0) {
    report->gp_variant = report->gp_variants[static_cast<std::size_t>(report->gp_variant_chosen)];
  }
  return absl::OkStatus();
}

// Pooled out-of-fold within-object AUC of one ranker form on `folds` (NaN: no fold fitted).
double RankerCvWithinAuc(const Eigen::MatrixXd& metrics, const Eigen::VectorXi& success, const Eigen::VectorXi& groups,
                         const std::vector<TrainTestSplit>& folds, const PairwiseRankerOptions& ranker) {
  std::vector<double> scores;
  std::vector<int> truth, strata;
  for (const TrainTestSplit& fold : folds) {
    absl::StatusOr<PairwiseRanker> fit = FitPairwiseRanker(
        SelectRows(metrics, fold.train), SelectEntries(success, fold.train), SelectEntries(groups, fold.train), ranker);
    if (!fit.ok()) continue;  // a training part with no mixed object: the fold adds nothing
    const Eigen::VectorXd r = fit->Score(SelectRows(metrics, fold.test));
    scores.insert(scores.end(), r.data(), r.data() + r.size());
    for (int i : fold.test) {
      truth.push_back(success[i]);
      strata.push_back(groups[i]);
    }
  }
  if (scores.empty()) return std::numeric_limits<double>::quiet_NaN();
  absl::StatusOr<double> within = StratifiedMannWhitneyAuc(
      Eigen::Map<const Eigen::VectorXd>(scores.data(), static_cast<Eigen::Index>(scores.size())),
      Eigen::Map<const Eigen::VectorXi>(truth.data(), static_cast<Eigen::Index>(truth.size())), strata);
  return within.ok() ? *within : std::numeric_limits<double>::quiet_NaN();
}

// Step 5d: the within-object success ranker. Its folds are GroupKFolds over the rows' groups
// with 5b's seed stream (on the metric rows: 5b's folds, the same objects held out). Without
// candidates, options.ranker's out-of-fold AUC is reported; with them, the candidate with the
// highest AUC is chosen (ties: the earlier). Then the fit on all rows.
absl::Status FitSuccessRanker(const Eigen::MatrixXd& metrics, const Eigen::VectorXi& success,
                              const Eigen::VectorXi& groups, const TrainOptions& options, TrainingReport* report) {
  absl::StatusOr<std::vector<TrainTestSplit>> folds =
      GroupKFolds(groups, options.selection_folds, options.seed + kGpFoldStream);
  if (!folds.ok()) return folds.status();
  report->ranker_options = options.ranker;
  if (options.ranker_candidates.empty()) {
    report->ranker_cv_within_auc = RankerCvWithinAuc(metrics, success, groups, *folds, options.ranker);
  } else {
    report->ranker_candidates = options.ranker_candidates;
    for (std::size_t c = 0; c < options.ranker_candidates.size(); ++c) {
      const double auc = RankerCvWithinAuc(metrics, success, groups, *folds, options.ranker_candidates[c]);
      report->ranker_candidate_cv_within_auc.push_back(auc);
      if (std::isfinite(auc) && (report->ranker_chosen < 0 || auc > report->ranker_cv_within_auc)) {
        report->ranker_chosen = static_cast<int>(c);
        report->ranker_cv_within_auc = auc;
      }
    }
    // No candidate scored (no fold had a mixed object): the first, unscored.
    report->ranker_options = options.ranker_candidates[static_cast<std::size_t>(std::max(report->ranker_chosen, 0))];
  }
  absl::StatusOr<PairwiseRanker> fit = FitPairwiseRanker(metrics, success, groups, report->ranker_options);
  if (!fit.ok()) return fit.status();
  report->ranker = *std::move(fit);
  report->ranker_rows = metrics.rows();
  report->has_ranker = true;
  return absl::OkStatus();
}

// Step 5e (our addition, see the header): the weight w of the KDE rank in COMBINED_RANK, from
// 5a's out-of-fold votes at the chosen lambda (`votes`) and a ranker refitted per fold of 5a on
// the training part's feature rows.
absl::Status SelectRankKdeWeight(const TrainingSet& data, const std::vector<OutOfFoldVote>& votes,
                                 const TrainOptions& options, TrainingReport* report) {
  absl::StatusOr<std::vector<TrainTestSplit>> folds =
      GroupKFolds(data.groups, options.selection_folds, options.seed + kKnnFoldStream);
  if (!folds.ok()) return folds.status();
  // Out-of-fold ranker score of every feature row (NaN: its fold's training part had no object
  // with both a held and a dropped row).
  Eigen::VectorXd score = Eigen::VectorXd::Constant(data.features.rows(), std::numeric_limits<double>::quiet_NaN());
  for (const TrainTestSplit& fold : *folds) {
    absl::StatusOr<PairwiseRanker> fit =
        FitPairwiseRanker(SelectRows(data.feature_metrics, fold.train), SelectEntries(data.feature_success, fold.train),
                          SelectEntries(data.groups, fold.train), report->ranker_options);
    if (!fit.ok()) continue;
    const Eigen::VectorXd r = fit->Score(SelectRows(data.feature_metrics, fold.test));
    for (std::size_t i = 0; i < fold.test.size(); ++i) score[fold.test[i]] = r[static_cast<Eigen::Index>(i)];
  }
  const std::vector<double>& grid = options.rank_kde_weight_grid;
  std::vector<int> held_satisfied(grid.size(), 0), satisfied(grid.size(), 0), held(grid.size(), 0);
  std::vector<std::vector<bool>> object_ok(grid.size());  // per weight, per answered object: top-1 held and satisfied
  // The held-out objects, each answered from its accepted rows (5c's threshold).
  const int t = report->knn_min_positive > 0 ? report->knn_min_positive : options.k / 2 + 1;
  std::map<int, std::vector<const OutOfFoldVote*>> accepted;
  for (const OutOfFoldVote& v : votes) {
    if (!std::isfinite(score[v.row])) continue;  // not ranked out of fold: the object is skipped
    std::vector<const OutOfFoldVote*>& rows = accepted[v.group];
    if (v.positives >= t) rows.push_back(&v);
  }
  for (auto& [group, rows] : accepted) {
    if (rows.empty()) continue;  // an empty answer: counts for no weight
    std::stable_sort(rows.begin(), rows.end(), [](const OutOfFoldVote* a, const OutOfFoldVote* b) { return a->kde > b->kde; });
    std::vector<std::size_t> by_rank(rows.size());  // positions in the KDE order, by ranker score
    std::iota(by_rank.begin(), by_rank.end(), std::size_t{0});
    std::stable_sort(by_rank.begin(), by_rank.end(),
                     [&](std::size_t a, std::size_t b) { return score[rows[a]->row] > score[rows[b]->row]; });
    std::vector<double> rank_of(rows.size());
    for (std::size_t r = 0; r < by_rank.size(); ++r) rank_of[by_rank[r]] = static_cast<double>(r);
    for (std::size_t c = 0; c < grid.size(); ++c) {
      const auto borda = [&](std::size_t i) { return grid[c] * static_cast<double>(i) + (1.0 - grid[c]) * rank_of[i]; };
      std::size_t top = 0;  // ties go to the earlier position: the better KDE rank
      for (std::size_t i = 1; i < rows.size(); ++i) {
        if (borda(i) < borda(top)) top = i;
      }
      const bool ok_task = rows[top]->label == 1, ok_held = data.feature_success[rows[top]->row] == 1;
      held_satisfied[c] += ok_task && ok_held;
      object_ok[c].push_back(ok_task && ok_held);
      satisfied[c] += ok_task;
      held[c] += ok_held;
    }
  }
  report->rank_weight_grid = grid;
  report->rank_weight_objects = static_cast<int>(accepted.size());
  if (accepted.empty()) return absl::OkStatus();
  const double objects = static_cast<double>(accepted.size());
  for (std::size_t c = 0; c < grid.size(); ++c) {
    report->rank_weight_cv_held_satisfied.push_back(held_satisfied[c] / objects);
    report->rank_weight_cv_satisfied.push_back(satisfied[c] / objects);
    report->rank_weight_cv_held.push_back(held[c] / objects);
  }
  // The most objects; among those, nearest 0.5 (in the grid, see Validate), then the larger
  // weight. So 0.5 stays unless strictly beaten.
  const auto better = [&](std::size_t a, std::size_t b) {
    if (held_satisfied[a] != held_satisfied[b]) return held_satisfied[a] > held_satisfied[b];
    const double da = std::abs(grid[a] - 0.5), db = std::abs(grid[b] - 0.5);
    return da != db ? da < db : grid[a] > grid[b];
  };
  std::size_t best = 0, half = 0;
  for (std::size_t c = 1; c < grid.size(); ++c) {
    if (better(c, best)) best = c;
    if (grid[c] == 0.5) half = c;
  }
  // A one-sided sign test of the best against 0.5 over the objects where they differ: the best
  // replaces 0.5 only when P(X >= wins), X ~ Binomial(wins + losses, 1/2), is below
  // rank_weight_max_p. P(X >= k) = I_{1/2}(k, n - k + 1) (incomplete_beta.h) for k >= 1.
  int wins = 0, losses = 0;
  for (std::size_t g = 0; g < object_ok[best].size(); ++g) {
    wins += object_ok[best][g] && !object_ok[half][g];
    losses += !object_ok[best][g] && object_ok[half][g];
  }
  const double p = wins == 0 ? 1.0 : RegularizedIncompleteBeta(wins, losses + 1, 0.5);
  report->rank_weight_best = grid[best];
  report->rank_weight_wins = wins;
  report->rank_weight_losses = losses;
  report->rank_weight_sign_test_p = p;
  report->rank_weight_max_p = options.rank_weight_max_p;
  report->rank_kde_weight = p < options.rank_weight_max_p ? grid[best] : 0.5;
  return absl::OkStatus();
}

void Fnv1a(const void* data, std::size_t bytes, std::uint64_t* h) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) {
    *h ^= b[i];
    *h *= 1099511628211ULL;
  }
}

template <typename Derived>
void HashMatrix(const Eigen::MatrixBase<Derived>& M, std::uint64_t* h) {
  const std::int64_t shape[2] = {static_cast<std::int64_t>(M.rows()), static_cast<std::int64_t>(M.cols())};
  Fnv1a(shape, sizeof(shape), h);
  const auto dense = M.eval();
  Fnv1a(dense.data(), sizeof(typename Derived::Scalar) * static_cast<std::size_t>(dense.size()), h);
}

// The grid TrainOptions::`name` must be strictly ascending in [0, 1].
absl::Status CheckAscendingUnitGrid(const std::vector<double>& grid, const char* name) {
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (!(grid[i] >= 0.0 && grid[i] <= 1.0) || (i > 0 && !(grid[i] > grid[i - 1]))) {
      return absl::InvalidArgumentError(absl::StrCat("TrainOptions: ", name, "[", i, "] = ", grid[i],
                                                     ", need strictly ascending values in [0, 1]"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

std::vector<PairwiseRankerOptions> RankerSelectionGrid() {
  std::vector<PairwiseRankerOptions> grid;
  for (RankerForm form : {RankerForm::kLinear, RankerForm::kQuadratic}) {
    for (double l2 : {1e-3, 1e-2, 3e-2, 1e-1}) {
      PairwiseRankerOptions c;
      c.form = form;
      c.l2 = l2;
      grid.push_back(c);
    }
  }
  return grid;
}

absl::Status TrainOptions::Validate() const {
  if (task.empty()) return absl::InvalidArgumentError("TrainOptions: task name is empty");
  if (k < 1) return absl::InvalidArgumentError(absl::StrCat("TrainOptions: k = ", k, ", need >= 1"));
  if (evaluation_splits < 0 || gp_evaluation_splits < 0 || gp_max_points < 0) {
    return absl::InvalidArgumentError(absl::StrCat("TrainOptions: evaluation_splits ", evaluation_splits,
                                                   ", gp_evaluation_splits ", gp_evaluation_splits,
                                                   ", gp_max_points ", gp_max_points, " must be >= 0"));
  }
  if (!(train_fraction > 0.0 && train_fraction < 1.0) || !(gp_train_fraction > 0.0 && gp_train_fraction < 1.0)) {
    return absl::InvalidArgumentError(absl::StrCat("TrainOptions: train fractions must be in (0, 1), got ",
                                                   train_fraction, " and ", gp_train_fraction));
  }
  if (!(min_class_fraction >= 0.0 && min_class_fraction < 0.5)) {
    return absl::InvalidArgumentError(
        absl::StrCat("TrainOptions: min_class_fraction = ", min_class_fraction, ", need [0, 0.5)"));
  }
  if (num_selected_metrics < 1 || num_components < 1) {
    return absl::InvalidArgumentError(absl::StrCat("TrainOptions: num_selected_metrics ", num_selected_metrics,
                                                   " and num_components ", num_components, " must be >= 1"));
  }
  if (fpfh_codebook.size() > 0 && fpfh_codebook.cols() != 33) {
    return absl::InvalidArgumentError(
        absl::StrCat("TrainOptions: fpfh_codebook has ", fpfh_codebook.cols(), " columns, need 33"));
  }
  if (selection_folds < 2) {
    return absl::InvalidArgumentError(absl::StrCat("TrainOptions: selection_folds = ", selection_folds, ", need >= 2"));
  }
  if (!(lmnn_shrinkage >= 0.0 && lmnn_shrinkage <= 1.0)) {
    return absl::InvalidArgumentError(absl::StrCat("TrainOptions: lmnn_shrinkage = ", lmnn_shrinkage, ", need [0, 1]"));
  }
  if (lmnn_shrinkage_grid.empty()) return absl::InvalidArgumentError("TrainOptions: lmnn_shrinkage_grid is empty");
  if (absl::Status s = CheckAscendingUnitGrid(lmnn_shrinkage_grid, "lmnn_shrinkage_grid"); !s.ok()) return s;
  if (absl::Status s = CheckAscendingUnitGrid(rank_kde_weight_grid, "rank_kde_weight_grid"); !s.ok()) return s;
  if (std::find(rank_kde_weight_grid.begin(), rank_kde_weight_grid.end(), 0.5) == rank_kde_weight_grid.end()) {
    return absl::InvalidArgumentError("TrainOptions: rank_kde_weight_grid must contain 0.5 (the plain Borda count)");
  }
  if (!(rank_weight_max_p > 0.0 && rank_weight_max_p <= 1.0)) {
    return absl::InvalidArgumentError(absl::StrCat("TrainOptions: rank_weight_max_p = ", rank_weight_max_p, ", need (0, 1]"));
  }
  for (std::size_t i = 0; i < ranker_candidates.size(); ++i) {
    const PairwiseRankerOptions& c = ranker_candidates[i];
    if (!(c.l2 > 0.0) || (c.form == RankerForm::kQuadratic && !(c.clip > 0.0))) {
      return absl::InvalidArgumentError(absl::StrCat("TrainOptions: ranker_candidates[", i, "] has l2 ", c.l2,
                                                     " and clip ", c.clip, ", need l2 > 0 (and clip > 0 if quadratic)"));
    }
  }
  if (gp_variant_grid.empty()) return absl::InvalidArgumentError("TrainOptions: gp_variant_grid is empty");
  for (std::size_t i = 0; i < gp_variant_grid.size(); ++i) {
    if (gp_variant_grid[i].num_selected_metrics < 1 || gp_variant_grid[i].num_components < 1) {
      return absl::InvalidArgumentError(absl::StrCat("TrainOptions: gp_variant_grid[", i, "] = ",
                                                     gp_variant_grid[i].num_selected_metrics, " x ",
                                                     gp_variant_grid[i].num_components, ", need >= 1 x >= 1"));
    }
  }
  if (absl::Status s = lmnn.Validate(); !s.ok()) return s;
  if (absl::Status s = gp.Validate(); !s.ok()) return s;
  return kde.Validate();
}

std::string TrainingDataHash(const TrainingSet& data) {
  std::uint64_t h = 14695981039346656037ULL;
  HashMatrix(data.features, &h);
  HashMatrix(data.task_labels, &h);
  HashMatrix(data.metrics, &h);
  HashMatrix(data.success_labels, &h);
  for (const auto* names : {&data.feature_names, &data.metric_names}) {
    for (const std::string& s : *names) Fnv1a(s.data(), s.size() + 1, &h);  // + the terminating NUL
  }
  for (bool b : data.histogram_mask) {
    const unsigned char c = b ? 1 : 0;
    Fnv1a(&c, 1, &h);
  }
  // Groups change the model (step 5); hashed only when present, so older hashes stay valid.
  if (data.groups.size() > 0) HashMatrix(data.groups, &h);
  if (data.metric_groups.size() > 0) HashMatrix(data.metric_groups, &h);
  if (data.feature_metrics.size() > 0) {  // step 5e
    HashMatrix(data.feature_metrics, &h);
    HashMatrix(data.feature_success, &h);
  }
  if (data.ranker_metrics.size() > 0) {  // step 5d's own rows
    HashMatrix(data.ranker_metrics, &h);
    HashMatrix(data.ranker_success, &h);
    HashMatrix(data.ranker_groups, &h);
  }
  return absl::StrFormat("fnv1a64:%016x", h);
}

absl::StatusOr<TrainResult> Train(const TrainingSet& data, const TrainOptions& options) {
  const absl::Time start = absl::Now();
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  const Eigen::Index n = data.features.rows(), D = data.features.cols();
  if (n < 2 || D < 1) {
    return absl::InvalidArgumentError(absl::StrCat("Train: features are ", n, " x ", D, ", need >= 2 rows"));
  }
  if (data.task_labels.size() != n) {
    return absl::InvalidArgumentError(absl::StrCat("Train: ", n, " feature rows but ", data.task_labels.size(),
                                                   " task labels"));
  }
  if (!data.feature_names.empty() && static_cast<Eigen::Index>(data.feature_names.size()) != D) {
    return absl::InvalidArgumentError(absl::StrCat("Train: ", data.feature_names.size(), " feature names for ", D,
                                                   " columns"));
  }
  if (!data.histogram_mask.empty() && static_cast<Eigen::Index>(data.histogram_mask.size()) != D) {
    return absl::InvalidArgumentError(absl::StrCat("Train: histogram mask has ", data.histogram_mask.size(),
                                                   " entries for ", D, " columns"));
  }
  if (data.groups.size() != 0 && data.groups.size() != n) {
    return absl::InvalidArgumentError(absl::StrCat("Train: ", n, " feature rows but ", data.groups.size(), " groups"));
  }
  const std::vector<std::string> feature_names = NamesOr(data.feature_names, D, "feature_");
  if (absl::Status s = CheckFiniteRows(data.features, "features", feature_names); !s.ok()) return s;
  if (absl::Status s = CheckBinaryLabels(data.task_labels, "task labels", 2); !s.ok()) return s;

  const bool train_gp = data.metrics.size() > 0;
  std::vector<std::string> metric_names;
  if (train_gp) {
    if (data.success_labels.size() != data.metrics.rows()) {
      return absl::InvalidArgumentError(absl::StrCat("Train: ", data.metrics.rows(), " metric rows but ",
                                                     data.success_labels.size(), " success labels"));
    }
    if (!data.metric_names.empty() && static_cast<Eigen::Index>(data.metric_names.size()) != data.metrics.cols()) {
      return absl::InvalidArgumentError(absl::StrCat("Train: ", data.metric_names.size(), " metric names for ",
                                                     data.metrics.cols(), " columns"));
    }
    if (data.metric_groups.size() != 0 && data.metric_groups.size() != data.metrics.rows()) {
      return absl::InvalidArgumentError(absl::StrCat("Train: ", data.metrics.rows(), " metric rows but ",
                                                     data.metric_groups.size(), " metric groups"));
    }
    metric_names = NamesOr(data.metric_names, data.metrics.cols(), "metric_");
    if (absl::Status s = CheckFiniteRows(data.metrics, "metrics", metric_names); !s.ok()) return s;
    if (absl::Status s = CheckBinaryLabels(data.success_labels, "success labels", 2); !s.ok()) return s;
  }

  const bool has_feature_metrics = data.feature_metrics.size() > 0;
  if (has_feature_metrics) {
    if (data.feature_metrics.rows() != n || data.feature_success.size() != n ||
        data.feature_metrics.cols() != static_cast<Eigen::Index>(metric_names.size())) {
      return absl::InvalidArgumentError(absl::StrCat(
          "Train: feature metrics are ", data.feature_metrics.rows(), " x ", data.feature_metrics.cols(), " with ",
          data.feature_success.size(), " success labels; need ", n, " feature rows x ", metric_names.size(),
          " metrics (and the GP's metric rows)"));
    }
    if (absl::Status s = CheckFiniteRows(data.feature_metrics, "feature metrics", metric_names); !s.ok()) return s;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (data.feature_success[i] != 0 && data.feature_success[i] != 1) {
        return absl::InvalidArgumentError(
            absl::StrCat("Train: feature success labels row ", i, " is ", data.feature_success[i], " (need 0 or 1)"));
      }
    }
  }

  if (data.ranker_metrics.size() > 0 || data.ranker_success.size() > 0 || data.ranker_groups.size() > 0) {
    const Eigen::Index r = data.ranker_metrics.rows();
    if (!train_gp || r == 0 || data.ranker_success.size() != r || data.ranker_groups.size() != r ||
        data.ranker_metrics.cols() != static_cast<Eigen::Index>(metric_names.size())) {
      return absl::InvalidArgumentError(absl::StrCat(
          "Train: ranker rows are ", r, " x ", data.ranker_metrics.cols(), " with ", data.ranker_success.size(),
          " success labels and ", data.ranker_groups.size(), " groups; need r >= 1 rows x ", metric_names.size(),
          " metrics (the GP's), r labels and r groups"));
    }
    if (absl::Status s = CheckFiniteRows(data.ranker_metrics, "ranker metrics", metric_names); !s.ok()) return s;
    if (absl::Status s = CheckBinaryLabels(data.ranker_success, "ranker success labels", 1); !s.ok()) return s;
  }

  TrainResult result;
  TrainingReport& report = result.report;
  TrainedTaskModel& model = result.model;
  const std::vector<bool> mask = data.histogram_mask.empty() ? std::vector<bool>(D, false) : data.histogram_mask;
  LmnnOptions lmnn_options = options.lmnn;
  lmnn_options.seed = options.seed + kLmnnStream;
  // Stage costs in units of the final LMNN fit, measured roughly on gen-data sets (a few
  // hundred rows): an LMNN fit on a fraction f of the rows costs ~f^1.5, a GP fit (search on
  // <= 300 points, then Laplace on all) ~0.4 at equal rows. They only shape the progress bar.
  const double rows_gp = train_gp ? static_cast<double>(data.metrics.rows()) : 0.0;
  const double gp_rows_final =
      options.gp_max_points > 0 ? std::min(rows_gp, static_cast<double>(options.gp_max_points)) : rows_gp;
  const double gp_unit =
      train_gp ? 0.4 * std::max(0.5, gp_rows_final / std::max(1.0, static_cast<double>(n))) : 0.0;
  const bool group_knn = data.groups.size() > 0;
  const bool group_gp = train_gp && data.metric_groups.size() > 0;
  const double fold_fraction = 1.0 - 1.0 / options.selection_folds;
  TrainProgress progress(options.progress,
                         {{"LMNN selection", group_knn ? options.selection_folds : 0, std::pow(fold_fraction, 1.5)},
                          {"GP selection", group_gp ? options.selection_folds * static_cast<int>(options.gp_variant_grid.size()) : 0,
                           gp_unit * fold_fraction},
                          {"k-NN evaluation", options.evaluation_splits, std::pow(options.train_fraction, 1.5)},
                          {"LMNN", 1, 1.0},
                          {"KDE", 1, 0.02},
                          {"GP evaluation", train_gp ? options.gp_evaluation_splits : 0, gp_unit * options.gp_train_fraction},
                          {"GP", train_gp ? 1 : 0, gp_unit}});
  lmnn_options.progress = progress.UnitCallback();

  // 5a. Object-grouped choice of the LMNN shrinkage (our addition; header step 5).
  report.lmnn_shrinkage = options.lmnn_shrinkage;
  std::vector<OutOfFoldVote> out_of_fold_votes;  // 5c and 5e
  if (group_knn) {
    progress.Begin("LMNN selection");
    if (absl::Status s = SelectShrinkage(data.features, data.task_labels, data.groups, mask, lmnn_options, options,
                                         &report, &out_of_fold_votes);
        !s.ok()) {
      return s;
    }
  }
  // 5b. Object-grouped choice of the GP inputs (our addition; 003 §V.B, §V.C choose them on
  // random splits).
  TrainOptions gp_train_options = options;
  report.gp_variant = {options.num_selected_metrics, options.num_components};
  if (group_gp) {
    progress.Begin("GP selection");
    if (absl::Status s = SelectGpVariant(data.metrics, data.success_labels, data.metric_groups, options,
                                         progress.UnitCallback(), &report);
        !s.ok()) {
      return s;
    }
  }
  gp_train_options.num_selected_metrics = report.gp_variant.num_selected_metrics;
  gp_train_options.num_components = report.gp_variant.num_components;

  // 2. LMNN k-NN vs Euclidean k-NN over random splits (002 §3.2).
  if (options.evaluation_splits > 0) {
    progress.Begin("k-NN evaluation");
    KnnComparisonOptions cmp;
    cmp.splits.num_splits = options.evaluation_splits;
    cmp.splits.train_fraction = options.train_fraction;
    cmp.splits.min_class_fraction = std::min(options.min_class_fraction, MinorityFraction(data.task_labels));
    cmp.splits.seed = options.seed + kKnnSplitStream;
    cmp.lmnn = lmnn_options;
    cmp.k = options.k;
    cmp.histogram_mask = mask;
    absl::StatusOr<KnnComparison> knn = CompareLmnnWithEuclideanKnn(data.features, data.task_labels, cmp);
    if (!knn.ok()) return knn.status();
    report.knn = *std::move(knn);
  }

  // 1 + 3. Standardize, LMNN diagonal, k-NN filter, KDE over the positives.
  absl::StatusOr<Standardizer> standardizer = Standardizer::Fit(data.features, mask);
  if (!standardizer.ok()) return standardizer.status();
  const Eigen::MatrixXd Z = standardizer->Transform(data.features);
  progress.Begin("LMNN");
  // Cross-group pairs (lmnn.h) only with groups; without them the paper's LMNN.
  const bool cross_group = options.lmnn_cross_group && data.groups.size() == n;
  absl::StatusOr<LmnnResult> lmnn =
      FitLmnnDiagonal(Z, data.task_labels, lmnn_options, cross_group ? data.groups : Eigen::VectorXi());
  if (!lmnn.ok()) return lmnn.status();
  report.lmnn = *lmnn;
  // The final diagonal: the all-rows fit shrunk by the chosen lambda (step 5a; lambda = 0 -> m).
  const Eigen::VectorXd diagonal = ShrinkTowardEuclidean(lmnn->diagonal, Z, report.lmnn_shrinkage);
  report.feature_weights = diagonal;
  std::vector<int> positive_rows;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (data.task_labels[i] == 1) positive_rows.push_back(static_cast<int>(i));
  }
  progress.Begin("KDE");
  KdeOptions kde_options = options.kde;
  kde_options.k = options.k;
  absl::StatusOr<KdeRanker> kde = KdeRanker::Fit(SelectRows(Z, positive_rows), diagonal, kde_options);
  if (!kde.ok()) return kde.status();

  model.task = options.task;
  model.gripper = options.gripper;
  model.created_time = !options.created_time.empty()
                           ? options.created_time
                           : absl::FormatTime(absl::RFC3339_sec, absl::Now(), absl::UTCTimeZone());
  model.data_hash = TrainingDataHash(data);
  model.feature_names = feature_names;
  model.metric_names = metric_names;
  model.histogram_mask = mask;
  model.feature_mean = standardizer->mean();
  model.feature_sd = standardizer->sd();
  model.metric_diagonal = diagonal;
  model.knn_k = options.k;
  model.knn_min_positive = report.knn_min_positive;  // 0 (majority) unless step 5c chose one
  model.demonstrations = Z;
  model.demonstration_labels = data.task_labels;
  model.kde_bandwidths = kde->bandwidths();
  model.kde_k = kde->k();
  model.kde_cv_factor = kde->cv_factor();
  model.fpfh_codebook = options.fpfh_codebook.size() > 0 ? options.fpfh_codebook : Eigen::MatrixXd(0, 33);

  // 4. GP success classifier (003).
  if (train_gp) {
    report.has_gp = true;
    if (options.gp_evaluation_splits > 0) {
      progress.Begin("GP evaluation");
      SplitOptions so;
      so.num_splits = options.gp_evaluation_splits;
      so.train_fraction = options.gp_train_fraction;
      so.min_class_fraction = std::min(0.1, MinorityFraction(data.success_labels));
      so.seed = options.seed + kGpSplitStream;
      absl::StatusOr<std::vector<TrainTestSplit>> splits = RepeatedRandomSplits(data.success_labels, so);
      if (!splits.ok()) return splits.status();
      std::vector<double> pooled_scores;
      std::vector<int> pooled_truth;
      for (std::size_t s = 0; s < splits->size(); ++s) {
        const TrainTestSplit& split = (*splits)[s];
        absl::StatusOr<GpPipeline> fit = FitGpPipeline(SelectRows(data.metrics, split.train),
                                                       SelectEntries(data.success_labels, split.train), gp_train_options,
                                                       options.seed + 1000 * (s + 1), progress.UnitCallback());
        if (!fit.ok()) return fit.status();
        const Eigen::VectorXi yte = SelectEntries(data.success_labels, split.test);
        const Eigen::VectorXd p = PredictPipeline(*fit, SelectRows(data.metrics, split.test));
        absl::StatusOr<double> auc = MannWhitneyAuc(p, yte);
        if (!auc.ok()) return auc.status();
        report.gp_auc.push_back(*auc);
        pooled_scores.insert(pooled_scores.end(), p.data(), p.data() + p.size());
        pooled_truth.insert(pooled_truth.end(), yte.data(), yte.data() + yte.size());
      }
      const MeanSd auc = MeanAndSd(report.gp_auc);
      report.gp_auc_mean = auc.mean;
      report.gp_auc_sd = auc.sd;
      const Eigen::Map<const Eigen::VectorXd> scores(pooled_scores.data(), static_cast<Eigen::Index>(pooled_scores.size()));
      const Eigen::Map<const Eigen::VectorXi> truth(pooled_truth.data(), static_cast<Eigen::Index>(pooled_truth.size()));
      absl::StatusOr<std::vector<RocPoint>> roc = RocCurve(scores, truth);
      if (!roc.ok()) return roc.status();
      report.gp_roc = *std::move(roc);
      const Eigen::VectorXi predicted = (scores.array() >= 0.5).cast<int>().matrix();
      absl::StatusOr<ConfusionMatrix> cm = ComputeConfusionMatrix(truth, predicted);
      if (!cm.ok()) return cm.status();
      report.gp_confusion = *std::move(cm);
    }
    progress.Begin("GP");
    absl::StatusOr<GpPipeline> fit =
        FitGpPipeline(data.metrics, data.success_labels, gp_train_options, options.seed, progress.UnitCallback());
    if (!fit.ok()) return fit.status();
    report.metric_tests = fit->tests;
    report.selected_metrics = fit->selected;
    report.pca_explained_variance_ratio = fit->pca.explained_variance_ratio();
    report.gp_log_marginal = fit->gp.log_marginal_likelihood();
    const LaplacePosterior& post = fit->gp.posterior();
    model.selected_metrics = fit->selected;
    model.pca_mean = fit->pca.mean();
    model.pca_scale = fit->pca.scale();
    model.pca_components = fit->pca.components();
    model.gp_length_scales = fit->gp.kernel().length_scales();
    model.gp_signal_sd = fit->gp.kernel().signal_sd();
    model.gp_inputs = fit->gp.training_inputs();
    model.gp_labels = fit->labels;
    model.gp_grad_log_lik = post.grad_log_lik;
    model.gp_sqrt_w = post.sqrt_w;
    model.gp_cholesky = post.L.triangularView<Eigen::Lower>();
    // 5d. The within-object success ranker (our addition; needs the objects of the metric rows).
    const bool own_rows = data.ranker_metrics.size() > 0;
    if ((group_gp || own_rows) && options.fit_success_ranker) {
      if (absl::Status s = FitSuccessRanker(own_rows ? data.ranker_metrics : data.metrics,
                                            own_rows ? data.ranker_success : data.success_labels,
                                            own_rows ? data.ranker_groups : data.metric_groups, options, &report);
          !s.ok()) {
        return s;
      }
      model.rank_mean = report.ranker.mean;
      model.rank_scale = report.ranker.scale;
      model.rank_weights = report.ranker.weights;
      model.rank_quadratic = report.ranker.form == RankerForm::kQuadratic;
      model.rank_clip = model.rank_quadratic ? report.ranker.clip : 0.0;
    }
    // 5e. The weight of the KDE rank in COMBINED_RANK (our addition; needs the feature rows' metrics).
    if (report.has_ranker && options.select_rank_kde_weight && options.select_vote_threshold && has_feature_metrics &&
        !out_of_fold_votes.empty()) {
      if (absl::Status s = SelectRankKdeWeight(data, out_of_fold_votes, options, &report); !s.ok()) return s;
      model.rank_kde_weight = report.rank_kde_weight;
    }
  }

  // Metadata: options and metrics as flat maps (model card / ListTasks).
  auto& opt = model.training_options;
  opt["seed"] = absl::StrCat(options.seed);
  opt["k"] = absl::StrCat(options.k);
  opt["lmnn_target_neighbours"] = absl::StrCat(options.lmnn.num_target_neighbours);
  opt["lmnn_mu"] = absl::StrCat(options.lmnn.mu);
  opt["lmnn_passes"] = absl::StrCat(options.lmnn.passes);
  // Recorded only when changed, so that models trained before the option keep their bytes.
  if (options.lmnn.max_iterations != LmnnOptions().max_iterations) {
    opt["lmnn_max_iterations"] = absl::StrCat(options.lmnn.max_iterations);
  }
  opt["lmnn_cross_group"] = cross_group ? "true" : "false";
  opt["kde_rule"] = options.kde.rule == BandwidthRule::kSilverman ? "silverman" : "scott";
  opt["kde_cross_validate"] = options.kde.cross_validate ? "true" : "false";
  if (options.kde.input_floor > 0.0) opt["kde_input_floor"] = absl::StrCat(options.kde.input_floor);
  opt["evaluation_splits"] = absl::StrCat(options.evaluation_splits);
  opt["train_fraction"] = absl::StrCat(options.train_fraction);
  opt["num_selected_metrics"] = absl::StrCat(gp_train_options.num_selected_metrics);
  opt["num_components"] = absl::StrCat(gp_train_options.num_components);
  opt["lmnn_shrinkage"] = absl::StrCat(report.lmnn_shrinkage);
  opt["grouped_selection"] = group_knn ? "true" : "false";
  opt["knn_min_positive"] = report.knn_min_positive > 0 ? absl::StrCat(report.knn_min_positive) : "majority";
  if (group_knn || group_gp) opt["selection_folds"] = absl::StrCat(options.selection_folds);
  if (group_knn) {
    std::string grid;
    for (double l : options.lmnn_shrinkage_grid) absl::StrAppend(&grid, grid.empty() ? "" : ",", l);
    opt["lmnn_shrinkage_grid"] = grid;
  }
  if (group_gp) {
    std::string grid;
    for (const GpInputVariant& v : report.gp_variants) {
      absl::StrAppend(&grid, grid.empty() ? "" : ",", v.num_selected_metrics, "x", v.num_components);
    }
    opt["gp_variant_grid"] = grid;
  }
  opt["gp_restarts"] = absl::StrCat(options.gp.restarts);
  opt["gp_max_points"] = absl::StrCat(options.gp_max_points);
  opt["gp_evaluation_splits"] = absl::StrCat(options.gp_evaluation_splits);
  if (report.has_ranker) opt["ranker_l2"] = absl::StrCat(report.ranker_options.l2);
  // Only the quadratic form, the selection and own rows add keys: linear models keep their
  // metadata (and bytes).
  if (report.has_ranker && report.ranker_options.form == RankerForm::kQuadratic) {
    opt["ranker_form"] = "quadratic";
    opt["ranker_clip"] = absl::StrCat(report.ranker_options.clip);
  }
  if (report.has_ranker && !report.ranker_candidates.empty()) {
    std::string grid;
    for (const PairwiseRankerOptions& c : report.ranker_candidates) {
      absl::StrAppend(&grid, grid.empty() ? "" : ",", RankerFormName(c.form), ":", c.l2);
    }
    opt["ranker_candidates"] = grid;
  }
  if (report.rank_weight_objects > 0) {
    std::string grid;
    for (double w : options.rank_kde_weight_grid) absl::StrAppend(&grid, grid.empty() ? "" : ",", w);
    opt["rank_kde_weight_grid"] = grid;
    opt["rank_weight_max_p"] = absl::StrCat(options.rank_weight_max_p);
  }
  auto& met = model.training_metrics;
  met["num_demonstrations"] = static_cast<double>(n);
  met["num_positive_demonstrations"] = static_cast<double>(positive_rows.size());
  met["lmnn_active_features"] = static_cast<double>((diagonal.array() > 0.0).count());
  met["lmnn_shrinkage"] = report.lmnn_shrinkage;
  if (group_knn && report.knn_selection_folds_used > 0) {
    met["grouped_cv_folds_used"] = report.knn_selection_folds_used;
    for (std::size_t c = 0; c < report.shrinkage_grid.size(); ++c) {
      met[absl::StrCat("grouped_cv_knn_accuracy/lambda_", report.shrinkage_grid[c])] = report.shrinkage_cv_accuracy[c];
    }
    for (std::size_t t = 0; t < report.vote_threshold_cv_satisfied.size(); ++t) {
      met[absl::StrCat("grouped_cv_top1_satisfied/min_positive_", t + 1)] = report.vote_threshold_cv_satisfied[t];
      met[absl::StrCat("grouped_cv_answered/min_positive_", t + 1)] = report.vote_threshold_cv_answered[t];
    }
  }
  if (group_gp && report.gp_selection_folds_used > 0) {
    met["grouped_cv_gp_folds_used"] = report.gp_selection_folds_used;
    for (std::size_t v = 0; v < report.gp_variants.size(); ++v) {
      if (!std::isfinite(report.gp_variant_cv_auc[v])) continue;  // a failed fit: no number
      met[absl::StrCat("grouped_cv_gp_auc/", report.gp_variants[v].num_selected_metrics, "x",
                       report.gp_variants[v].num_components)] = report.gp_variant_cv_auc[v];
    }
    if (report.gp_variant_chosen >= 0 &&
        std::isfinite(report.gp_variant_cv_within_auc[static_cast<std::size_t>(report.gp_variant_chosen)])) {
      met["grouped_cv_gp_auc_within_object"] =
          report.gp_variant_cv_within_auc[static_cast<std::size_t>(report.gp_variant_chosen)];
    }
  }
  if (report.has_ranker) {
    met["ranker_pairs"] = static_cast<double>(report.ranker.pairs);
    met["ranker_objects"] = report.ranker.groups_used;
    if (std::isfinite(report.ranker_cv_within_auc)) met["grouped_cv_ranker_auc_within_object"] = report.ranker_cv_within_auc;
    if (data.ranker_metrics.size() > 0) met["ranker_rows"] = static_cast<double>(report.ranker_rows);
    for (std::size_t c = 0; c < report.ranker_candidates.size(); ++c) {
      if (!std::isfinite(report.ranker_candidate_cv_within_auc[c])) continue;
      met[absl::StrCat("grouped_cv_ranker_auc_within_object/", RankerFormName(report.ranker_candidates[c].form), "_",
                       report.ranker_candidates[c].l2)] = report.ranker_candidate_cv_within_auc[c];
    }
    met["rank_kde_weight"] = model.rank_kde_weight;
  }
  if (report.rank_weight_objects > 0) {
    met["grouped_cv_rank_weight_objects"] = report.rank_weight_objects;
    met["grouped_cv_rank_weight_best"] = report.rank_weight_best;
    met["grouped_cv_rank_weight_sign_test_p"] = report.rank_weight_sign_test_p;
    for (std::size_t c = 0; c < report.rank_weight_cv_held_satisfied.size(); ++c) {
      const double w = options.rank_kde_weight_grid[c];
      met[absl::StrCat("grouped_cv_top1_held_satisfied/kde_weight_", w)] = report.rank_weight_cv_held_satisfied[c];
      met[absl::StrCat("grouped_cv_top1_satisfied/kde_weight_", w)] = report.rank_weight_cv_satisfied[c];
      met[absl::StrCat("grouped_cv_top1_held/kde_weight_", w)] = report.rank_weight_cv_held[c];
    }
  }
  if (options.evaluation_splits > 0) {
    met["lmnn_knn_accuracy_mean"] = report.knn.lmnn_mean;
    met["lmnn_knn_accuracy_sd"] = report.knn.lmnn_sd;
    met["euclidean_knn_accuracy_mean"] = report.knn.euclidean_mean;
    met["euclidean_knn_accuracy_sd"] = report.knn.euclidean_sd;
  }
  if (train_gp) {
    met["num_metric_rows"] = static_cast<double>(data.metrics.rows());
    met["num_gp_points"] = static_cast<double>(model.gp_inputs.rows());
    met["gp_log_marginal"] = report.gp_log_marginal;
    if (options.gp_evaluation_splits > 0) {
      met["gp_auc_mean"] = report.gp_auc_mean;
      met["gp_auc_sd"] = report.gp_auc_sd;
    }
  }

  // Self-check: the model must pass the same validation a loaded file does.
  absl::StatusOr<TaskPredictor> check = TaskPredictor::Create(model);
  if (!check.ok()) {
    return absl::InternalError(absl::StrCat("Train produced an invalid model: ", check.status().message()));
  }
  report.seconds = absl::ToDoubleSeconds(absl::Now() - start);
  progress.Finish();
  return result;
}

absl::StatusOr<TrainResult> Train(const Eigen::MatrixXd& features, const Eigen::VectorXi& labels,
                                  const std::vector<std::string>& feature_names,
                                  const std::vector<bool>& histogram_mask, const TrainOptions& options) {
  TrainingSet data;
  data.features = features;
  data.task_labels = labels;
  data.feature_names = feature_names;
  data.histogram_mask = histogram_mask;
  return Train(data, options);
}

}  // namespace graspd::models
