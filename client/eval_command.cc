#include "client/eval_command.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <filesystem>
#include <future>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <tuple>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <grpcpp/grpcpp.h>
#include <nlohmann/json.hpp>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/string_view.h"
#include "client/command_util.h"
#include "client/eval_concordance.h"
#include "client/eval_data.h"
#include "client/eval_report.h"
#include "client/eval_served.h"
#include "client/sim_command.h"
#include "grasp/cloud/prepared_cloud.h"
#include "grasp/collision/collision_checker.h"
#include "grasp/collision/grip_check.h"
#include "grasp/io/cloud_io.h"
#include "grasp/v1/grasp_planner.grpc.pb.h"
#include "grasp/v1/gripper_sim.grpc.pb.h"
#include "models/eval/bootstrap.h"
#include "models/eval/heldout_evaluation.h"
#include "server/convert.h"
#include "sim/objects/mesh_io.h"
#include "sim/teacher/task_teacher.h"

namespace graspd::client {
namespace {

using Json = nlohmann::json;

// Per-purpose seeds: the cloud index and a purpose tag mixed into the user's seed (SplitMix64
// finalizer), so that no two requests share a seed.
std::uint64_t Mix(std::uint64_t seed, std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (a + 1) + 0xBF58476D1CE4E5B9ULL * (b + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// FNV-1a of a task name (a seed stream per task that does not depend on the standard library).
std::uint64_t Fnv1a(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

// ---- items 1 and 2: models on held-out objects ----

// `shrinkage`: the served model's lmnn_shrinkage (trainer step 5a), applied to each split's LMNN;
// `cross_group`: the served model was trained with cross-object LMNN pairs (lmnn.h), so is each
// split's LMNN.
Json KnnHeldOut(const EvalDataset& data, const std::string& task, const EvalArgs& args, double shrinkage,
                bool cross_group) {
  const EvalGraspTable& t = data.grasps;
  Json j = {{"task", task}};
  const auto it = t.task_labels.find(task);
  if (it == t.task_labels.end()) return j.update({{"error", "no label column for the task"}}), j;
  std::vector<int> rows;
  for (int r = 0; r < it->second.size(); ++r) {
    if (it->second[r] >= 0) rows.push_back(r);
  }
  Eigen::MatrixXd X(static_cast<Eigen::Index>(rows.size()), t.features.cols());
  Eigen::VectorXi labels(static_cast<Eigen::Index>(rows.size())), groups(static_cast<Eigen::Index>(rows.size()));
  std::set<int> objects;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    X.row(static_cast<Eigen::Index>(i)) = t.features.row(rows[i]);
    labels[static_cast<Eigen::Index>(i)] = it->second[rows[i]];
    groups[static_cast<Eigen::Index>(i)] = t.object[rows[i]];
    objects.insert(t.object[rows[i]]);
  }
  j["rows"] = rows.size();
  j["positives"] = labels.sum();
  j["objects"] = objects.size();
  models::HeldOutKnnOptions options;
  options.splits.num_splits = args.knn_splits;
  options.threads = args.threads;
  options.splits.seed = Mix(args.seed, 1, Fnv1a(task));
  options.lmnn.seed = args.seed;
  options.histogram_mask = t.histogram_mask;
  options.lmnn_shrinkage = shrinkage;
  options.lmnn_cross_group = cross_group;
  // 002 §3.2's 25 % per class where whole objects allow it, else 0.75 x the minority fraction.
  options.splits.min_class_fraction = models::FeasibleClassFloor(labels);
  j["min_class_fraction"] = options.splits.min_class_fraction;
  if (absl::StatusOr<std::vector<models::TrainTestSplit>> splits = models::RepeatedGroupSplits(groups, labels, options.splits);
      splits.ok()) {
    int fallbacks = 0;
    for (const auto& split : *splits) fallbacks += !models::MeetsClassFloor(labels, split, options.splits.min_class_fraction);
    j["splits_below_class_floor"] = fallbacks;
  }
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<models::KnnComparison> knn = models::CompareKnnHeldOut(X, labels, groups, options);
  if (!knn.ok()) return j.update({{"error", std::string(knn.status().message())}}), j;
  j["splits"] = knn->lmnn_accuracy.size();
  j["lmnn_mean"] = knn->lmnn_mean;
  j["lmnn_sd"] = knn->lmnn_sd;
  j["euclidean_mean"] = knn->euclidean_mean;
  j["euclidean_sd"] = knn->euclidean_sd;
  j["lmnn_accuracy"] = knn->lmnn_accuracy;
  j["shipped_lmnn_shrinkage"] = knn->shrinkage;
  j["lmnn_cross_group"] = cross_group;
  j["shrunk_mean"] = knn->shrunk_mean;
  j["shrunk_sd"] = knn->shrunk_sd;
  j["shrunk_accuracy"] = knn->shrunk_accuracy;
  j["euclidean_accuracy"] = knn->euclidean_accuracy;
  // The five most relevant features (mean LMNN weight over splits, 002 Fig. 7).
  std::vector<int> order(static_cast<std::size_t>(knn->weight_mean.size()));
  for (std::size_t d = 0; d < order.size(); ++d) order[d] = static_cast<int>(d);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return knn->weight_mean[a] > knn->weight_mean[b]; });
  Json top = Json::array();
  for (std::size_t k = 0; k < std::min<std::size_t>(5, order.size()); ++k) {
    top.push_back({{"feature", t.feature_names[order[k]]}, {"weight_mean", knn->weight_mean[order[k]]}});
  }
  j["top_weights"] = top;
  j["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return j;
}

// `models`: ServedTasks' records; each served model's GP input variant (trainer step 5b) is
// evaluated too when DefaultGpVariants does not contain it.
Json GpHeldOut(const EvalDataset& data, const EvalArgs& args, const Json& models) {
  const EvalGraspTable& t = data.grasps;
  Json j = {{"rows", t.metrics.rows()}, {"positives", t.success.sum()}, {"objects", data.objects.size()},
            {"metric_names", t.metric_names}};
  models::HeldOutGpOptions options;
  options.splits.num_splits = args.gp_splits;
  options.splits.seed = Mix(args.seed, 2, 0);
  options.gp.seed = args.seed;
  const int M = static_cast<int>(t.metrics.cols());
  options.variants = models::DefaultGpVariants(M);
  for (const auto& [task, m] : models.items()) {
    if (!m.contains("gp_num_selected") || !m.contains("gp_num_components")) continue;
    models::GpVariant v;
    v.num_selected = std::min(M, m["gp_num_selected"].get<int>());
    v.ttest_selection = v.num_selected < M;
    v.num_components = std::min(v.num_selected, m["gp_num_components"].get<int>());
    bool seen = false;
    for (const models::GpVariant& u : options.variants) {
      seen = seen || (u.ttest_selection == v.ttest_selection && u.num_selected == v.num_selected &&
                      u.num_components == v.num_components);
    }
    if (!seen) options.variants.push_back(v);
  }
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<std::vector<models::GpVariantResult>> results =
      models::EvaluateGpHeldOut(t.metrics, t.success, t.object, options);
  if (!results.ok()) return j.update({{"error", std::string(results.status().message())}}), j;
  Json variants = Json::array();
  for (const models::GpVariantResult& r : *results) {
    Json roc = Json::array();
    for (const models::RocPoint& p : r.roc) roc.push_back({p.false_positive_rate, p.true_positive_rate});
    Json selected = Json::array();
    if (!r.selected_per_split.empty()) {
      for (int c : r.selected_per_split.front()) selected.push_back(t.metric_names[c]);
    }
    variants.push_back({{"ttest_selection", r.variant.ttest_selection},
                        {"num_selected", r.variant.num_selected},
                        {"num_components", r.variant.num_components},
                        {"auc_mean", r.auc_mean},
                        {"auc_sd", r.auc_sd},
                        {"auc", r.auc},
                        {"false_positive_rate", r.false_positive_rate},
                        {"true_positive_rate", r.true_positive_rate},
                        {"selected_first_split", selected},
                        {"fit_seconds", r.fit_seconds},
                        {"roc", roc}});
  }
  j["splits"] = args.gp_splits;
  j["variants"] = variants;
  j["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return j;
}

// ---- items 3 and 4: the service ----

class EvalClient {
 public:
  explicit EvalClient(const ClientOptions& options, std::int64_t sim_timeout_ms)
      : options_(options), sim_options_(options) {
    sim_options_.timeout_ms = sim_timeout_ms;
    auto channel = MakeChannel(options);
    planner_ = grasp::v1::GraspPlanner::NewStub(channel);
    sim_ = grasp::v1::GripperSim::NewStub(channel);
  }

  grpc::Status ListTasks(grasp::v1::ListTasksResponse* out) {
    grpc::ClientContext context;
    SetDeadline(options_, &context);
    return planner_->ListTasks(&context, grasp::v1::ListTasksRequest(), out);
  }

  // `validate_top` > 0: ScoreGrasps shake-tests its best validate_top grasps, validate_trials
  // trials each, on the cloud's convex pieces (grasp.v1.ValidationOptions) and reorders them.
  grpc::Status Score(const grasp::v1::PointCloud& cloud, const std::string& task, int max_grasps, int candidates,
                     std::uint64_t seed, bool world_table, grasp::v1::ScoreGraspsResponse* out,
                     grasp::v1::GraspOrder order = grasp::v1::GRASP_ORDER_DEFAULT, int validate_top = 0,
                     int validate_trials = 0) {
    grasp::v1::ScoreGraspsRequest request;
    request.set_order(order);
    if (validate_top > 0) {
      request.mutable_validation()->set_top_k(validate_top);
      request.mutable_validation()->set_num_trials(validate_trials);
    }
    *request.mutable_cloud() = cloud;
    request.set_task(task);
    request.set_max_grasps(max_grasps);
    request.set_num_candidates(candidates);
    request.set_seed(seed);
    request.mutable_preprocessing()->set_remove_table_plane(true);
    if (plane_weak_quantile_ >= 0.0) request.mutable_preprocessing()->set_plane_weak_quantile(plane_weak_quantile_);
    if (world_table) {  // gen-data clouds are in the world frame, the table is z = 0
      request.mutable_scene()->mutable_table()->mutable_normal()->set_z(1.0);
    }
    grpc::ClientContext context;
    SetDeadline(options_, &context);
    return planner_->ScoreGrasps(&context, request, out);
  }

  // Shake-tests `grasps` on `object`, in requests of at most max_trials grasps x trials.
  grpc::Status Shake(const grasp::v1::SimObject& object, const std::vector<grasp::v1::Grasp>& grasps, int trials,
                     std::uint64_t seed, std::vector<grasp::v1::GraspShakeResult>* out) {
    constexpr int kMaxTrialsPerRequest = 500;  // the server's default cap (server_options.h)
    const std::size_t per_request = std::max<std::size_t>(1, kMaxTrialsPerRequest / std::max(1, trials));
    for (std::size_t begin = 0; begin < grasps.size(); begin += per_request) {
      grasp::v1::ShakeTestRequest request;
      *request.mutable_object() = object;
      request.set_num_trials(trials);
      request.set_seed(Mix(seed, 3, begin));
      for (std::size_t i = begin; i < std::min(grasps.size(), begin + per_request); ++i) *request.add_grasps() = grasps[i];
      grasp::v1::ShakeTestResponse response;
      grpc::ClientContext context;
      SetDeadline(sim_options_, &context);
      const grpc::Status status = sim_->ShakeTest(&context, request, &response);
      if (!status.ok()) return status;
      for (const auto& r : response.results()) out->push_back(r);
    }
    return grpc::Status::OK;
  }

  const ClientOptions& options() const { return options_; }
  void set_plane_weak_quantile(double q) { plane_weak_quantile_ = q; }

 private:
  ClientOptions options_, sim_options_;
  double plane_weak_quantile_ = -1.0;  // < 0: unset (the server's default)
  std::unique_ptr<grasp::v1::GraspPlanner::Stub> planner_;
  std::unique_ptr<grasp::v1::GripperSim::Stub> sim_;
};

// An --orders entry: "kde", "p", "combined", "rank" or "combined-rank", optionally with "+validated" (the server
// reorders the answer's top grasps by shake tests on the cloud, grasp.v1.ValidationOptions).
constexpr absl::string_view kValidatedSuffix = "+validated";

bool IsValidated(absl::string_view name) { return absl::EndsWith(name, kValidatedSuffix); }

absl::string_view BaseOrder(absl::string_view name) {
  return IsValidated(name) ? name.substr(0, name.size() - kValidatedSuffix.size()) : name;
}

bool IsOrderName(absl::string_view name) {
  const absl::string_view base = BaseOrder(name);
  return !base.empty() && GraspOrderFromName(std::string(base)).has_value();
}

// Only for names IsOrderName accepts.
grasp::v1::GraspOrder OrderFromName(absl::string_view name) {
  return GraspOrderFromName(std::string(BaseOrder(name))).value_or(grasp::v1::GRASP_ORDER_KDE);
}

// The methods compared: "task:<order>" per --orders entry (ScoreGrasps with the task in that
// order), "geometric" and "random".
std::vector<std::string> Methods(const EvalArgs& args) {
  std::vector<std::string> methods;
  for (const std::string& o : args.orders) methods.push_back("task:" + o);
  methods.push_back("geometric");
  methods.push_back("random");
  return methods;
}

// The answers on one cloud: task-aware per task and order, geometric, random collision-free.
struct CloudAnswers {
  std::map<std::string, std::map<std::string, std::vector<grasp::v1::Grasp>>> task;  // task -> method
  std::map<std::string, std::string> task_empty_reason;
  std::vector<grasp::v1::Grasp> geometric, random;
  std::vector<grasp::v1::Grasp> pool;  // every collision-free candidate (the task-agnostic answer)
  std::size_t collision_free = 0;
  grasp::v1::GripperSpec gripper;

  const std::vector<grasp::v1::Grasp>& Of(const std::string& task, const std::string& method) const {
    static const std::vector<grasp::v1::Grasp> kNone;
    if (method == "geometric") return geometric;
    if (method == "random") return random;
    const auto t = this->task.find(task);
    if (t == this->task.end()) return kNone;
    const auto m = t->second.find(method);
    return m == t->second.end() ? kNone : m->second;
  }
};

int Answer(EvalClient& client, const grasp::v1::PointCloud& cloud, const std::vector<std::string>& tasks,
           const EvalArgs& args, std::uint64_t seed, bool world_table, CloudAnswers* out, std::ostream& err) {
  constexpr int kAllCollisionFree = 1000;  // the server's default max_grasps cap
  grasp::v1::ScoreGraspsResponse pool;
  grpc::Status status = client.Score(cloud, "", kAllCollisionFree, args.candidates, seed, world_table, &pool);
  if (!status.ok()) return RpcFailed("eval (ScoreGrasps)", status, client.options(), err);
  out->gripper = pool.gripper();
  out->collision_free = static_cast<std::size_t>(pool.grasps_size());
  out->pool.assign(pool.grasps().begin(), pool.grasps().end());
  // Geometric baseline: the task-agnostic answer's order (geometric score, best first).
  for (int i = 0; i < std::min(args.top, pool.grasps_size()); ++i) out->geometric.push_back(pool.grasps(i));
  // Random baseline: `top` collision-free candidates drawn without replacement (seeded
  // Fisher–Yates on the candidate order, so the draw is the same on every machine).
  std::vector<int> order(static_cast<std::size_t>(pool.grasps_size()));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::mt19937_64 rng(Mix(seed, 4, 0));
  for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng() % i]);
  for (int i = 0; i < std::min(args.top, pool.grasps_size()); ++i) out->random.push_back(pool.grasps(order[i]));
  for (const std::string& task : tasks) {
    for (const std::string& order : args.orders) {
      grasp::v1::ScoreGraspsResponse response;
      status = client.Score(cloud, task, args.top, args.candidates, seed, world_table, &response, OrderFromName(order),
                            IsValidated(order) ? (args.validate_top > 0 ? args.validate_top : args.top) : 0,
                            args.validate_trials);
      if (!status.ok()) return RpcFailed("eval (ScoreGrasps)", status, client.options(), err);
      out->task[task]["task:" + order].assign(response.grasps().begin(), response.grasps().end());
      if (response.grasps_size() == 0) out->task_empty_reason[task] = response.empty_reason();
    }
  }
  return kOk;
}

// Shake-tests every distinct grasp of `answers`. Grasps are told apart by candidate id: the
// requests of one cloud share seed and candidate count, so synthesis gives each id one pose.
int ShakeAnswers(EvalClient& client, const grasp::v1::SimObject& object, const CloudAnswers& answers,
                 const EvalArgs& args, std::uint64_t seed, std::map<std::uint32_t, grasp::v1::GraspShakeResult>* out,
                 std::ostream& err) {
  std::vector<grasp::v1::Grasp> unique;
  std::set<std::uint32_t> seen;
  auto add = [&](const std::vector<grasp::v1::Grasp>& grasps) {
    for (const auto& g : grasps) {
      if (seen.insert(g.id()).second) unique.push_back(g);
    }
  };
  for (const auto& [task, methods] : answers.task) {
    for (const auto& [method, grasps] : methods) add(grasps);
  }
  add(answers.geometric);
  add(answers.random);
  std::vector<grasp::v1::GraspShakeResult> results;
  const grpc::Status status = client.Shake(object, unique, args.trials, seed, &results);
  if (!status.ok()) return RpcFailed("eval (ShakeTest)", status, client.options(), err);
  for (const auto& r : results) (*out)[r.grasp_id()] = r;
  return kOk;
}

// `viewpoint`: the cloud's sensor origin (null: not recorded); `occlusion`: a checker over the
// cloud as the server prepares it (null: not recorded); `prepared` and `spec`: that cloud and the
// answer's gripper, for grip_contact_cos / grip_contact_depth_m (null: not recorded). approach_dot_view = a.r and
// closing_dot_view = |b.r|, r the unit ray from the viewpoint to the grasp position: a palm that
// comes from behind the object (a.r < 0) or a finger that closes from behind it (|b.r| near 1)
// moves through space the camera did not see.
Json GraspRecord(const grasp::v1::Grasp& g, int rank, const grasp::v1::GraspShakeResult* shake,
                 const sim::TeacherLabel* label, const Eigen::Vector3d* viewpoint = nullptr,
                 const grasp::CollisionChecker* occlusion = nullptr, const grasp::PreparedCloud* prepared = nullptr,
                 const grasp::GripperSpec* spec = nullptr) {
  Json j = {{"rank", rank},
            {"id", g.id()},
            {"pose", {g.position().x(), g.position().y(), g.position().z(), g.orientation().x(), g.orientation().y(),
                      g.orientation().z(), g.orientation().w(), g.width_m()}},
            {"geometric_score", g.scores().geometric_score()}};
  if (viewpoint != nullptr) {
    const Eigen::Vector3d p(g.position().x(), g.position().y(), g.position().z());
    const Eigen::Matrix3d R =
        Eigen::Quaterniond(g.orientation().w(), g.orientation().x(), g.orientation().y(), g.orientation().z())
            .normalized()
            .toRotationMatrix();
    const Eigen::Vector3d r = p - *viewpoint;
    if (r.norm() > 0) {
      j["approach_dot_view"] = R.col(2).dot(r.normalized());
      j["closing_dot_view"] = std::abs(R.col(0).dot(r.normalized()));
    }
  }
  // Largest share of the palm's / a finger's swept volume hidden behind the seen surface.
  if (occlusion != nullptr) j["occluded_fraction"] = occlusion->OccludedFraction(server::GraspFromProto(g));
  // The room the opened hand leaves on the approach, as graspd measured it.
  if (g.scores().has_approach_clearance_m()) j["approach_clearance_m"] = g.scores().approach_clearance_m();
  // Where the pads close on the prepared cloud (grasp::AnalyzeGrip): mean |n.b| of the weaker
  // pad's contact normals and how far past the fingertip edge its deepest contact lies.
  if (prepared != nullptr && spec != nullptr) {
    const grasp::GripContacts grip = grasp::AnalyzeGrip(*prepared, server::GraspFromProto(g), *spec);
    j["grip_contact_cos"] = grip.contact_cos;
    j["grip_contact_depth_m"] = grip.contact_depth_m;
  }
  if (g.scores().has_p_success()) j["p_success"] = g.scores().p_success();
  if (g.scores().has_success_rank()) j["success_rank"] = g.scores().success_rank();
  // A validated order's grasps: the held fraction on the cloud's reconstruction (the server's),
  // next to "success_rate" on the true mesh.
  if (g.scores().has_validated_success_rate()) j["validated_success_rate"] = g.scores().validated_success_rate();
  if (g.scores().has_kde_log_likelihood()) j["kde_log_likelihood"] = g.scores().kde_log_likelihood();
  if (shake != nullptr) {
    j["success_rate"] = shake->success_rate();
    std::map<std::string, int> outcomes;
    for (const auto& t : shake->trials()) ++outcomes[grasp::v1::TrialOutcome_Name(t.outcome())];
    j["outcomes"] = outcomes;
  }
  if (label != nullptr) {
    j["satisfied"] = label->positive;
    j["teacher_reason"] = label->reason;
  }
  return j;
}

// Trial outcome counts (proto names, e.g. "COLLIDED_ON_APPROACH") of a grasp record into `counts`.
void AddOutcomes(const Json& grasp, std::map<std::string, int>* counts) {
  if (!grasp.contains("outcomes")) return;
  for (const auto& [name, n] : grasp["outcomes"].items()) (*counts)[name] += n.get<int>();
}

// What the teacher and the pool's shake tests say of one (cloud, task) pair's collision-free
// candidates; < 0 = not judged. `held`: candidates whose success rate (pool shake test) reaches
// the threshold, whatever the task; `achievable`: of those, the ones the teacher judges to
// satisfy the task. No order of the candidates gets a held (or held and satisfied) top 1 on a
// pair without one, so the pairs with one are the ceiling of ranking; the rest is lost to the
// candidates (synthesis, the gripper's reach).
struct PairCandidates {
  int satisfiable = -1;
  int held = -1;
  int achievable = -1;
};

// Aggregates of one (task, method) over clouds; an empty answer counts as a failure.
// A pair is *satisfiable* when the teacher judges at least one of the cloud's collision-free
// candidates to satisfy the task: no order of those candidates can satisfy the others, so an
// empty answer there is a right abstention and any answer there is unsatisfied.
struct Tally {
  int clouds = 0, answered = 0;
  int satisfiable = 0, top1_satisfied_satisfiable = 0, empty_satisfiable = 0, empty_unsatisfiable = 0;
  bool satisfiable_known = true;
  // Ceiling (--pool-trials): pairs with a held candidate and their held top 1s; pairs with a held
  // and satisfying candidate and their held-and-satisfied top 1s.
  int held_possible = 0, top1_held_possible = 0, achievable = 0, top1_both_achievable = 0;
  bool pool_known = true;
  double top1_success = 0, topk_success = 0;
  int top1_held = 0, top1_satisfied = 0, topk_satisfied_count = 0, topk_count = 0, top1_both = 0;
  double topk_satisfied_sum = 0;
  bool judged = true;
  std::map<std::string, int> top1_outcomes, topk_outcomes;  // trials per outcome
  // Per (cloud, task) pair, in the order added (the same for every method): the top-1 grasp's
  // success rate, satisfied and held-and-satisfied (0 for an empty answer), and its object.
  std::vector<double> pair_success, pair_satisfied, pair_both;
  std::vector<int> pair_object;
  void Add(const Json& grasps, double threshold, int object, const PairCandidates& candidates) {
    ++clouds;
    pair_object.push_back(object);
    const bool any = !grasps.empty();
    const double first_rate = any ? grasps.front().value("success_rate", 0.0) : 0.0;
    const bool first_satisfied = any && grasps.front().value("satisfied", false);
    const int satisfiable_candidates = candidates.satisfiable;
    if (candidates.held < 0 || candidates.achievable < 0) {
      pool_known = false;
    } else {
      if (candidates.held > 0) {
        ++held_possible;
        top1_held_possible += first_rate >= threshold;
      }
      if (candidates.achievable > 0) {
        ++achievable;
        top1_both_achievable += first_satisfied && first_rate >= threshold;
      }
    }
    if (satisfiable_candidates < 0) {
      satisfiable_known = false;
    } else if (satisfiable_candidates > 0) {
      ++satisfiable;
      top1_satisfied_satisfiable += first_satisfied;
      empty_satisfiable += !any;
    } else {
      empty_unsatisfiable += !any;
    }
    pair_success.push_back(first_rate);
    pair_satisfied.push_back(first_satisfied ? 1.0 : 0.0);
    pair_both.push_back(first_satisfied && first_rate >= threshold ? 1.0 : 0.0);
    if (!any) return;
    ++answered;
    const Json& first = grasps.front();
    AddOutcomes(first, &top1_outcomes);
    for (const Json& g : grasps) AddOutcomes(g, &topk_outcomes);
    const double rate = first.value("success_rate", 0.0);
    top1_success += rate;
    top1_held += rate >= threshold;
    if (first.contains("satisfied")) {
      top1_satisfied += first["satisfied"].get<bool>();
      top1_both += first["satisfied"].get<bool>() && rate >= threshold;
    } else {
      judged = false;
    }
    double sum = 0, satisfied = 0;
    for (const Json& g : grasps) {
      sum += g.value("success_rate", 0.0);
      satisfied += g.value("satisfied", false);
    }
    topk_success += sum / static_cast<double>(grasps.size());
    topk_satisfied_sum += satisfied / static_cast<double>(grasps.size());
  }
  Json ToJson() const {
    const double n = std::max(1, clouds);
    Json j = {{"clouds", clouds},
              {"answered", answered},
              {"top1_success", top1_success / n},
              {"top1_success_answered", top1_success / std::max(1, answered)},
              {"top1_held", top1_held / n},
              {"topk_success", topk_success / n},
              {"top1_outcomes", top1_outcomes},
              {"topk_outcomes", topk_outcomes}};
    if (judged) {
      j["top1_satisfied"] = top1_satisfied / n;
      j["topk_satisfied"] = topk_satisfied_sum / n;
      j["top1_success_and_satisfied"] = top1_both / n;
    }
    if (judged && satisfiable_known) {
      j["satisfiable"] = satisfiable;
      j["top1_satisfied_satisfiable"] = top1_satisfied_satisfiable / static_cast<double>(std::max(1, satisfiable));
      j["empty_satisfiable"] = empty_satisfiable;
      j["empty_unsatisfiable"] = empty_unsatisfiable;
    }
    if (judged && pool_known) {
      const auto share = [](int k, int n) { return k / static_cast<double>(std::max(1, n)); };
      j["held_possible"] = held_possible;
      j["top1_held_held_possible"] = share(top1_held_possible, held_possible);
      j["achievable"] = achievable;
      j["ceiling_success_and_satisfied"] = share(achievable, clouds);
      j["top1_both_achievable"] = share(top1_both_achievable, achievable);
    }
    return j;
  }
};

// 95 % confidence intervals of the pooled top-1 rates, and of each method's paired difference to
// the baselines on the same (cloud, task) pairs, by the cluster bootstrap over objects
// (models/eval/bootstrap.h): a cloud's tasks and an object's views are not independent.
void AddPooledIntervals(const std::map<std::string, Tally>& pooled, std::uint64_t seed, Json* out) {
  models::BootstrapOptions options;
  options.seed = seed;
  const auto interval = [&](const std::vector<double>& values, const std::vector<int>& groups) -> Json {
    absl::StatusOr<models::MeanInterval> ci = models::ClusterBootstrapMean(values, groups, options);
    if (!ci.ok()) return nullptr;
    return {{"mean", ci->mean}, {"lo", ci->lo}, {"hi", ci->hi}};
  };
  const std::vector<std::pair<const char*, std::vector<double> Tally::*>> rates = {
      {"top1_success", &Tally::pair_success},
      {"top1_satisfied", &Tally::pair_satisfied},
      {"top1_success_and_satisfied", &Tally::pair_both}};
  for (const auto& [method, tally] : pooled) {
    if (tally.pair_object.empty()) continue;
    Json& j = (*out)[method];
    for (const auto& [name, member] : rates) j["ci95"][name] = interval(tally.*member, tally.pair_object);
    if (method == "random" || method == "geometric") continue;  // differences of the task-aware methods only
    std::vector<std::string> baselines = {"random", "geometric"};
    if (IsValidated(method)) baselines.emplace_back(std::string(BaseOrder(method)));  // "task:combined+validated" - "task:combined"
    for (const std::string& baseline : baselines) {
      const auto b = pooled.find(baseline);
      if (b == pooled.end() || b->second.pair_object != tally.pair_object) continue;
      for (const auto& [name, member] : rates) {
        const std::vector<double>& mine = tally.*member;
        const std::vector<double>& theirs = b->second.*member;
        std::vector<double> difference(mine.size());
        for (std::size_t i = 0; i < mine.size(); ++i) difference[i] = mine[i] - theirs[i];
        j["minus_" + baseline][name] = interval(difference, tally.pair_object);
      }
    }
  }
}

// Trial outcomes per method over the distinct grasps of all clouds (the geometric and random
// answers of a cloud are the same for every task, so the per-task tallies count them once per
// task), and by where the palm comes from relative to the camera (approach_dot_view bins), by
// occluded fraction, and by where the pads meet the cloud (grip_contact_cos / _depth_m bins).
struct OutcomePool {
  struct Counts {
    int grasps = 0;
    std::map<std::string, int> trials;
  };
  std::map<std::string, Counts> top1, topk;                    // method ->
  std::map<std::string, std::map<std::string, Counts>> topk_by_approach, topk_by_occluded, topk_by_grip_cos,
      topk_by_grip_depth;  // method -> bin ->
  std::set<std::tuple<int, std::string, std::uint32_t>> seen1, seenk;

  // Bin labels; client/eval_report.cc lists them in this order.
  static std::string ApproachBin(double a_r) {
    if (a_r < -0.5) return "a.r < -0.5";
    if (a_r < 0.0) return "-0.5 <= a.r < 0";
    if (a_r < 0.5) return "0 <= a.r < 0.5";
    return "a.r >= 0.5";
  }
  static std::string OccludedBin(double f) {
    if (f <= 0.0) return "0";
    if (f <= 0.05) return "(0, 0.05]";
    if (f <= 0.2) return "(0.05, 0.2]";
    if (f <= 0.5) return "(0.2, 0.5]";
    return "> 0.5";
  }
  static std::string GripCosBin(double c) {
    if (c <= 0.0) return "no contact";
    if (c < 0.7) return "< 0.7";
    if (c < 0.85) return "[0.7, 0.85)";
    if (c < 0.95) return "[0.85, 0.95)";
    return ">= 0.95";
  }
  static std::string GripDepthBin(double d) {
    if (d < 0.004) return "< 4 mm";
    if (d < 0.008) return "[4, 8) mm";
    if (d < 0.012) return "[8, 12) mm";
    if (d < 0.02) return "[12, 20) mm";
    return ">= 20 mm";
  }
  void Add(int cloud, const std::string& method, const Json& grasps) {
    for (const Json& g : grasps) {
      const std::uint32_t id = g["id"].get<std::uint32_t>();
      if (g["rank"].get<int>() == 1 && seen1.insert({cloud, method, id}).second) {
        ++top1[method].grasps;
        AddOutcomes(g, &top1[method].trials);
      }
      if (!seenk.insert({cloud, method, id}).second) continue;
      ++topk[method].grasps;
      AddOutcomes(g, &topk[method].trials);
      if (g.contains("approach_dot_view")) {
        Counts& c = topk_by_approach[method][ApproachBin(g["approach_dot_view"].get<double>())];
        ++c.grasps;
        AddOutcomes(g, &c.trials);
      }
      if (g.contains("occluded_fraction")) {
        Counts& c = topk_by_occluded[method][OccludedBin(g["occluded_fraction"].get<double>())];
        ++c.grasps;
        AddOutcomes(g, &c.trials);
      }
      if (g.contains("grip_contact_cos")) {
        Counts& c = topk_by_grip_cos[method][GripCosBin(g["grip_contact_cos"].get<double>())];
        ++c.grasps;
        AddOutcomes(g, &c.trials);
      }
      if (g.contains("grip_contact_depth_m") && g.value("grip_contact_cos", 0.0) > 0.0) {
        Counts& c = topk_by_grip_depth[method][GripDepthBin(g["grip_contact_depth_m"].get<double>())];
        ++c.grasps;
        AddOutcomes(g, &c.trials);
      }
    }
  }
  static Json ToJson(const Counts& c) { return {{"grasps", c.grasps}, {"trials", c.trials}}; }
  Json ToJson() const {
    Json j = {{"top1", Json::object()},
              {"topk", Json::object()},
              {"topk_by_approach_view", Json::object()},
              {"topk_by_occluded_fraction", Json::object()},
              {"topk_by_grip_contact_cos", Json::object()},
              {"topk_by_grip_contact_depth", Json::object()}};
    for (const auto& [m, c] : top1) j["top1"][m] = ToJson(c);
    for (const auto& [m, c] : topk) j["topk"][m] = ToJson(c);
    for (const auto& [m, bins] : topk_by_approach) {
      for (const auto& [bin, c] : bins) j["topk_by_approach_view"][m][bin] = ToJson(c);
    }
    for (const auto& [m, bins] : topk_by_occluded) {
      for (const auto& [bin, c] : bins) j["topk_by_occluded_fraction"][m][bin] = ToJson(c);
    }
    for (const auto& [m, bins] : topk_by_grip_cos) {
      for (const auto& [bin, c] : bins) j["topk_by_grip_contact_cos"][m][bin] = ToJson(c);
    }
    for (const auto& [m, bins] : topk_by_grip_depth) {
      for (const auto& [bin, c] : bins) j["topk_by_grip_contact_depth"][m][bin] = ToJson(c);
    }
    return j;
  }
};

std::vector<std::string> ServedTasks(EvalClient& client, const EvalArgs& args, Json* models, std::ostream& err,
                                     int* code) {
  grasp::v1::ListTasksResponse tasks;
  const grpc::Status status = client.ListTasks(&tasks);
  if (!status.ok()) {
    *code = RpcFailed("eval (ListTasks)", status, client.options(), err);
    return {};
  }
  std::vector<std::string> served;
  for (const auto& t : tasks.tasks()) {
    if (t.status() != grasp::v1::SERVING) continue;
    (*models)[t.task()] = {{"version", t.version()}, {"data_hash", t.metadata().count("data_hash") ? t.metadata().at("data_hash") : ""}};
    // Trainer step 5's choices (absent in models trained before it: unshrunk LMNN, t-test 3 x 3).
    Json& m = (*models)[t.task()];
    m["lmnn_shrinkage"] = t.training_metrics().count("lmnn_shrinkage") ? t.training_metrics().at("lmnn_shrinkage") : 0.0;
    m["lmnn_cross_group"] = t.metadata().count("option.lmnn_cross_group") && t.metadata().at("option.lmnn_cross_group") == "true";
    int selected = 3, components = 3;
    if (t.metadata().count("option.num_selected_metrics")) {
      (void)absl::SimpleAtoi(t.metadata().at("option.num_selected_metrics"), &selected);
    }
    if (t.metadata().count("option.num_components")) (void)absl::SimpleAtoi(t.metadata().at("option.num_components"), &components);
    m["gp_num_selected"] = selected;
    m["gp_num_components"] = components;
    if (args.tasks.empty() || std::find(args.tasks.begin(), args.tasks.end(), t.task()) != args.tasks.end()) {
      served.push_back(t.task());
    }
  }
  for (const std::string& t : args.tasks) {
    if (std::find(served.begin(), served.end(), t) == served.end()) {
      err << "graspctl eval: task '" << t << "' is not served by " << client.options().target << "\n";
      *code = kLocalError;
      return {};
    }
  }
  *code = kOk;
  return served;
}

}  // namespace

int RunEval(const ClientOptions& options, const EvalArgs& args, std::ostream& out, std::ostream& err) {
  const auto start = std::chrono::steady_clock::now();
  for (const std::string& o : args.orders) {
    if (!IsOrderName(o)) {
      err << "graspctl eval: --orders '" << o << "': want kde, p, combined, rank or combined-rank, each optionally with +validated\n";
      return kLocalError;
    }
  }
  if (args.orders.empty()) {
    err << "graspctl eval: --orders needs at least one of kde, p, combined, rank, combined-rank\n";
    return kLocalError;
  }
  if (args.top < 1 || args.trials < 1 || args.validate_trials < 1 || args.validate_top < 0 || args.knn_splits < 0 ||
      args.gp_splits < 0 || args.max_clouds < 0 || args.pool_trials < 0) {
    err << "graspctl eval: --top, --trials and --validate-trials must be >= 1, splits, --validate-top, "
           "--max-clouds and --pool-trials >= 0\n";
    return kLocalError;
  }
  absl::StatusOr<EvalDataset> data = ReadEvalDataset(args.data_dir);
  if (!data.ok()) {
    err << "graspctl eval: " << data.status().message() << "\n";
    return kLocalError;
  }
  Json report = {{"format", "graspd-eval/1"}};
  report["config"] = {{"data", data->dir},       {"data_seed", data->seed},     {"target", options.target},
                      {"top", args.top},         {"trials", args.trials},       {"candidates", args.candidates},
                      {"seed", args.seed},       {"max_clouds", args.max_clouds}, {"knn_splits", args.knn_splits},
                      {"gp_splits", args.gp_splits}, {"reconstruction", args.reconstruction},
                      {"methods", Methods(args)},
                      {"validate_top", args.validate_top > 0 ? args.validate_top : args.top},
                      {"validate_trials", args.validate_trials},
                      {"pool_trials", args.pool_trials},
                      {"success_threshold", data->success_threshold}};
  if (args.plane_weak_quantile >= 0.0) report["config"]["plane_weak_quantile"] = args.plane_weak_quantile;
  // Held out by instance: no object seed of DIR may be among the training data's.
  Json held_out = {{"objects", data->objects.size()}, {"grasps", data->grasps.features.rows()}};
  if (!args.train_manifests.empty()) {
    std::set<std::uint64_t> training;  // every instance seed of every training manifest
    for (const std::string& manifest : args.train_manifests) {
      absl::StatusOr<std::vector<std::uint64_t>> seeds = ReadManifestObjectSeeds(manifest);
      if (!seeds.ok()) {
        err << "graspctl eval: " << seeds.status().message() << "\n";
        return kLocalError;
      }
      training.insert(seeds->begin(), seeds->end());
    }
    std::vector<std::string> shared;
    for (const EvalObject& o : data->objects) {
      if (training.count(o.seed)) shared.push_back(o.name);
    }
    held_out["training_manifest"] = absl::StrJoin(args.train_manifests, ", ");
    held_out["training_objects"] = training.size();
    held_out["shared_instances"] = shared.size();
    if (!shared.empty()) {
      err << "graspctl eval: " << shared.size() << " object instance(s) of " << args.data_dir
          << " are in the training data (" << absl::StrJoin(shared, ", ")
          << "): generate the evaluation set with another --seed\n";
      return kLocalError;
    }
  }
  report["held_out"] = held_out;

  EvalClient client(options, args.sim_timeout_ms);
  client.set_plane_weak_quantile(args.plane_weak_quantile);
  int code = kOk;
  Json served_models = Json::object();
  const std::vector<std::string> tasks = ServedTasks(client, args, &served_models, err, &code);
  if (code != kOk) return code;
  report["models"] = served_models;

  // Items 1 and 2.
  if (!args.quiet) err << "eval: k-NN (LMNN vs Euclidean) on held-out objects, " << args.knn_splits << " splits\n";
  Json knn = Json::object();
  if (args.knn_splits > 0) {
    // Tasks are independent: one thread each (the splits inside a task stay sequential, so the
    // numbers do not depend on the thread count).
    std::vector<std::future<Json>> futures;
    for (const std::string& task : tasks) {
      const double shrinkage = served_models.contains(task) ? served_models[task].value("lmnn_shrinkage", 0.0) : 0.0;
      const bool cross_group = served_models.contains(task) && served_models[task].value("lmnn_cross_group", false);
      futures.push_back(std::async(std::launch::async, [&, task, shrinkage, cross_group] {
        return KnnHeldOut(*data, task, args, shrinkage, cross_group);
      }));
    }
    for (std::size_t t = 0; t < tasks.size(); ++t) knn[tasks[t]] = futures[t].get();
  }
  report["knn"] = knn;
  if (args.gp_splits > 0) {
    if (!args.quiet) err << "eval: GP AUC variants on held-out objects, " << args.gp_splits << " splits\n";
    report["gp"] = GpHeldOut(*data, args, served_models);
  }
  if (!args.models_dir.empty()) {
    report["served"] = ServedModelsOnHeldOut(*data, served_models, args.models_dir, Mix(args.seed, 9, 0));
  }

  // Item 3: the service on DIR's clouds, simulated on the true meshes, judged by the teacher.
  std::map<std::string, std::map<std::string, Tally>> tallies;  // task -> method -> tally
  std::map<std::string, Tally> pooled;  // method -> tally over all (cloud, task) pairs
  OutcomePool outcome_pool;
  Json clouds = Json::array();
  int cloud_index = 0;
  int object_index = -1;
  for (const EvalObject& object : data->objects) {
    if (args.max_clouds > 0 && cloud_index >= args.max_clouds) break;
    ++object_index;
    absl::StatusOr<sim::LabelledMesh> mesh = sim::ReadMeshFile(object.mesh_path);
    if (!mesh.ok()) {
      err << "graspctl eval: " << mesh.status().message() << "\n";
      return kLocalError;
    }
    sim::TeacherOptions teacher_options;
    teacher_options.seed = object.seed;
    absl::StatusOr<sim::TaskTeacher> teacher = sim::TaskTeacher::Create(*std::move(mesh), teacher_options);
    if (!teacher.ok()) {
      err << "graspctl eval: " << object.mesh_path << ": " << teacher.status().message() << "\n";
      return kLocalError;
    }
    std::vector<std::string> applicable;
    for (const std::string& task : tasks) {
      absl::StatusOr<sim::Task> t = sim::ParseTask(task);
      if (t.ok() && teacher->Applies(*t)) applicable.push_back(task);
    }
    grasp::v1::SimObject sim_object;
    if (!SimObjectFromMeshFile(object.mesh_path, 1.0, /*file_density=*/true, &sim_object, err)) return kLocalError;
    for (const EvalView& view : object.views) {
      if (args.max_clouds > 0 && cloud_index >= args.max_clouds) break;
      const std::uint64_t seed = Mix(args.seed, 5, static_cast<std::uint64_t>(cloud_index));
      ++cloud_index;
      std::optional<LoadedCloud> cloud = LoadCloud(view.cloud_path, "world", err);
      if (!cloud) return kLocalError;
      CloudAnswers answers;
      if (int c = Answer(client, cloud->proto, applicable, args, seed, /*world_table=*/true, &answers, err); c != kOk) {
        return c;
      }
      std::map<std::uint32_t, grasp::v1::GraspShakeResult> shaken;
      if (int c = ShakeAnswers(client, sim_object, answers, args, seed, &shaken, err); c != kOk) return c;
      const grasp::GripperSpec spec = server::FromProto(answers.gripper);
      const Eigen::Vector3d viewpoint(cloud->proto.viewpoint().x(), cloud->proto.viewpoint().y(),
                                      cloud->proto.viewpoint().z());
      // The cloud as the server prepares it (same preprocessing options and seed), for the
      // grasps' occluded fractions (grasp::OcclusionMap).
      std::unique_ptr<grasp::PreparedCloud> prepared;
      std::unique_ptr<grasp::CollisionChecker> occlusion;
      if (absl::StatusOr<grasp::PointCloud> raw = grasp::ReadCloudFile(view.cloud_path); raw.ok()) {
        grasp::PreprocessOptions preprocess;
        preprocess.remove_table_plane = true;
        if (args.plane_weak_quantile >= 0.0) preprocess.plane_weak_quantile = args.plane_weak_quantile;
        preprocess.seed = seed;
        if (auto p = grasp::Preprocess(*raw, preprocess); p.ok()) {
          prepared = *std::move(p);
          occlusion = std::make_unique<grasp::CollisionChecker>(*prepared, grasp::Scene{}, spec);
        }
      }
      Json record = {{"object", object.name}, {"class", object.object_class}, {"view", view.view},
                     {"cloud", view.cloud_path}, {"collision_free", answers.collision_free}};
      // --pool-trials: every collision-free candidate's success rate (an answer's grasp keeps the
      // rate of its `trials` shake test; the others are shake-tested here).
      std::map<std::uint32_t, double> pool_rate;
      if (args.pool_trials > 0) {
        std::vector<grasp::v1::Grasp> rest;
        for (const grasp::v1::Grasp& g : answers.pool) {
          const auto s = shaken.find(g.id());
          if (s != shaken.end()) {
            pool_rate[g.id()] = s->second.success_rate();
          } else {
            rest.push_back(g);
          }
        }
        std::vector<grasp::v1::GraspShakeResult> results;
        const grpc::Status status = client.Shake(sim_object, rest, args.pool_trials, Mix(seed, 10, 0), &results);
        if (!status.ok()) return RpcFailed("eval (ShakeTest, pool)", status, client.options(), err);
        for (const auto& r : results) pool_rate[r.grasp_id()] = r.success_rate();
      }
      // Teacher-positive collision-free candidates of this cloud, per task (one LabelAll each), and
      // with --pool-trials those that also hold.
      std::array<int, sim::kNumTasks> positives{}, achievable{};
      int pool_held = 0;
      Json pool_records = Json::array();  // --pool-trials: each candidate's pose, rate and satisfied tasks
      for (const grasp::v1::Grasp& g : answers.pool) {
        const auto rate = pool_rate.find(g.id());
        const bool holds = rate != pool_rate.end() && rate->second >= data->success_threshold;
        pool_held += holds;
        absl::StatusOr<std::array<sim::TeacherLabel, sim::kNumTasks>> labels =
            teacher->LabelAll(server::GraspFromProto(g), spec);
        if (!labels.ok()) continue;
        Json satisfied = Json::array();
        for (int i = 0; i < sim::kNumTasks; ++i) {
          positives[i] += (*labels)[i].positive;
          achievable[i] += (*labels)[i].positive && holds;
          if ((*labels)[i].positive) satisfied.push_back(std::string(sim::TaskName(static_cast<sim::Task>(i))));
        }
        if (rate != pool_rate.end()) {
          Json r = GraspRecord(g, /*rank=*/0, nullptr, nullptr);
          r["success_rate"] = rate->second;
          r["satisfied_tasks"] = satisfied;
          pool_records.push_back(r);
        }
      }
      for (const std::string& task : applicable) {
        const sim::Task t = *sim::ParseTask(task);
        Json per_method = Json::object();
        const int satisfiable = positives[static_cast<int>(t)];
        PairCandidates candidates;
        candidates.satisfiable = satisfiable;
        if (args.pool_trials > 0) {
          candidates.held = pool_held;
          candidates.achievable = achievable[static_cast<int>(t)];
        }
        for (const std::string& method : Methods(args)) {
          const std::vector<grasp::v1::Grasp>& grasps = answers.Of(task, method);
          Json list = Json::array();
          for (std::size_t r = 0; r < grasps.size(); ++r) {
            absl::StatusOr<sim::TeacherLabel> label = teacher->Label(server::GraspFromProto(grasps[r]), spec, t);
            const auto s = shaken.find(grasps[r].id());
            list.push_back(GraspRecord(grasps[r], static_cast<int>(r) + 1, s == shaken.end() ? nullptr : &s->second,
                                       label.ok() ? &*label : nullptr, &viewpoint, occlusion.get(), prepared.get(), &spec));
          }
          tallies[task][method].Add(list, data->success_threshold, object_index, candidates);
          pooled[method].Add(list, data->success_threshold, object_index, candidates);
          outcome_pool.Add(cloud_index, method, list);
          per_method[method] = list;
        }
        if (answers.task_empty_reason.count(task)) per_method["task_empty_reason"] = answers.task_empty_reason[task];
        per_method["satisfiable_candidates"] = satisfiable;
        if (args.pool_trials > 0) {
          per_method["held_candidates"] = pool_held;
          per_method["achievable_candidates"] = candidates.achievable;
        }
        record["tasks"][task] = per_method;
      }
      if (args.pool_trials > 0) record["pool"] = pool_records;
      clouds.push_back(record);
      if (!args.quiet) {
        err << "eval: cloud " << cloud_index << " (" << object.name << " " << object.object_class << " view "
            << view.view << "): " << applicable.size() << " task(s), " << shaken.size() << " grasps shake-tested\n";
      }
    }
  }
  Json shake = Json::object();
  for (const auto& [task, methods] : tallies) {
    for (const auto& [method, tally] : methods) shake[task][method] = tally.ToJson();
  }
  report["shake"] = shake;
  Json shake_pooled = Json::object();  // over every (cloud, task) pair
  for (const auto& [method, tally] : pooled) shake_pooled[method] = tally.ToJson();
  AddPooledIntervals(pooled, Mix(args.seed, 8, 0), &shake_pooled);
  report["shake_pooled"] = shake_pooled;
  report["outcomes"] = outcome_pool.ToJson();
  report["clouds"] = clouds;
  report["within_cloud"] = WithinCloudConcordance(clouds);

  // Item 4: real clouds, simulated on a reconstruction from the cloud.
  Json real = Json::array();
  for (std::size_t c = 0; c < args.real_clouds.size(); ++c) {
    const std::string& path = args.real_clouds[c];
    const std::uint64_t seed = Mix(args.seed, 6, c);
    std::optional<LoadedCloud> cloud = LoadCloud(path, "", err);
    if (!cloud) return kLocalError;
    grasp::v1::SimObject sim_object;
    if (!SimObjectFromCloudFile(path, /*remove_plane=*/true, args.reconstruction, seed, &sim_object, err)) {
      return kLocalError;
    }
    CloudAnswers answers;
    if (int code2 = Answer(client, cloud->proto, tasks, args, seed, /*world_table=*/false, &answers, err);
        code2 != kOk) {
      return code2;
    }
    std::map<std::uint32_t, grasp::v1::GraspShakeResult> shaken;
    if (int code2 = ShakeAnswers(client, sim_object, answers, args, seed, &shaken, err); code2 != kOk) return code2;
    Json record = {{"cloud", path}, {"reconstruction", args.reconstruction}, {"collision_free", answers.collision_free}};
    for (const std::string& task : tasks) {
      for (const std::string& method : Methods(args)) {
        const std::vector<grasp::v1::Grasp>& grasps = answers.Of(task, method);
        Json list = Json::array();
        for (std::size_t r = 0; r < grasps.size(); ++r) {
          const auto s = shaken.find(grasps[r].id());
          list.push_back(GraspRecord(grasps[r], static_cast<int>(r) + 1, s == shaken.end() ? nullptr : &s->second, nullptr));
        }
        Tally tally;
        tally.Add(list, data->success_threshold, /*object=*/0, PairCandidates{});
        Json summary = tally.ToJson();
        summary["grasps"] = list;
        record["tasks"][task][method] = summary;
      }
    }
    real.push_back(record);
    if (!args.quiet) err << "eval: real cloud " << path << ": " << shaken.size() << " grasps shake-tested\n";
  }
  report["real"] = real;
  report["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  if (absl::Status s = WriteEvalReport(report, args.out_dir); !s.ok()) {
    err << "graspctl eval: " << s.message() << "\n";
    return kLocalError;
  }
  out << EvalSummaryMarkdown(report);
  return kOk;
}

}  // namespace graspd::client
