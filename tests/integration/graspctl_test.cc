// graspctl as a child process against an in-process server: health, tasks --json, score
// --json (parsed back with JsonStringToMessage), the table, evaluate, and error exit codes.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <google/protobuf/util/json_util.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "grasp/v1/gripper_sim.pb.h"
#include "server/model_repository.h"
#include "server/task_model_file.h"
#include "tests/integration/graspctl_runner.h"
#include "tests/integration/test_server.h"

namespace graspd::testing {
namespace {

using ::testing::HasSubstr;

class GraspctlTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { server_ = new TestServer(TestServer::Start()); }
  static void TearDownTestSuite() { delete server_; }
  static std::string Target() { return server_->server->address(); }
  static TestServer* server_;
};
TestServer* GraspctlTest::server_ = nullptr;

TEST_F(GraspctlTest, HealthIsServing) {
  const CommandResult run = Graspctl(Target(), "health");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.out, "SERVING\n");
  const CommandResult service = Graspctl(Target(), "health --service grasp.v1.GraspPlanner");
  EXPECT_EQ(service.exit_code, 0) << service.err;
}

TEST_F(GraspctlTest, TasksJsonParsesBack) {
  const CommandResult run = Graspctl(Target(), "tasks --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  grasp::v1::ListTasksResponse response;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(run.out, &response).ok()) << run.out;
  EXPECT_EQ(response.tasks_size(), 0);
  const CommandResult table = Graspctl(Target(), "tasks");
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_THAT(table.out, HasSubstr("no task models loaded"));
  const CommandResult names = Graspctl(Target(), "tasks --names");
  EXPECT_EQ(names.exit_code, 0);
  EXPECT_EQ(names.out, "");
}

TEST_F(GraspctlTest, ScoreJsonParsesBackAndFeedsEvaluate) {
  const CommandResult run = Graspctl(Target(), "score --cloud " + DataPath("krylon.pcd") + " --top 5 --candidates 200 --seed 3 --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  grasp::v1::ScoreGraspsResponse response;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(run.out, &response).ok()) << run.out;
  ASSERT_GT(response.grasps_size(), 0);
  EXPECT_LE(response.grasps_size(), 5);
  EXPECT_EQ(response.frame_id(), "cloud");
  EXPECT_EQ(response.seed(), 3u);
  EXPECT_EQ(response.gripper().name(), "parallel_jaw_85");
  EXPECT_EQ(response.absent_scores_size(), 5);
  // Absent scores stay absent in JSON (not printed as 0).
  EXPECT_THAT(run.out, HasSubstr("geometricScore"));
  EXPECT_THAT(run.out, ::testing::Not(HasSubstr("pSuccess\"")));

  // Same call through the stub gives the same grasps (the CLI adds nothing of its own).
  const std::string grasps_path = ::testing::TempDir() + "/graspctl-grasps.json";
  {
    std::ofstream out(grasps_path);
    out << run.out;
  }
  const CommandResult eval = Graspctl(Target(), "evaluate --cloud " + DataPath("krylon.pcd") + " --grasps " + grasps_path + " --json");
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  grasp::v1::EvaluateGraspsResponse evaluated;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(eval.out, &evaluated).ok()) << eval.out;
  ASSERT_EQ(evaluated.results_size(), response.grasps_size());
  for (int i = 0; i < evaluated.results_size(); ++i) {
    EXPECT_EQ(evaluated.results(i).grasp().id(), response.grasps(i).id());
    EXPECT_EQ(evaluated.results(i).collision(), grasp::v1::COLLISION_FREE);
  }
  const CommandResult eval_table = Graspctl(Target(), "evaluate --cloud " + DataPath("krylon.pcd") + " --grasps " + grasps_path);
  EXPECT_EQ(eval_table.exit_code, 0) << eval_table.err;
  EXPECT_THAT(eval_table.out, HasSubstr("COLLISION_FREE"));
  std::remove(grasps_path.c_str());
}

TEST_F(GraspctlTest, ScoreTableShowsGraspsAndAbsentScores) {
  const CommandResult run = Graspctl(Target(), "score --cloud " + DataPath("krylon.pcd") + " --top 3 --voxel 0.004 --seed 1");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("gripper: parallel_jaw_85"));
  EXPECT_THAT(run.out, HasSubstr("absent scores: knn_vote, kde_log_likelihood, p_success, p_success_variance"));
  EXPECT_THAT(run.out, HasSubstr("voxel 0.0040 m"));
  EXPECT_THAT(run.out, HasSubstr("rank"));
  // The safe-approach measures of each grasp: occluded share and room to the opened hand in mm,
  // the values of the JSON answer to the same request.
  EXPECT_THAT(run.out, HasSubstr("occl room_mm"));
  const CommandResult json = Graspctl(Target(), "score --cloud " + DataPath("krylon.pcd") + " --top 3 --voxel 0.004 --seed 1 --json");
  ASSERT_EQ(json.exit_code, 0) << json.err;
  grasp::v1::ScoreGraspsResponse response;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json.out, &response).ok()) << json.out;
  ASSERT_GT(response.grasps_size(), 0);
  const grasp::v1::GraspScores& s = response.grasps(0).scores();
  EXPECT_THAT(run.out, HasSubstr(absl::StrFormat("%6.3f %7.1f", s.occluded_fraction(), 1e3 * s.approach_clearance_m())));
}

TEST_F(GraspctlTest, ErrorsExitNonZeroWithTheStatus) {
  const CommandResult task = Graspctl(Target(), "score --task pouring --cloud " + DataPath("krylon.pcd"));
  EXPECT_EQ(task.exit_code, 1);
  EXPECT_THAT(task.err, HasSubstr("NOT_FOUND"));
  EXPECT_THAT(task.err, HasSubstr("task 'pouring' is not loaded"));

  const CommandResult caps = Graspctl(Target(), "score --candidates 999999 --cloud " + DataPath("krylon.pcd"));
  EXPECT_EQ(caps.exit_code, 1);
  EXPECT_THAT(caps.err, HasSubstr("RESOURCE_EXHAUSTED"));

  const std::string bad = ::testing::TempDir() + "/graspctl-bad.xyz";
  {
    std::ofstream out(bad);
    out << "not a point\n";
  }
  const CommandResult file = Graspctl(Target(), "score --cloud " + bad);
  EXPECT_EQ(file.exit_code, 2);
  EXPECT_THAT(file.err, HasSubstr(bad));
  std::remove(bad.c_str());

  const CommandResult usage = Graspctl(Target(), "score");
  EXPECT_NE(usage.exit_code, 0);
}

TEST(GraspctlNoServerTest, UnreachableServerIsUnavailable) {
  // A port from a server that has just stopped: nothing listens there.
  std::string address;
  {
    TestServer t = TestServer::Start();
    ASSERT_NE(t.server, nullptr);
    address = t.server->address();
  }
  const CommandResult run = Graspctl(address, "--timeout-ms 2000 health");
  EXPECT_NE(run.exit_code, 0);
  EXPECT_TRUE(run.err.find("UNAVAILABLE") != std::string::npos ||
              run.err.find("DEADLINE_EXCEEDED") != std::string::npos)
      << run.err;
}

TEST(GraspctlDrainingTest, HealthNotServingExitsThree) {
  TestServer t = TestServer::Start();
  ASSERT_NE(t.server, nullptr);
  t.server->EnterDraining();
  const CommandResult run = Graspctl(t.server->address(), "health");
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_EQ(run.out, "NOT_SERVING\n");
}

TEST_F(GraspctlTest, ScoreValidateShakeTestsTheBestGraspsAndSaysSo) {
  const CommandResult run = Graspctl(Target(), "score --cloud " + DataPath("table_mug.pcd") +
                                                   " --remove-plane --top 2 --seed 2 --validate 3 --validate-trials 2");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("validated: the best 3 grasps, 2 shake trials each on the cloud's convex_pieces"));
  EXPECT_THAT(run.out, HasSubstr(" held\n"));  // the column of validated_success_rate
  const CommandResult hull = Graspctl(Target(), "score --cloud " + DataPath("table_mug.pcd") +
                                                    " --remove-plane --top 1 --seed 2 --validate 1 --validate-model hull --json");
  ASSERT_EQ(hull.exit_code, 0) << hull.err;
  grasp::v1::ScoreGraspsResponse response;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(hull.out, &response).ok()) << hull.out;
  EXPECT_EQ(response.validation().cloud_model(), grasp::v1::CONVEX_HULL);
  EXPECT_EQ(response.validation().trials_per_grasp(), 10);  // the server's default
  ASSERT_EQ(response.grasps_size(), 1);
  EXPECT_TRUE(response.grasps(0).scores().has_validated_success_rate());
}

TEST_F(GraspctlTest, SimFromScoreSimulatesTheTopGraspsOnTheCloud) {
  const CommandResult run = Graspctl(
      Target(), "sim --cloud " + DataPath("krylon.pcd") + " --from-score --top 2 --candidates 200 --trials 2 --seed 4 --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  grasp::v1::ShakeTestResponse response;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(run.out, &response).ok()) << run.out;
  ASSERT_EQ(response.results_size(), 2);
  for (const auto& r : response.results()) {
    EXPECT_EQ(r.trials_size(), 2);
    EXPECT_DOUBLE_EQ(r.success_rate(), r.num_held() / 2.0);
  }
  EXPECT_GT(response.object_mass_kg(), 0.0);
  // The same call again gives the same trials (seeded end to end: synthesis and simulation).
  const CommandResult again = Graspctl(
      Target(), "sim --cloud " + DataPath("krylon.pcd") + " --from-score --top 2 --candidates 200 --trials 2 --seed 4 --json");
  grasp::v1::ShakeTestResponse second;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(again.out, &second).ok());
  response.clear_total_ms();
  second.clear_total_ms();
  EXPECT_EQ(response.SerializeAsString(), second.SerializeAsString());
}

TEST_F(GraspctlTest, SimOnAMeshFilePrintsATable) {
  // A 4 x 4 x 10 cm box as an OBJ file, grasped across x at its centre, approaching along +y.
  const std::string path = ::testing::TempDir() + "/box.obj";
  {
    std::ofstream obj(path);
    for (int i = 0; i < 8; ++i) {
      obj << "v " << ((i & 1) ? 0.02 : -0.02) << " " << ((i & 2) ? 0.02 : -0.02) << " " << ((i & 4) ? 0.05 : -0.05)
          << "\n";
    }
    // Outward-oriented faces (1-based vertex indices).
    obj << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
  }
  // R_CG columns (x, -z, y) as a quaternion: rotation of -90 degrees about x.
  const CommandResult run =
      Graspctl(Target(), "sim --mesh " + path + " --grasp 0,-0.005,0,-0.70710678,0,0,0.70710678,0.06 --trials 3 --seed 2");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("success"));
  EXPECT_THAT(run.out, HasSubstr("held"));
  EXPECT_THAT(run.out, HasSubstr("3/3"));  // a centred grasp on a box holds
  // The point-patch contact model (ShakeProtocol.contact_model; the default is the pad model)
  // holds it too; an unknown name is a local usage error.
  const CommandResult pad = Graspctl(
      Target(), "sim --mesh " + path + " --grasp 0,-0.005,0,-0.70710678,0,0,0.70710678,0.06 --trials 3 --seed 2 --contact-model point");
  ASSERT_EQ(pad.exit_code, 0) << pad.err;
  EXPECT_THAT(pad.out, HasSubstr("3/3"));
  EXPECT_NE(Graspctl(Target(), "sim --mesh " + path + " --grasp 0,0,0,0,0,0,1,0.06 --contact-model soft").exit_code, 0);
  const CommandResult bad = Graspctl(Target(), "sim --mesh " + path + " --grasp 0,0,0,0,0,0,1,wide");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("width = 'wide' is not a number"));
  const CommandResult too_wide = Graspctl(Target(), "sim --mesh " + path + " --grasp 0,0,0,0,0,0,1,0.3");
  EXPECT_EQ(too_wide.exit_code, 1);
  EXPECT_THAT(too_wide.err, HasSubstr("INVALID_ARGUMENT"));
}

// The issue-3/4 workflow with the shipped tools: gen-data -> train -> predict -> graspd serves
// the model -> ScoreGrasps with the task returns every score.
TEST(GraspctlTrainTest, GenDataTrainPredictAndServe) {
  const std::string dir = ::testing::TempDir() + "/graspd_e2e";
  std::filesystem::remove_all(dir);
  const std::string none = "127.0.0.1:1";  // local commands ignore --target
  const CommandResult gen = Graspctl(none, "gen-data --out " + dir + "/ds --seed 2 --classes mug,bottle --objects 1 "
                                           "--views 1 --grasps 16 --trials 2 --candidates 300 --quiet");
  ASSERT_EQ(gen.exit_code, 0) << gen.err;
  // gen-data's tables carry object_index (the group column, never a feature).
  {
    std::ifstream csv(dir + "/ds/train/handover.csv");
    std::string header;
    std::getline(csv, header);
    EXPECT_THAT(header, ::testing::EndsWith(",label,success,object_index"));
  }
  const CommandResult train = Graspctl(none, "train --csv " + dir + "/ds/train/handover.csv --label label --task "
                                             "handover --out " + dir + "/zoo --splits 3 --group object_index --quiet");
  ASSERT_EQ(train.exit_code, 0) << train.err << train.out;
  EXPECT_THAT(train.out, HasSubstr("5-NN accuracy over 3 random 70/30 splits"));
  EXPECT_THAT(train.out, HasSubstr("grouped CV (2 folds by object_index)"));
  {
    std::ifstream card(dir + "/zoo/handover/1/MODEL_CARD.md");
    const std::string text((std::istreambuf_iterator<char>(card)), std::istreambuf_iterator<char>());
    EXPECT_THAT(text, HasSubstr("## Object-grouped model selection"));
    EXPECT_THAT(text, HasSubstr("group_column=object_index"));
    std::ifstream report(dir + "/zoo/handover/1/report.json");
    const std::string json((std::istreambuf_iterator<char>(report)), std::istreambuf_iterator<char>());
    EXPECT_THAT(json, HasSubstr("\"grouped_selection\""));
    EXPECT_THAT(json, ::testing::Not(HasSubstr("\"object_index\"")));  // not among the feature weights
  }
  for (const char* f : {"model.pb", "report.json", "MODEL_CARD.md", "weights.png", "confusion.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/zoo/handover/1/" + f)) << f;
  }

  // --gp-csv: the GP's rows from another table (gen-data's success.csv: every labelled grasp,
  // with object_index).
  {
    std::ifstream success(dir + "/ds/train/success.csv");
    std::string header, row;
    std::getline(success, header);
    EXPECT_THAT(header, ::testing::EndsWith(",success,object_index"));
    std::vector<std::string> rows;
    while (std::getline(success, row)) rows.push_back(row);
    ASSERT_GE(rows.size(), 8u);
    // Every second row (half of them, both objects and both success classes), so the count
    // shows which table was used.
    std::vector<std::string> picked;
    for (std::size_t i = 0; i < rows.size(); i += 2) picked.push_back(rows[i]);
    const std::size_t half = picked.size();
    std::ofstream gp(dir + "/gp.csv");
    gp << header << "\n";
    for (const std::string& r : picked) gp << r << "\n";
    gp.close();
    const std::string base = "train --csv " + dir + "/ds/train/handover.csv --label label --task handover --splits 2 --quiet ";
    const CommandResult t = Graspctl(none, base + "--out " + dir + "/zoo_gp --group object_index --gp-csv " + dir + "/gp.csv");
    ASSERT_EQ(t.exit_code, 0) << t.err << t.out;
    EXPECT_THAT(t.out, HasSubstr(absl::StrCat(", GP on ", half, " rows")));
    std::ifstream card(dir + "/zoo_gp/handover/1/MODEL_CARD.md");
    const std::string text((std::istreambuf_iterator<char>(card)), std::istreambuf_iterator<char>());
    EXPECT_THAT(text, HasSubstr("gp_csv=gp.csv"));
    EXPECT_THAT(text, ::testing::Not(HasSubstr("kde_input_floor")));  // off by default: the model keeps its bytes
    // --kde-input-floor reaches the KDE (models/metric/kde_ranker.h) and the card.
    const CommandResult floored = Graspctl(none, base + "--out " + dir + "/zoo_floor --kde-input-floor 0.25");
    ASSERT_EQ(floored.exit_code, 0) << floored.err << floored.out;
    std::ifstream floor_card(dir + "/zoo_floor/handover/1/MODEL_CARD.md");
    const std::string floor_text((std::istreambuf_iterator<char>(floor_card)), std::istreambuf_iterator<char>());
    EXPECT_THAT(floor_text, HasSubstr("kde_input_floor=0.25"));
    EXPECT_THAT(text, HasSubstr("- LMNN final fit: "));
    // --lmnn-max-iterations reaches every descent; the card records the budget and the outcome.
    const CommandResult budget = Graspctl(none, base + "--out " + dir + "/zoo_budget --lmnn-max-iterations 2");
    ASSERT_EQ(budget.exit_code, 0) << budget.err << budget.out;
    std::ifstream budget_card(dir + "/zoo_budget/handover/1/MODEL_CARD.md");
    const std::string budget_text((std::istreambuf_iterator<char>(budget_card)), std::istreambuf_iterator<char>());
    EXPECT_THAT(budget_text, HasSubstr("lmnn_max_iterations=2"));
    EXPECT_THAT(budget_text, HasSubstr("- LMNN final fit: 2 steps, not converged (step budget spent)"));
    // A success label that is not 0/1 names the file, its line and the value; no model is written.
    std::ofstream bad(dir + "/gp_bad.csv");
    bad << header << "\n" << rows[0] << "\n";
    std::string broken = rows[1];
    const std::size_t last = broken.rfind(',');
    const std::size_t before = broken.rfind(',', last - 1);
    broken = broken.substr(0, before) + ",2" + broken.substr(last);
    bad << broken << "\n";
    bad.close();
    const CommandResult b = Graspctl(none, base + "--out " + dir + "/zoo_bad --gp-csv " + dir + "/gp_bad.csv");
    EXPECT_EQ(b.exit_code, 2) << b.out;
    EXPECT_THAT(b.err, HasSubstr("gp_bad.csv line 3: success 'success' is 2, not 0 or 1"));
    EXPECT_FALSE(std::filesystem::exists(dir + "/zoo_bad/handover/1/model.pb"));
    // --group needs the column in the GP table too.
    std::ofstream nogroup(dir + "/gp_nogroup.csv");
    nogroup << header.substr(0, header.rfind(',')) << "\n" << rows[0].substr(0, rows[0].rfind(',')) << "\n";
    nogroup.close();
    const CommandResult g =
        Graspctl(none, base + "--out " + dir + "/zoo_bad --group object_index --gp-csv " + dir + "/gp_nogroup.csv");
    EXPECT_EQ(g.exit_code, 2);
    EXPECT_THAT(g.err, HasSubstr("no --group column 'object_index'"));
    // --ranker-csv with --ranker-form select: the ranker on all rows of success.csv, its form
    // and L2 by grouped CV, while the GP keeps the --gp-csv half.
    const CommandResult ranked = Graspctl(none, base + "--out " + dir + "/zoo_rank --group object_index --gp-csv " + dir +
                                                    "/gp.csv --ranker-csv " + dir + "/ds/train/success.csv --ranker-form select --ranker-clip 2.5");
    ASSERT_EQ(ranked.exit_code, 0) << ranked.err << ranked.out;
    EXPECT_THAT(ranked.out, HasSubstr(absl::StrCat(", GP on ", half, " rows")));
    EXPECT_THAT(ranked.out, HasSubstr("grouped CV ranker AUC within objects by form and L2: linear:0.001:"));
    EXPECT_THAT(ranked.out, HasSubstr(absl::StrCat("(", rows.size(), " rows)")));
    std::ifstream rank_card(dir + "/zoo_rank/handover/1/MODEL_CARD.md");
    const std::string rank_text((std::istreambuf_iterator<char>(rank_card)), std::istreambuf_iterator<char>());
    EXPECT_THAT(rank_text, HasSubstr("ranker_csv=success.csv"));
    EXPECT_THAT(rank_text, HasSubstr("| quadratic | 0.1 |"));  // the candidates (two objects: none scored)
    std::ifstream rank_report(dir + "/zoo_rank/handover/1/report.json");
    const std::string rank_json((std::istreambuf_iterator<char>(rank_report)), std::istreambuf_iterator<char>());
    EXPECT_THAT(rank_json, HasSubstr("\"candidates\""));
    EXPECT_THAT(rank_json, HasSubstr(absl::StrCat("\"rows\": ", rows.size())));
    EXPECT_THAT(rank_json, HasSubstr("\"clip\": 2.5"));  // on the quadratic candidates
    // It pairs grasps of one object, so it needs --group.
    const CommandResult nogroup_rank =
        Graspctl(none, base + "--out " + dir + "/zoo_bad --gp-csv " + dir + "/gp.csv --ranker-csv " + dir + "/gp.csv");
    EXPECT_EQ(nogroup_rank.exit_code, 2);
    EXPECT_THAT(nogroup_rank.err, HasSubstr("--ranker-csv needs --group"));
    EXPECT_FALSE(std::filesystem::exists(dir + "/zoo_bad/handover/1/model.pb"));
  }
  const CommandResult predict =
      Graspctl(none, "predict --model " + dir + "/zoo/handover/1 --csv " + dir + "/ds/train/handover.csv");
  ASSERT_EQ(predict.exit_code, 0) << predict.err;
  std::stringstream lines(predict.out);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "predicted,p_success,variance,knn_vote,kde_loglik,success_rank");
  int rows = 0;
  while (std::getline(lines, line)) {
    ++rows;
    EXPECT_TRUE(line[0] == '0' || line[0] == '1') << line;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 5) << line;
  }
  EXPECT_EQ(rows, static_cast<int>(std::count(std::istreambuf_iterator<char>(std::ifstream(dir + "/ds/train/handover.csv").rdbuf()),
                                             std::istreambuf_iterator<char>(), '\n')) - 1);

  // Mode b: the same gen-data directory as demonstrations (clouds + grasps), features by the core.
  const CommandResult demos = Graspctl(none, "train --demos " + dir + "/ds --label label_handover --remove-plane --task "
                                             "handover --out " + dir + "/zoo_demos --splits 3 --quiet");
  ASSERT_EQ(demos.exit_code, 0) << demos.err << demos.out;
  EXPECT_THAT(demos.out, HasSubstr("demonstrations on 2 clouds"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/zoo_demos/handover/1/model.pb"));
  const CommandResult both = Graspctl(none, "train --demos " + dir + "/ds --csv " + dir +
                                            "/ds/train/handover.csv --task handover --out " + dir + "/x");
  EXPECT_NE(both.exit_code, 0);

  auto repository = server::ModelRepository::Open(server::ModelRepositoryOptions::ForFeatureExtractor(dir + "/zoo"));
  ASSERT_TRUE(repository.ok()) << repository.status();
  // The trainer chose the COMBINED_RANK weight of the KDE rank (step 5e); ListTasks shows it.
  const std::vector<server::TaskInfo> tasks = (*repository)->ListTasks();
  ASSERT_EQ(tasks.size(), 1u);
  const double kde_weight = tasks[0].rank_kde_weight;
  EXPECT_GE(kde_weight, 0.0);
  EXPECT_LE(kde_weight, 1.0);
  EXPECT_EQ(tasks[0].metadata.at("rank_kde_weight"), absl::StrCat(kde_weight));
  EXPECT_EQ(tasks[0].training_metrics.at("rank_kde_weight"), kde_weight);
  // The orders as the model defines them: without graspd's safe-approach re-sort.
  server::ServerOptions model_order = TestOptions();
  model_order.defaults.safe_approach_first = false;
  TestServer t = TestServer::Start(model_order, std::shared_ptr<const server::ModelRegistry>(std::move(*repository)));
  grasp::v1::ScoreGraspsRequest request;
  absl::StatusOr<grasp::PointCloud> cloud = grasp::ReadCloudFile(dir + "/ds/clouds/o0_v0.pcd");
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  grasp::PointCloud finite;
  finite.viewpoint = cloud->viewpoint;
  for (const auto& p : cloud->points) {
    if (p.allFinite()) finite.points.push_back(p);
  }
  *request.mutable_cloud() = PackedCloud(finite);
  request.set_task("handover");
  request.set_max_grasps(5);
  request.mutable_preprocessing()->set_remove_table_plane(true);
  grasp::v1::ScoreGraspsResponse response;
  auto context = Context();
  ASSERT_TRUE(t.planner->ScoreGrasps(context.get(), request, &response).ok());
  ASSERT_GT(response.grasps_size(), 0) << response.empty_reason();
  EXPECT_EQ(response.task_model_version(), "1");
  EXPECT_EQ(response.absent_scores_size(), 0);
  for (const auto& g : response.grasps()) {
    EXPECT_TRUE(g.scores().has_knn_vote());
    EXPECT_TRUE(g.scores().has_kde_log_likelihood());
    EXPECT_TRUE(g.scores().has_p_success());
    EXPECT_GE(g.scores().p_success(), 0.0);
    EXPECT_LE(g.scores().p_success(), 1.0);
  }
  request.set_order(grasp::v1::GRASP_ORDER_KDE);
  grasp::v1::ScoreGraspsResponse by_kde;
  auto context_kde = Context();
  ASSERT_TRUE(t.planner->ScoreGrasps(context_kde.get(), request, &by_kde).ok());
  for (int i = 1; i < by_kde.grasps_size(); ++i) {
    EXPECT_GE(by_kde.grasps(i - 1).scores().kde_log_likelihood(), by_kde.grasps(i).scores().kde_log_likelihood());
  }
  request.set_order(grasp::v1::GRASP_ORDER_P_SUCCESS);
  grasp::v1::ScoreGraspsResponse by_p;
  auto context2 = Context();
  ASSERT_TRUE(t.planner->ScoreGrasps(context2.get(), request, &by_p).ok());
  for (int i = 1; i < by_p.grasps_size(); ++i) {
    EXPECT_GE(by_p.grasps(i - 1).scores().p_success(), by_p.grasps(i).scores().p_success());
  }
  request.set_order(grasp::v1::GRASP_ORDER_COMBINED);
  grasp::v1::ScoreGraspsResponse combined;
  auto context3 = Context();
  ASSERT_TRUE(t.planner->ScoreGrasps(context3.get(), request, &combined).ok());
  ASSERT_GT(combined.grasps_size(), 0);
  // The grouped training gave the model a within-object ranker: every scored grasp carries
  // success_rank. SUCCESS_RANK orders by it; COMBINED_RANK is the weighted Borda count of the KDE
  // order and the success_rank order over every accepted grasp (all returned here: max_grasps
  // 1000), w * KDE rank + (1 - w) * rank, w the model's weight.
  request.set_max_grasps(1000);
  request.set_order(grasp::v1::GRASP_ORDER_SUCCESS_RANK);
  grasp::v1::ScoreGraspsResponse by_rank;
  auto context_rank = Context();
  ASSERT_TRUE(t.planner->ScoreGrasps(context_rank.get(), request, &by_rank).ok());
  ASSERT_GT(by_rank.grasps_size(), 2);
  for (int i = 0; i < by_rank.grasps_size(); ++i) {
    ASSERT_TRUE(by_rank.grasps(i).scores().has_success_rank()) << i;
    if (i > 0) EXPECT_GE(by_rank.grasps(i - 1).scores().success_rank(), by_rank.grasps(i).scores().success_rank());
  }
  request.set_order(grasp::v1::GRASP_ORDER_COMBINED_RANK);
  grasp::v1::ScoreGraspsResponse combined_rank;
  auto context_cr = Context();
  ASSERT_TRUE(t.planner->ScoreGrasps(context_cr.get(), request, &combined_rank).ok());
  ASSERT_EQ(combined_rank.grasps_size(), by_rank.grasps_size());
  std::map<std::uint32_t, double> borda;
  for (int i = 0; i < by_rank.grasps_size(); ++i) borda[by_rank.grasps(i).id()] += (1.0 - kde_weight) * i;
  std::vector<std::pair<double, std::uint32_t>> kde;
  for (const auto& g : by_rank.grasps()) kde.emplace_back(-g.scores().kde_log_likelihood(), g.id());
  std::stable_sort(kde.begin(), kde.end());
  for (std::size_t i = 0; i < kde.size(); ++i) borda[kde[i].second] += kde_weight * static_cast<double>(i);
  for (int i = 1; i < combined_rank.grasps_size(); ++i) {
    EXPECT_LE(borda.at(combined_rank.grasps(i - 1).id()), borda.at(combined_rank.grasps(i).id())) << i;
  }
  // The default order (unset) is COMBINED_RANK: its first five grasps, in the same order.
  ASSERT_GE(combined_rank.grasps_size(), response.grasps_size());
  for (int i = 0; i < response.grasps_size(); ++i) EXPECT_EQ(combined_rank.grasps(i).id(), response.grasps(i).id()) << i;
  // The same model with the weight at either end: COMBINED_RANK is the KDE order (w = 1) or the
  // ranker's (w = 0), grasp for grasp.
  for (const double w : {1.0, 0.0}) {
    auto model = server::LoadTaskModel(dir + "/zoo/handover/1/model.pb");
    ASSERT_TRUE(model.ok()) << model.status();
    model->rank_kde_weight = w;
    const std::string zoo = absl::StrCat(dir, "/zoo_w", w);
    ASSERT_TRUE(server::SaveTaskModel(*model, zoo + "/handover/1/model.pb").ok());
    auto moved = server::ModelRepository::Open(server::ModelRepositoryOptions::ForFeatureExtractor(zoo));
    ASSERT_TRUE(moved.ok()) << moved.status();
    TestServer tw = TestServer::Start(model_order, std::shared_ptr<const server::ModelRegistry>(std::move(*moved)));
    request.set_order(grasp::v1::GRASP_ORDER_COMBINED_RANK);
    grasp::v1::ScoreGraspsResponse at_w;
    auto context_w = Context();
    ASSERT_TRUE(tw.planner->ScoreGrasps(context_w.get(), request, &at_w).ok());
    ASSERT_EQ(at_w.grasps_size(), by_rank.grasps_size()) << w;
    for (int i = 0; i < at_w.grasps_size(); ++i) {
      const std::uint32_t expected = w == 1.0 ? kde[static_cast<std::size_t>(i)].second : by_rank.grasps(i).id();
      EXPECT_EQ(at_w.grasps(i).id(), expected) << "w " << w << " grasp " << i;
    }
  }
  request.set_max_grasps(5);
  request.set_order(static_cast<grasp::v1::GraspOrder>(17));
  grasp::v1::ScoreGraspsResponse bad;
  auto context4 = Context();
  const grpc::Status status = t.planner->ScoreGrasps(context4.get(), request, &bad);
  EXPECT_EQ(status.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("order 17"));
}

TEST(GraspctlTrainTest, BadTablesNameTheRowAndColumn) {
  const std::string dir = ::testing::TempDir() + "/graspd_badcsv";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/bad.csv") << "a,b,label\n1,2,0\n3,abc,1\n";
  const CommandResult bad = Graspctl("127.0.0.1:1", "train --csv " + dir + "/bad.csv --task t --out " + dir + "/zoo --quiet");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("line 3"));
  EXPECT_THAT(bad.err, HasSubstr("'b'"));
  std::ofstream(dir + "/one.csv") << "a,b,label\n1,2,1\n3,4,1\n5,6,1\n";
  const CommandResult one = Graspctl("127.0.0.1:1", "train --csv " + dir + "/one.csv --task t --out " + dir + "/zoo --quiet");
  EXPECT_EQ(one.exit_code, 2);
  EXPECT_FALSE(one.err.empty());
  // A bad option on a good table: exit 2 and a message that names the option and the value.
  std::ofstream(dir + "/ok.csv") << "a,b,label\n1,2,0\n3,4,1\n5,6,0\n7,8,1\n";
  const std::vector<std::pair<std::string, std::string>> bad_options = {
      {"--group objekt", "--group column 'objekt' is not a column of"},
      {"--ranker-form cubic", "--ranker-form must be linear, quadratic or select, got 'cubic'"},
      {"--ranker-clip 0", "--ranker-l2 and --ranker-clip must be > 0, got 0.001 and 0"},
      {"--kde-input-floor -0.5", "--kde-input-floor must be finite and >= 0, got -0.5"},
      {"--lmnn-max-iterations 0", "--lmnn-max-iterations must be >= 1, got 0"},
  };
  for (const auto& [option, message] : bad_options) {
    const CommandResult r =
        Graspctl("127.0.0.1:1", "train --csv " + dir + "/ok.csv --task t --out " + dir + "/zoo " + option + " --quiet");
    EXPECT_EQ(r.exit_code, 2) << option;
    EXPECT_THAT(r.err, HasSubstr(message)) << option;
  }
}

}  // namespace
}  // namespace graspd::testing
