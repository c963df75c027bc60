#include "server/planner_calls.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <numeric>
#include <optional>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/convert.h"

namespace graspd::server {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

constexpr const char* kTaskScoreNames[] = {"knn_vote", "kde_log_likelihood", "p_success", "p_success_variance",
                                           "success_rank"};
constexpr int kNumTaskScores = sizeof(kTaskScoreNames) / sizeof(kTaskScoreNames[0]);

// absent_scores: every task-aware score that no returned grasp carries, with the reason.
template <typename Response>
void FillAbsentScores(const std::shared_ptr<const TaskModel>& model, bool registry_empty,
                      const std::vector<const TaskScores*>& returned, Response* response) {
  for (int k = 0; k < kNumTaskScores; ++k) {
    std::string reason;
    if (!model) {
      reason = registry_empty ? kNoTaskModelsReason
                              : "task-agnostic request (empty task): task-aware scores (knn_vote, "
                                "kde_log_likelihood, p_success, success_rank) are absent";
    } else {
      bool any = false;
      for (const TaskScores* s : returned) {
        const std::optional<double>* fields[] = {&s->knn_vote, &s->kde_log_likelihood, &s->p_success,
                                                 &s->p_success_variance, &s->success_rank};
        any = any || fields[k]->has_value();
      }
      if (any || returned.empty()) continue;
      reason = absl::StrCat("task model '", model->info().task, "' version ", model->info().version,
                            " does not compute ", kTaskScoreNames[k]);
    }
    grasp::v1::AbsentScore* absent = response->add_absent_scores();
    absent->set_score(kTaskScoreNames[k]);
    absent->set_reason(reason);
  }
}

// A cloud carries colour when it has rgb that is not zero on every point (a segmenter that
// drops colour often leaves rgb = 0, as in GPD's krylon.pcd; no camera sees pure black
// everywhere).
bool CarriesColour(const grasp::PointCloud& cloud) {
  if (!cloud.has_rgb()) return false;
  return std::any_of(cloud.rgb.begin(), cloud.rgb.end(), [](const auto& c) { return c[0] | c[1] | c[2]; });
}

// The model that scores `cloud`: for a cloud without colour, the restriction that leaves the
// rgb-derived features out (TaskModel::ForCloudWithoutColour). Null without a model.
template <typename Response>
const TaskModel* ModelFor(const std::shared_ptr<const TaskModel>& model, const grasp::PointCloud& cloud,
                          Response* response) {
  if (!model) return nullptr;
  const TaskModel* chosen = CarriesColour(cloud) ? model.get() : &model->ForCloudWithoutColour();
  for (const std::string& g : chosen->IgnoredFeatureGroups()) response->add_ignored_feature_groups(g);
  return chosen;
}

void CopyRow(const Eigen::MatrixXd& m, int row, google::protobuf::RepeatedField<double>* out) {
  if (row < 0 || row >= m.rows()) return;
  out->Reserve(static_cast<int>(m.cols()));
  for (Eigen::Index c = 0; c < m.cols(); ++c) out->Add(m(row, c));
}

template <typename Response>
void FillNames(bool features, bool metrics, Response* response) {
  if (features) {
    for (const std::string& n : grasp::FeatureNames()) response->add_feature_names(n);
  }
  if (metrics) {
    for (const std::string& n : grasp::QualityMetricNames()) response->add_metric_names(n);
  }
}

// What was synthesized and dropped before the task filter, for an empty answer's reason.
std::string CandidateSummary(const grasp::PlanResult& plan) {
  std::string out = absl::StrCat(plan.candidates_synthesized, " candidates synthesized in ", plan.synthesis_rounds,
                                 plan.synthesis_rounds == 1 ? " round: " : " rounds: ", plan.rejected_cloud_collision,
                                 " collide with the cloud, ", plan.rejected_scene_collision, " with the scene, ",
                                 plan.rejected_too_wide, " are wider than the gripper opens, ", plan.rejected_empty,
                                 " have no points between the fingers");
  if (plan.rejected_duplicate > 0) absl::StrAppend(&out, ", ", plan.rejected_duplicate, " repeat a better candidate");
  return out;
}

// How close the task filter came: the best k-NN vote among the rejected candidates against the
// vote the model accepts (knn_min_positive of knn_k positive neighbours; 0 = a majority).
std::string FilterMargin(const std::vector<TaskScores>& scores, const TaskInfo& info) {
  std::optional<double> best;
  for (const TaskScores& s : scores) {
    if (s.knn_vote && (!best || *s.knn_vote > *best)) best = *s.knn_vote;
  }
  if (!best) return "";
  std::string out = absl::StrCat("; the best k-NN vote was ", absl::StrFormat("%.2f", *best));
  if (info.knn_k > 0) {
    absl::StrAppend(&out, " (",
                    info.knn_min_positive > 0 ? absl::StrCat(info.knn_min_positive, " of ")
                                              : std::string("a majority of "),
                    "the ", info.knn_k, " nearest demonstrations must be positive",
                    info.knn_min_positive > 0
                        ? absl::StrFormat(": a vote of %.2f", static_cast<double>(info.knn_min_positive) / info.knn_k)
                        : std::string(),
                    ")");
  }
  return out;
}

std::string EmptyReason(const grasp::PlanResult& plan, std::size_t rejected_by_task, const std::string& task,
                        const std::vector<TaskScores>& task_scores, const TaskInfo* info) {
  if (plan.candidates_synthesized == 0) {
    return absl::StrCat("no candidates could be synthesized on the ", plan.preprocess.after_downsample,
                        " points left after preprocessing");
  }
  if (plan.grasps.empty()) return absl::StrCat("no candidate is collision-free: of the ", CandidateSummary(plan));
  return absl::StrCat("all ", rejected_by_task, " collision-free candidates were rejected by the task filter of '",
                      task, "'", info != nullptr ? FilterMargin(task_scores, *info) : std::string(), "; of the ",
                      CandidateSummary(plan));
}

double PSuccessOrLowest(const TaskScores& s) { return s.p_success ? *s.p_success : -1.0; }
double SuccessRankOrLowest(const TaskScores& s) {
  return s.success_rank ? *s.success_rank : -std::numeric_limits<double>::infinity();
}

// The weighted Borda count of two orders of `order`: w * (rank in `first`) + (1 - w) * (rank in
// `second`), lowest first, ties by `tie` (grasp.v1.GRASP_ORDER_COMBINED with w = 0.5, and
// GRASP_ORDER_COMBINED_RANK with the model's rank_kde_weight).
template <typename First, typename Second, typename Tie>
void BordaOrder(First first, Second second, Tie tie, double w, std::size_t num_scores, std::vector<std::size_t>* order) {
  std::vector<std::size_t> a = *order, b = *order;
  std::stable_sort(a.begin(), a.end(), first);
  std::stable_sort(b.begin(), b.end(), second);
  std::vector<double> borda(num_scores, 0.0);
  for (std::size_t r = 0; r < a.size(); ++r) borda[a[r]] += w * static_cast<double>(r);
  for (std::size_t r = 0; r < b.size(); ++r) borda[b[r]] += (1.0 - w) * static_cast<double>(r);
  std::stable_sort(order->begin(), order->end(), [&](std::size_t x, std::size_t y) {
    return borda[x] != borda[y] ? borda[x] < borda[y] : tie(x, y);
  });
}

// Sorts `order` (indices of accepted grasps) as grasp.v1.GraspOrder says (see its comments);
// `rank_kde_weight` is the model's (TaskInfo) weight of the KDE rank in COMBINED_RANK.
void OrderAccepted(grasp::v1::GraspOrder how, const std::vector<TaskScores>& scores, double rank_kde_weight,
                   std::vector<std::size_t>* order) {
  auto by_kde = [&](std::size_t a, std::size_t b) { return scores[a].rank_key > scores[b].rank_key; };
  auto by_p = [&](std::size_t a, std::size_t b) {
    const double pa = PSuccessOrLowest(scores[a]), pb = PSuccessOrLowest(scores[b]);
    return pa != pb ? pa > pb : by_kde(a, b);
  };
  auto by_rank = [&](std::size_t a, std::size_t b) {
    const double ra = SuccessRankOrLowest(scores[a]), rb = SuccessRankOrLowest(scores[b]);
    return ra != rb ? ra > rb : by_p(a, b);
  };
  switch (how) {
    case grasp::v1::GRASP_ORDER_P_SUCCESS: std::stable_sort(order->begin(), order->end(), by_p); return;
    case grasp::v1::GRASP_ORDER_SUCCESS_RANK: std::stable_sort(order->begin(), order->end(), by_rank); return;
    case grasp::v1::GRASP_ORDER_DEFAULT:
    case grasp::v1::GRASP_ORDER_COMBINED_RANK: BordaOrder(by_kde, by_rank, by_kde, rank_kde_weight, scores.size(), order); return;
    case grasp::v1::GRASP_ORDER_COMBINED: BordaOrder(by_kde, by_p, by_kde, 0.5, scores.size(), order); return;
    default: std::stable_sort(order->begin(), order->end(), by_kde); return;  // GRASP_ORDER_KDE
  }
}

// RequestDefaults::safe_approach_first: among the first `v.safe_approach_within` of `order` (0 =
// all), the grasps with more safe-approach points first (one for an unoccluded swept volume, one
// for enough room to the opened hand), equal points in their given order. Grasps the GP scored
// stay ahead of those it did not (gp_max_scored), as in every order.
void SafeApproachFirst(const std::vector<grasp::PlannedGrasp>& grasps, const std::vector<TaskScores>& scores,
                       const ValidatedScoreRequest& v, std::vector<std::size_t>* order) {
  if (!v.safe_approach_first) return;
  auto points = [&](std::size_t i) {
    const grasp::PlannedGrasp& g = grasps[i];
    return (scores[i].p_success ? 4 : 0) + (v.safe_approach_unoccluded && g.occluded_fraction <= 0.0 ? 1 : 0) +
           (v.safe_approach_clearance_m > 0.0 && g.approach_clearance_m >= v.safe_approach_clearance_m ? 1 : 0);
  };
  const std::size_t n = v.safe_approach_within > 0
                            ? std::min(order->size(), static_cast<std::size_t>(v.safe_approach_within))
                            : order->size();
  std::stable_sort(order->begin(), order->begin() + static_cast<std::ptrdiff_t>(n),
                   [&](std::size_t a, std::size_t b) { return points(a) > points(b); });
}

// Fills grasps[i].explanation from the model's explanation of feature row rows[i].
absl::Status Explain(const TaskModel& model, const Eigen::MatrixXd& features, const std::vector<int>& rows,
                     int top_features, google::protobuf::RepeatedPtrField<grasp::v1::Grasp>* grasps) {
  absl::StatusOr<std::vector<models::GraspExplanation>> explanations = model.Explain(features, rows, top_features);
  if (!explanations.ok()) return explanations.status();
  if (explanations->size() != static_cast<std::size_t>(grasps->size())) {
    return absl::InternalError(absl::StrCat("task model returned ", explanations->size(), " explanations for ",
                                            grasps->size(), " grasps"));
  }
  for (int i = 0; i < grasps->size(); ++i) ToProto((*explanations)[static_cast<std::size_t>(i)], grasps->Mutable(i)->mutable_explanation());
  return absl::OkStatus();
}

// ScoreGraspsRequest.validation: shake-tests the grasps order[0..top_k) on the plan's prepared
// cloud, reorders them by held fraction (server/answer_validation.h) and records each rate in
// validated[grasp index] and the summary in the response. A reconstruction the simulator refuses
// leaves the order as it was, with the summary's skipped_reason.
absl::Status Validate(const grasp::PlanResult& plan, const ValidatedScoreRequest& v, const grasp::StopCheck& stop,
                      std::vector<std::size_t>* order, std::vector<std::optional<double>>* validated,
                      grasp::v1::ScoreGraspsResponse* response) {
  const Clock::time_point start = Clock::now();
  const std::size_t k = std::min(order->size(), static_cast<std::size_t>(v.validation.top_k));
  grasp::v1::ValidationSummary* summary = response->mutable_validation();
  summary->set_trials_per_grasp(v.validation.shake.num_trials);
  summary->set_cloud_model(ToProto(v.validation.cloud_model));
  if (k == 0 || !plan.prepared) {
    response->mutable_timings()->set_validation_ms(MsSince(start));
    return absl::OkStatus();
  }
  std::vector<grasp::Grasp> grasps;
  for (std::size_t r = 0; r < k; ++r) grasps.push_back(plan.grasps[(*order)[r]].grasp);
  const auto cancelled = [&stop] { return !stop().ok(); };
  absl::StatusOr<AnswerValidation> result = ValidateAnswer(*plan.prepared, grasps, v.gripper, v.validation, cancelled);
  if (!result.ok()) {
    if (absl::Status s = stop(); !s.ok()) return s;  // DEADLINE_EXCEEDED / CANCELLED, as the stop says
    return result.status();
  }
  if (!result->skipped_reason.empty()) {
    summary->set_skipped_reason(result->skipped_reason);
  } else {
    const std::vector<std::size_t> first(order->begin(), order->begin() + static_cast<std::ptrdiff_t>(k));
    for (std::size_t r = 0; r < k; ++r) {
      (*order)[r] = first[result->order[r]];
      (*validated)[first[r]] = result->success_rates[r];
    }
    summary->set_grasps_validated(static_cast<std::int32_t>(k));
    summary->set_object_mass_kg(result->object_mass_kg);
  }
  response->mutable_timings()->set_validation_ms(MsSince(start));
  return absl::OkStatus();
}

}  // namespace

absl::Status RunScoreGrasps(const grasp::v1::ScoreGraspsRequest& request, const ValidatedScoreRequest& v,
                            bool registry_empty, const grasp::StopCheck& stop,
                            grasp::v1::ScoreGraspsResponse* response) {
  const Clock::time_point decode_start = Clock::now();
  std::size_t dropped = 0;
  absl::StatusOr<grasp::PointCloud> cloud = DecodeCloud(request.cloud(), v.layout, &dropped);
  if (!cloud.ok()) return cloud.status();
  response->mutable_timings()->set_decode_ms(MsSince(decode_start));
  if (absl::Status s = stop(); !s.ok()) return s;

  // With a task model, the costly (hull) metrics are computed only for the grasps its GP will
  // score (DESIGN.md performance budget), unless the client asked for every grasp's metrics.
  const TaskModel* model = ModelFor(v.model, *cloud, response);  // kept alive by v.model
  grasp::PlanOptions plan_options = v.plan;
  if (model != nullptr && !request.return_metrics()) {
    plan_options.metric_rows = [model](const Eigen::MatrixXd& features) { return model->MetricRows(features); };
  }
  absl::StatusOr<grasp::PlanResult> plan = grasp::PlanGrasps(*cloud, v.scene, v.gripper, plan_options, stop);
  if (!plan.ok()) return plan.status();
  ToProto(plan->timings, response->mutable_timings());

  // Order of the answer: indices into plan->grasps.
  std::vector<std::size_t> order;
  std::vector<TaskScores> task_scores;
  std::size_t rejected_by_task = 0;
  if (model != nullptr) {
    if (absl::Status s = stop(); !s.ok()) return s;
    const Clock::time_point scoring_start = Clock::now();
    absl::StatusOr<std::vector<TaskScores>> scores = model->Score(*plan);
    if (!scores.ok()) return scores.status();
    if (scores->size() != plan->grasps.size()) {
      return absl::InternalError(absl::StrCat("task model '", request.task(), "' returned ", scores->size(),
                                              " scores for ", plan->grasps.size(), " grasps"));
    }
    task_scores = *std::move(scores);
    for (std::size_t i = 0; i < task_scores.size(); ++i) {
      if (task_scores[i].accepted) {
        order.push_back(i);
      } else {
        ++rejected_by_task;
      }
    }
    OrderAccepted(request.order(), task_scores, model->info().rank_kde_weight, &order);
    SafeApproachFirst(plan->grasps, task_scores, v, &order);
    response->mutable_timings()->set_task_scoring_ms(MsSince(scoring_start));
  } else {
    order.resize(plan->grasps.size());
    std::iota(order.begin(), order.end(), std::size_t{0});  // already by geometric score
  }
  // Opt-in validation: reorder the first top_k by their shake tests on the prepared cloud.
  std::vector<std::optional<double>> validated(plan->grasps.size());
  if (v.validation.top_k > 0) {
    if (absl::Status s = stop(); !s.ok()) return s;
    if (absl::Status s = Validate(*plan, v, stop, &order, &validated, response); !s.ok()) return s;
  }
  if (order.size() > static_cast<std::size_t>(v.max_grasps)) order.resize(v.max_grasps);

  std::vector<const TaskScores*> returned_scores;
  for (std::size_t i : order) {
    const grasp::PlannedGrasp& planned = plan->grasps[i];
    grasp::v1::Grasp* g = response->add_grasps();
    GraspToProto(planned.grasp, v.gripper, g);
    const TaskScores* ts = model != nullptr ? &task_scores[i] : nullptr;
    if (ts != nullptr) returned_scores.push_back(ts);
    ScoresToProto(planned.geometric_score, ts, g->mutable_scores());
    g->mutable_scores()->set_occluded_fraction(planned.occluded_fraction);
    g->mutable_scores()->set_approach_clearance_m(planned.approach_clearance_m);
    if (validated[i]) g->mutable_scores()->set_validated_success_rate(*validated[i]);
    if (request.return_features()) CopyRow(plan->features, planned.row, g->mutable_features());
    if (request.return_metrics()) CopyRow(plan->metrics, planned.row, g->mutable_metrics());
  }
  if (model != nullptr && v.explain_features > 0 && !order.empty()) {
    std::vector<int> rows;
    for (std::size_t i : order) rows.push_back(plan->grasps[i].row);
    if (absl::Status s = Explain(*model, plan->features, rows, v.explain_features, response->mutable_grasps());
        !s.ok()) {
      return s;
    }
  }

  response->set_frame_id(request.cloud().frame_id());
  ToProto(v.gripper, response->mutable_gripper());
  response->set_task(request.task());
  if (v.model) response->set_task_model_version(v.model->info().version);
  FillAbsentScores(v.model, registry_empty, returned_scores, response);

  grasp::v1::CandidateCounts* counts = response->mutable_counts();
  counts->set_synthesized(plan->candidates_synthesized);
  counts->set_rejected_cloud_collision(plan->rejected_cloud_collision);
  counts->set_rejected_scene_collision(plan->rejected_scene_collision);
  counts->set_rejected_too_wide(plan->rejected_too_wide);
  counts->set_rejected_empty(plan->rejected_empty);
  counts->set_rejected_duplicate(plan->rejected_duplicate);
  counts->set_rejected_by_task(rejected_by_task);
  counts->set_returned(response->grasps_size());

  ToProto(plan->preprocess, v.plan.preprocess.voxel_size_m, dropped, response->mutable_preprocess());
  ToProto(plan->object_frame, response->mutable_object_frame());
  if (response->grasps_size() == 0) {
    response->set_empty_reason(EmptyReason(*plan, rejected_by_task, request.task(), task_scores,
                                           model != nullptr ? &model->info() : nullptr));
  }
  FillNames(request.return_features(), request.return_metrics(), response);
  response->set_seed(request.seed());
  return absl::OkStatus();
}

absl::Status RunEvaluateGrasps(const grasp::v1::EvaluateGraspsRequest& request, const ValidatedEvaluateRequest& v,
                               bool registry_empty, const grasp::StopCheck& stop,
                               grasp::v1::EvaluateGraspsResponse* response) {
  const Clock::time_point decode_start = Clock::now();
  std::size_t dropped = 0;
  absl::StatusOr<grasp::PointCloud> cloud = DecodeCloud(request.cloud(), v.layout, &dropped);
  if (!cloud.ok()) return cloud.status();
  response->mutable_timings()->set_decode_ms(MsSince(decode_start));
  if (absl::Status s = stop(); !s.ok()) return s;

  absl::StatusOr<grasp::EvaluateResult> result =
      grasp::EvaluateGrasps(*cloud, v.scene, v.gripper, v.grasps, v.plan, stop);
  if (!result.ok()) return result.status();
  ToProto(result->timings, response->mutable_timings());
  if (result->reasons.size() != v.grasps.size() || result->geometric_scores.size() != v.grasps.size() ||
      result->occluded_fractions.size() != v.grasps.size() || result->approach_clearances_m.size() != v.grasps.size()) {
    return absl::InternalError(absl::StrCat("EvaluateGrasps returned ", result->reasons.size(), " reasons and ",
                                            result->geometric_scores.size(), " scores for ", v.grasps.size(),
                                            " grasps"));
  }

  const TaskModel* model = ModelFor(v.model, *cloud, response);  // kept alive by v.model
  std::vector<TaskScores> task_scores;
  if (model != nullptr) {
    if (absl::Status s = stop(); !s.ok()) return s;
    const Clock::time_point scoring_start = Clock::now();
    absl::StatusOr<std::vector<TaskScores>> scores = model->Score(*result);
    if (!scores.ok()) return scores.status();
    if (scores->size() != v.grasps.size()) {
      return absl::InternalError(absl::StrCat("task model '", request.task(), "' returned ", scores->size(),
                                              " scores for ", v.grasps.size(), " grasps"));
    }
    task_scores = *std::move(scores);
    response->mutable_timings()->set_task_scoring_ms(MsSince(scoring_start));
  }

  std::vector<const TaskScores*> returned_scores;
  for (std::size_t i = 0; i < v.grasps.size(); ++i) {
    grasp::v1::EvaluatedGrasp* out = response->add_results();
    GraspToProto(v.grasps[i], v.gripper, out->mutable_grasp());
    out->set_collision(ToProto(result->reasons[i]));
    const TaskScores* ts = model != nullptr ? &task_scores[i] : nullptr;
    if (ts != nullptr) returned_scores.push_back(ts);
    ScoresToProto(result->geometric_scores[i], ts, out->mutable_grasp()->mutable_scores());
    out->mutable_grasp()->mutable_scores()->set_occluded_fraction(result->occluded_fractions[i]);
    out->mutable_grasp()->mutable_scores()->set_approach_clearance_m(result->approach_clearances_m[i]);
    if (request.return_features()) CopyRow(result->features, static_cast<int>(i), out->mutable_grasp()->mutable_features());
    if (request.return_metrics()) CopyRow(result->metrics, static_cast<int>(i), out->mutable_grasp()->mutable_metrics());
  }
  if (model != nullptr && v.explain_features > 0 &&
      result->features.rows() == static_cast<Eigen::Index>(v.grasps.size())) {
    std::vector<int> rows(v.grasps.size());
    std::iota(rows.begin(), rows.end(), 0);
    const absl::StatusOr<std::vector<models::GraspExplanation>> explanations =
        model->Explain(result->features, rows, v.explain_features);
    if (!explanations.ok()) return explanations.status();
    for (std::size_t i = 0; i < explanations->size(); ++i) {
      ToProto((*explanations)[i], response->mutable_results(static_cast<int>(i))->mutable_grasp()->mutable_explanation());
    }
  }
  response->set_frame_id(request.cloud().frame_id());
  ToProto(v.gripper, response->mutable_gripper());
  response->set_task(request.task());
  if (v.model) response->set_task_model_version(v.model->info().version);
  FillAbsentScores(v.model, registry_empty, returned_scores, response);
  ToProto(result->preprocess, v.plan.preprocess.voxel_size_m, dropped, response->mutable_preprocess());
  FillNames(request.return_features(), request.return_metrics(), response);
  return absl::OkStatus();
}

}  // namespace graspd::server
