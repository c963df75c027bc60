// graspctl eval (issue 5) in its small CI configuration: a held-out gen-data set, the shipped
// models served by an in-process graspd, the real graspctl binary; checks the report's
// structure, that its aggregates follow from its per-grasp records, and the refusals.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "grasp/metrics/quality_metrics.h"
#include "server/model_repository.h"
#include "tests/integration/graspctl_runner.h"
#include "tests/integration/test_server.h"

namespace graspd::testing {
namespace {

using ::testing::HasSubstr;
using Json = nlohmann::json;

class EvalTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto repository = server::ModelRepository::Open(
        server::ModelRepositoryOptions::ForFeatureExtractor(std::string(GRASPD_SOURCE_DIR) + "/models/zoo"));
    ASSERT_TRUE(repository.ok()) << repository.status();
    server_ = new TestServer(
        TestServer::Start(TestOptions(), std::shared_ptr<const server::ModelRegistry>(std::move(*repository))));
    // One directory per process: ctest runs the cases of this binary in parallel.
    dir_ = new std::string(::testing::TempDir() + "/graspd_eval_" + std::to_string(getpid()));
    std::filesystem::remove_all(*dir_);
    // Held out: seed 99 draws other object instances than the zoo's training data (seed 2026).
    // 3 trials a grasp: with 2, the grasps the grip rule keeps held so often (21 of 26) that a GP
    // split had no failure among its held-out objects and section 2 was not evaluated. A hammer,
    // not a bottle: with levelled top-down candidates (synthesizer.cc) the bottle's set held 24
    // of 26, below the splits' 10 % minimum class share; with the hammer 18 of 26.
    const CommandResult gen = Graspctl("127.0.0.1:1", "gen-data --out " + *dir_ + "/heldout --seed 99 --classes "
                                       "mug,glass,knife,hammer --objects 1 --views 1 --grasps 8 --trials 3 "
                                       "--candidates 200 --quiet");
    ASSERT_EQ(gen.exit_code, 0) << gen.err;
  }
  static void TearDownTestSuite() {
    delete server_;
    delete dir_;
  }
  static std::string Target() { return server_->server->address(); }
  static std::string Zoo() { return std::string(GRASPD_SOURCE_DIR) + "/models/zoo"; }
  static TestServer* server_;
  static std::string* dir_;
};
TestServer* EvalTest::server_ = nullptr;
std::string* EvalTest::dir_ = nullptr;

TEST_F(EvalTest, SmallConfigurationWritesAConsistentReport) {
  const std::string out = *dir_ + "/report";
  const CommandResult run = Graspctl(
      Target(), "eval --data " + *dir_ + "/heldout --out " + out + " --tasks handover,lift_up --top 2 --trials 2 "
                "--knn-splits 3 --gp-splits 2 --max-clouds 2 --seed 5 --pool-trials 2 --quiet --train-manifest " + Zoo() +
                "/handover/1/DATA_MANIFEST.json --train-manifest " + Zoo() + "/handover/1/GP_DATA_MANIFEST.json" +
                " --real-cloud " + GRASPD_TEST_DATA_DIR + "/table_mug.pcd --models " + Zoo());
  ASSERT_EQ(run.exit_code, 0) << run.err << run.out;
  EXPECT_THAT(run.out, HasSubstr("## Targets (issue 5)"));
  EXPECT_THAT(run.out, HasSubstr("## 2b. The served models on the held-out labelled grasps"));
  EXPECT_THAT(run.out, HasSubstr("| GP AUC (95 % interval) | GP AUC within objects |"));
  for (const char* f : {"report.json", "report.md", "knn.png", "gp_roc.png", "shake_top1.png", "satisfaction_top1.png"}) {
    EXPECT_GT(std::filesystem::file_size(out + "/" + f), 100u) << f;
  }
  const Json r = Json::parse(ReadFile(out + "/report.json"));
  EXPECT_EQ(r["format"], "graspd-eval/1");
  EXPECT_EQ(r["held_out"]["shared_instances"], 0);
  // The instances of both of the zoo's data sets (the GP's set repeats the filters' 21 objects).
  std::set<std::uint64_t> training_seeds;
  for (const char* manifest : {"DATA_MANIFEST.json", "GP_DATA_MANIFEST.json"}) {
    const Json m = Json::parse(ReadFile(Zoo() + "/handover/1/" + manifest));
    for (const Json& o : m["objects"]) {
      training_seeds.insert(o["seed"].get<std::uint64_t>());
    }
  }
  EXPECT_GT(training_seeds.size(), 21u);
  EXPECT_EQ(r["held_out"]["training_objects"], training_seeds.size());
  EXPECT_EQ(r["held_out"]["objects"], 4);
  const std::vector<std::string> methods = r["config"]["methods"];
  EXPECT_EQ(methods, (std::vector<std::string>{"task:kde", "task:combined", "task:combined-rank", "geometric", "random"}));
  // Section 2b: the shipped files on the held-out labelled grasps (every served task; the test
  // server serves models/zoo, so the data hashes match).
  ASSERT_TRUE(r.contains("served"));
  EXPECT_EQ(r["served"].size(), 5u);
  for (const auto& [task, s] : r["served"].items()) {
    ASSERT_FALSE(s.contains("error")) << task << ": " << s["error"];
    EXPECT_EQ(s["version"], "1") << task;
    ASSERT_TRUE(s.contains("gp_auc")) << task;
    EXPECT_LE(s["gp_auc"]["lo"].get<double>(), s["gp_auc"]["mean"].get<double>()) << task;
    EXPECT_LE(s["gp_auc"]["mean"].get<double>(), s["gp_auc"]["hi"].get<double>()) << task;
    EXPECT_GT(s["gp_auc"]["mean"].get<double>(), 0.0) << task;
    EXPECT_LE(s["gp_auc"]["hi"].get<double>(), 1.0) << task;
    ASSERT_TRUE(s.contains("gp_auc_within_object")) << task;  // some held-out object has grasps of both outcomes
    EXPECT_LE(s["gp_auc_within_object"]["lo"].get<double>(), s["gp_auc_within_object"]["mean"].get<double>()) << task;
    EXPECT_LE(s["gp_auc_within_object"]["mean"].get<double>(), s["gp_auc_within_object"]["hi"].get<double>()) << task;
    EXPECT_GE(s["gp_auc_within_object"]["lo"].get<double>(), 0.0) << task;
    EXPECT_LE(s["gp_auc_within_object"]["hi"].get<double>(), 1.0) << task;
    if (s["rows"].get<int>() > 0) {
      EXPECT_LE(s["accepted"].get<int>(), s["rows"].get<int>()) << task;
      EXPECT_GE(s["filter_accuracy"].get<double>(), 0.0) << task;
      EXPECT_LE(s["filter_accuracy"].get<double>(), 1.0) << task;
    }
  }
  // Every task's GP was fitted on the same rows (gen-data's success.csv), so they agree.
  EXPECT_DOUBLE_EQ(r["served"]["handover"]["gp_auc"]["mean"].get<double>(),
                   r["served"]["lift_up"]["gp_auc"]["mean"].get<double>());
  // ... so the Targets table gives that GP one row naming every task, not five equal rows.
  const std::string served_row = "| GP AUC >= 0.90 (the served model file, on the held-out labelled grasps) | ";
  EXPECT_THAT(run.out, HasSubstr(served_row + "cap, handover, lift_up, pouring, tool_use | "));
  EXPECT_EQ(run.out.find(served_row), run.out.rfind(served_row));
  // Likewise the refitted GP of the served variant: every zoo model ships the same inputs.
  const std::size_t shipped_row = run.out.find(", as shipped) | cap, handover, lift_up, pouring, tool_use | ");
  EXPECT_NE(shipped_row, std::string::npos);
  EXPECT_EQ(run.out.find(", as shipped) |"), run.out.rfind(", as shipped) |"));

  // Item 1: LMNN vs Euclidean on object splits, both tasks.
  for (const char* task : {"handover", "lift_up"}) {
    const Json& k = r["knn"][task];
    ASSERT_TRUE(k.contains("lmnn_mean")) << task << ": " << k.dump();
    EXPECT_EQ(k["splits"], 3);
    EXPECT_EQ(k["lmnn_accuracy"].size(), 3u);
    for (const char* key : {"lmnn_mean", "euclidean_mean", "shrunk_mean"}) {
      EXPECT_GE(k[key].get<double>(), 0.0);
      EXPECT_LE(k[key].get<double>(), 1.0);
    }
    // The shrunk arm uses the served model's lambda (trainer step 5a).
    EXPECT_EQ(k["shipped_lmnn_shrinkage"], r["models"][task]["lmnn_shrinkage"]);
    EXPECT_EQ(k["shrunk_accuracy"].size(), 3u);
  }
  // Item 2: the default GP variants (t-test x 1..3 PCs, all M metrics x 1..M PCs) first, then
  // each served model's variant (trainer step 5b) that is not among them.
  ASSERT_TRUE(r["gp"].contains("variants")) << r["gp"].dump();
  const int M = static_cast<int>(grasp::QualityMetricNames().size());
  std::set<std::pair<int, int>> extra;
  for (const auto& [task, m] : r["models"].items()) {
    const int sel = m["gp_num_selected"], comp = m["gp_num_components"];
    if (!(sel == 3 && comp <= 3) && sel != M) extra.insert({sel, comp});
  }
  EXPECT_EQ(r["gp"]["variants"].size(), static_cast<std::size_t>(3 + M) + extra.size());
  for (const Json& v : r["gp"]["variants"]) {
    EXPECT_GE(v["auc_mean"].get<double>(), 0.0);
    EXPECT_LE(v["auc_mean"].get<double>(), 1.0);
    EXPECT_EQ(v["auc"].size(), 2u);
  }

  // Item 3: every aggregate follows from the per-grasp records of the clouds.
  ASSERT_EQ(r["clouds"].size(), 2u);
  std::map<std::string, std::map<std::string, std::pair<double, int>>> top1;  // task -> method -> (sum, clouds)
  std::map<std::string, std::pair<double, int>> pooled_answered;                 // method -> (sum, answered pairs)
  std::map<std::string, int> pooled_pairs;                                       // method -> pairs
  std::map<std::string, std::map<std::pair<std::string, int>, Json>> distinct;   // method -> (cloud, id) -> outcomes
  // method -> (satisfiable pairs, their satisfied top-1s, empty satisfiable, empty unsatisfiable)
  std::map<std::string, std::array<int, 4>> satisfiable;
  // --pool-trials: method -> (pairs with a held candidate, their held top 1s, achievable pairs,
  // their held-and-satisfied top 1s).
  std::map<std::string, std::array<int, 4>> ceiling;
  const double threshold = r["config"]["success_threshold"];
  EXPECT_EQ(r["config"]["pool_trials"], 2);
  for (const Json& cloud : r["clouds"]) {
    for (const auto& [task, per_method] : cloud["tasks"].items()) {
      // Every collision-free candidate was shake-tested: the held ones, and those of them the
      // teacher judges positive. The answers' grasps keep their own rates, so a held (and
      // satisfied) top 1 is one of them.
      ASSERT_TRUE(per_method["held_candidates"].is_number_integer()) << per_method.dump();
      ASSERT_TRUE(per_method["achievable_candidates"].is_number_integer()) << per_method.dump();
      const int held = per_method["held_candidates"], achievable = per_method["achievable_candidates"];
      EXPECT_LE(held, cloud["collision_free"].get<int>());
      EXPECT_GE(achievable, 0);
      EXPECT_LE(achievable, held);
      EXPECT_LE(achievable, per_method["satisfiable_candidates"].get<int>());
      // ... and they are the cloud's pool records that hold (and name the task).
      ASSERT_TRUE(cloud["pool"].is_array());
      EXPECT_EQ(cloud["pool"].size(), cloud["collision_free"].get<std::size_t>());
      int held_records = 0, achievable_records = 0;
      for (const Json& g : cloud["pool"]) {
        const bool holds = g["success_rate"].get<double>() >= threshold;
        held_records += holds;
        const std::vector<std::string> tasks = g["satisfied_tasks"];
        achievable_records += holds && std::find(tasks.begin(), tasks.end(), task) != tasks.end();
      }
      EXPECT_EQ(held, held_records) << task;
      EXPECT_EQ(achievable, achievable_records) << task;
      for (const std::string& m : methods) {
        const Json& answer = per_method[m];
        const bool top1_held = !answer.empty() && answer[0]["success_rate"].get<double>() >= threshold;
        const bool top1_both = top1_held && answer[0]["satisfied"].get<bool>();
        if (top1_held) EXPECT_GE(held, 1) << task << " " << m;
        if (top1_both) EXPECT_GE(achievable, 1) << task << " " << m;
        std::array<int, 4>& c = ceiling[m];
        if (held > 0) {
          ++c[0];
          c[1] += top1_held;
        }
        if (achievable > 0) {
          ++c[2];
          c[3] += top1_both;
        }
      }
      // The teacher-positive collision-free candidates: a satisfied answer is one of them.
      ASSERT_TRUE(per_method["satisfiable_candidates"].is_number_integer()) << per_method.dump();
      const int positives = per_method["satisfiable_candidates"];
      EXPECT_GE(positives, 0);
      EXPECT_LE(positives, cloud["collision_free"].get<int>());
      for (const std::string& m : methods) {
        const Json& answer = per_method[m];
        std::array<int, 4>& s = satisfiable[m];
        const bool top1_satisfied = !answer.empty() && answer[0]["satisfied"].get<bool>();
        if (top1_satisfied) EXPECT_GE(positives, 1) << task << " " << m;
        if (positives > 0) {
          ++s[0];
          s[1] += top1_satisfied;
          s[2] += answer.empty();
        } else {
          s[3] += answer.empty();
        }
      }
      for (const std::string& m : methods) {
        const Json& grasps = per_method[m];
        EXPECT_LE(grasps.size(), 2u);
        auto& [sum, clouds] = top1[task][m];
        ++clouds;
        if (!grasps.empty()) sum += grasps[0]["success_rate"].get<double>();
        ++pooled_pairs[m];
        if (!grasps.empty()) {
          pooled_answered[m].first += grasps[0]["success_rate"].get<double>();
          ++pooled_answered[m].second;
        }
        for (const Json& g : grasps) {
          EXPECT_GE(g["success_rate"].get<double>(), 0.0);
          EXPECT_LE(g["success_rate"].get<double>(), 1.0);
          EXPECT_TRUE(g["satisfied"].is_boolean()) << g.dump();
          int trials = 0;
          for (const auto& [outcome, count] : g["outcomes"].items()) trials += count.get<int>();
          EXPECT_EQ(trials, 2);
          EXPECT_GE(g["approach_dot_view"].get<double>(), -1.0 - 1e-9);
          EXPECT_LE(g["closing_dot_view"].get<double>(), 1.0 + 1e-9);
          EXPECT_GE(g["occluded_fraction"].get<double>(), 0.0);
          EXPECT_LE(g["occluded_fraction"].get<double>(), 1.0);
          EXPECT_GE(g["approach_clearance_m"].get<double>(), 0.0);
          EXPECT_LE(g["approach_clearance_m"].get<double>(), 0.02);
          // Distinct grasps per method over the clouds (r["outcomes"] counts each once).
          distinct[m][{cloud["cloud"].get<std::string>(), g["id"].get<int>()}] = g["outcomes"];
        }
      }
    }
  }
  ASSERT_FALSE(top1.empty());
  for (const auto& [task, per_method] : top1) {
    for (const auto& [m, acc] : per_method) {
      const Json& t = r["shake"][task][m];
      EXPECT_EQ(t["clouds"], acc.second) << task << " " << m;
      EXPECT_NEAR(t["top1_success"].get<double>(), acc.first / acc.second, 1e-12) << task << " " << m;
      int top1_trials = 0;
      for (const auto& [outcome, count] : t["top1_outcomes"].items()) top1_trials += count.get<int>();
      EXPECT_LE(top1_trials, 2 * acc.second) << task << " " << m;  // 2 trials per answered cloud
    }
  }
  // Pooled over every (cloud, task) pair, with and without the empty answers.
  for (const auto& [m, pairs] : pooled_pairs) {
    const Json& p = r["shake_pooled"][m];
    const auto [sum, answered] = pooled_answered[m];
    EXPECT_EQ(p["clouds"], pairs) << m;
    EXPECT_EQ(p["answered"], answered) << m;
    EXPECT_NEAR(p["top1_success"].get<double>(), sum / pairs, 1e-12) << m;
    EXPECT_NEAR(p["top1_success_answered"].get<double>(), answered > 0 ? sum / answered : 0.0, 1e-12) << m;
  }
  EXPECT_THAT(run.out, HasSubstr("| method | pairs | answered | top-1 success | top-1 success over answered |"));
  ASSERT_FALSE(satisfiable.empty());
  EXPECT_GT(satisfiable.begin()->second[0], 0);  // some candidate satisfies some task
  for (const auto& [m, s] : satisfiable) {
    const Json& p = r["shake_pooled"][m];
    EXPECT_EQ(p["satisfiable"], s[0]) << m;
    EXPECT_NEAR(p["top1_satisfied_satisfiable"].get<double>(), s[0] > 0 ? s[1] / double(s[0]) : 0.0, 1e-12) << m;
    EXPECT_EQ(p["empty_satisfiable"], s[2]) << m;
    EXPECT_EQ(p["empty_unsatisfiable"], s[3]) << m;
  }
  EXPECT_THAT(run.out, HasSubstr("| task | method | pairs | satisfiable | top-1 satisfied over satisfiable |"));
  for (const auto& [m, c] : ceiling) {
    const Json& p = r["shake_pooled"][m];
    EXPECT_EQ(p["held_possible"], c[0]) << m;
    EXPECT_NEAR(p["top1_held_held_possible"].get<double>(), c[0] > 0 ? c[1] / double(c[0]) : 0.0, 1e-12) << m;
    EXPECT_EQ(p["achievable"], c[2]) << m;
    EXPECT_NEAR(p["ceiling_success_and_satisfied"].get<double>(), c[2] / p["clouds"].get<double>(), 1e-12) << m;
    EXPECT_NEAR(p["top1_both_achievable"].get<double>(), c[2] > 0 ? c[3] / double(c[2]) : 0.0, 1e-12) << m;
    // No order beats the ceiling.
    EXPECT_LE(p["top1_success_and_satisfied"].get<double>(), p["ceiling_success_and_satisfied"].get<double>() + 1e-12)
        << m;
  }
  EXPECT_GT(ceiling.begin()->second[0], 0);  // some candidate holds
  EXPECT_THAT(run.out, HasSubstr("| task | method | pairs | with a held candidate | top-1 held over those |"));
  // Within-cloud concordance (the counting is checked in eval_concordance_test.cc): an entry per
  // score only where some (cloud, task) pair's answers held at different rates; counts add up.
  ASSERT_TRUE(r["within_cloud"].is_object()) << r["within_cloud"].dump();
  for (const auto& [score, c] : r["within_cloud"].items()) {
    EXPECT_EQ(c["pairs"], c["concordant"].get<int>() + c["discordant"].get<int>() + c["ties"].get<int>()) << score;
    EXPECT_GE(c["concordance"].get<double>(), 0.0) << score;
    EXPECT_LE(c["concordance"].get<double>(), 1.0) << score;
    EXPECT_GE(c["groups"].get<int>(), 1) << score;
  }
  if (!r["within_cloud"].empty()) EXPECT_THAT(run.out, HasSubstr("| score | (cloud, task) pairs | grasp pairs |"));
  // Bootstrap intervals (models/eval/bootstrap.h): around the pooled rate, inside [0, 1]; each
  // paired difference's mean is the difference of the two methods' pooled rates.
  for (const auto& [m, pairs] : pooled_pairs) {
    const Json& p = r["shake_pooled"][m];
    ASSERT_TRUE(p.contains("ci95")) << m;
    for (const char* key : {"top1_success", "top1_satisfied", "top1_success_and_satisfied"}) {
      const Json& ci = p["ci95"][key];
      ASSERT_TRUE(ci.is_object()) << m << " " << key;
      EXPECT_LE(0.0, ci["lo"].get<double>()) << m << " " << key;
      EXPECT_LE(ci["lo"].get<double>(), ci["mean"].get<double>()) << m << " " << key;
      EXPECT_LE(ci["mean"].get<double>(), ci["hi"].get<double>()) << m << " " << key;
      EXPECT_LE(ci["hi"].get<double>(), 1.0) << m << " " << key;
      if (p.contains(key)) EXPECT_NEAR(ci["mean"].get<double>(), p[key].get<double>(), 1e-12) << m << " " << key;
    }
    if (m == "random" || m == "geometric") {
      EXPECT_FALSE(p.contains("minus_random")) << m;
      continue;
    }
    for (const char* baseline : {"random", "geometric"}) {
      const Json& d = p["minus_" + std::string(baseline)]["top1_success"];
      ASSERT_TRUE(d.is_object()) << m << " - " << baseline;
      EXPECT_NEAR(d["mean"].get<double>(),
                  p["top1_success"].get<double>() - r["shake_pooled"][baseline]["top1_success"].get<double>(), 1e-12);
      EXPECT_LE(d["lo"].get<double>(), d["mean"].get<double>());
      EXPECT_LE(d["mean"].get<double>(), d["hi"].get<double>());
    }
  }
  EXPECT_THAT(run.out, HasSubstr("Paired differences in percentage points"));
  EXPECT_THAT(run.out, HasSubstr("| task-aware (combined) | random | "));
  // The outcome breakdown: trial counts per method over the distinct grasps, as the records say.
  for (const auto& [m, grasps] : distinct) {
    std::map<std::string, int> expected;
    for (const auto& [key, outcomes] : grasps) {
      for (const auto& [outcome, count] : outcomes.items()) expected[outcome] += count.get<int>();
    }
    const Json& pooled = r["outcomes"]["topk"][m];
    EXPECT_EQ(pooled["grasps"], grasps.size()) << m;
    const auto trials = pooled["trials"].get<std::map<std::string, int>>();
    EXPECT_EQ(trials, expected) << m;
  }
  EXPECT_THAT(run.out, HasSubstr("### 3b. Shake-trial outcomes"));
  EXPECT_THAT(run.out, HasSubstr("collided_on_approach"));
  // Item 4: the real mug, simulated on its reconstruction, no teacher.
  ASSERT_EQ(r["real"].size(), 1u);
  EXPECT_EQ(r["real"][0]["reconstruction"], "hull");
  const Json& real_geometric = r["real"][0]["tasks"]["handover"]["geometric"];
  EXPECT_EQ(real_geometric["grasps"].size(), 2u);
  EXPECT_FALSE(real_geometric.contains("top1_satisfied"));
}

// "combined+validated": the server shake-tests the answer's top grasps on the cloud's
// reconstruction (ScoreGraspsRequest.validation) and reorders them. Same seed and candidates as
// "combined", so it returns the same grasps, in its own order; the report pairs the two.
TEST_F(EvalTest, AValidatedOrderReordersTheSameGraspsAndIsPairedWithItsBase) {
  const std::string out = *dir_ + "/validated";
  const CommandResult run = Graspctl(
      Target(), "eval --data " + *dir_ + "/heldout --out " + out + " --tasks handover,lift_up --top 2 --trials 2 "
                "--orders combined,combined+validated --validate-trials 2 --knn-splits 0 --gp-splits 0 "
                "--max-clouds 2 --seed 5 --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.err << run.out;
  const Json r = Json::parse(ReadFile(out + "/report.json"));
  const std::vector<std::string> methods = r["config"]["methods"];
  EXPECT_EQ(methods, (std::vector<std::string>{"task:combined", "task:combined+validated", "geometric", "random"}));
  int answered = 0;
  for (const Json& cloud : r["clouds"]) {
    for (const auto& [task, per_method] : cloud["tasks"].items()) {
      std::map<int, double> base, validated;
      for (const Json& g : per_method["task:combined"]) base[g["id"].get<int>()] = g["success_rate"].get<double>();
      double previous = 1.0;
      for (const Json& g : per_method["task:combined+validated"]) {
        validated[g["id"].get<int>()] = g["success_rate"].get<double>();
        // The server's rate on the reconstruction, most first (the validated order).
        ASSERT_TRUE(g.contains("validated_success_rate")) << g.dump();
        const double rate = g["validated_success_rate"].get<double>();
        EXPECT_LE(rate, previous) << cloud["cloud"] << " " << task;
        EXPECT_GE(rate, 0.0);
        previous = rate;
      }
      for (const Json& g : per_method["task:combined"]) EXPECT_FALSE(g.contains("validated_success_rate"));
      EXPECT_EQ(validated, base) << cloud["cloud"] << " " << task;
      answered += !base.empty();
    }
  }
  EXPECT_GT(answered, 0);
  const Json& p = r["shake_pooled"]["task:combined+validated"];
  const Json& d = p["minus_task:combined"]["top1_success"];
  ASSERT_TRUE(d.is_object()) << p.dump();
  EXPECT_NEAR(d["mean"].get<double>(),
              p["top1_success"].get<double>() - r["shake_pooled"]["task:combined"]["top1_success"].get<double>(), 1e-12);
  EXPECT_THAT(run.out, HasSubstr("| task-aware (combined+validated) | task-aware (combined) | "));

  // eval-diff pairs the two methods of one report the same way.
  const CommandResult diff = Graspctl(Target(), "eval-diff --a " + out + " --b " + out +
                                                    " --method task:combined --method-b task:combined+validated --json");
  ASSERT_EQ(diff.exit_code, 0) << diff.err;
  const Json dj = Json::parse(diff.out);
  EXPECT_NEAR(dj["pooled"]["top1_success"]["b_minus_a"]["mean"].get<double>(), d["mean"].get<double>(), 1e-12);
  EXPECT_EQ(dj["method_b"], "task:combined+validated");
}

TEST_F(EvalTest, RefusesSharedInstancesAndBadOptions) {
  // The set's own manifest as "training data": every instance is shared.
  const CommandResult shared = Graspctl(Target(), "eval --data " + *dir_ + "/heldout --out " + *dir_ +
                                                      "/r2 --train-manifest " + *dir_ + "/heldout/manifest.json");
  EXPECT_EQ(shared.exit_code, 2);
  EXPECT_THAT(shared.err, HasSubstr("4 object instance(s)"));
  EXPECT_THAT(shared.err, HasSubstr("are in the training data"));
  // Every manifest counts: a clean one first does not hide the shared one after it.
  const std::string zoo_manifest = Zoo() + "/handover/1/DATA_MANIFEST.json";
  const CommandResult second = Graspctl(Target(), "eval --data " + *dir_ + "/heldout --out " + *dir_ +
                                                      "/r2 --train-manifest " + zoo_manifest + " --train-manifest " +
                                                      *dir_ + "/heldout/manifest.json");
  EXPECT_EQ(second.exit_code, 2);
  EXPECT_THAT(second.err, HasSubstr("4 object instance(s)"));
  const CommandResult order = Graspctl(Target(), "eval --data " + *dir_ + "/heldout --out " + *dir_ +
                                                     "/r3 --orders kde,best");
  EXPECT_EQ(order.exit_code, 2);
  EXPECT_THAT(order.err, HasSubstr("--orders 'best'"));
  const CommandResult validated_order = Graspctl(Target(), "eval --data " + *dir_ + "/heldout --out " + *dir_ +
                                                               "/r5 --orders combined+checked");
  EXPECT_EQ(validated_order.exit_code, 2);
  EXPECT_THAT(validated_order.err, HasSubstr("--orders 'combined+checked'"));
  const CommandResult task = Graspctl(Target(), "eval --data " + *dir_ + "/heldout --out " + *dir_ +
                                                    "/r4 --tasks juggling --knn-splits 0 --gp-splits 0");
  EXPECT_EQ(task.exit_code, 2);
  EXPECT_THAT(task.err, HasSubstr("task 'juggling' is not served"));
  EXPECT_FALSE(std::filesystem::exists(*dir_ + "/r2/report.json"));
}

}  // namespace
}  // namespace graspd::testing
