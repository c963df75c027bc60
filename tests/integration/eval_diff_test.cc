// graspctl eval-diff (client/eval_diff.h) on hand-written eval reports whose paired differences
// have closed forms.

#include "client/eval_diff.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "client/commands.h"

namespace graspd::testing {
namespace {

using Json = nlohmann::json;
using ::testing::HasSubstr;

// One top-1 grasp record as graspctl eval writes it (only the fields eval-diff reads).
Json Grasp(double success_rate, bool satisfied) {
  return {{"rank", 1}, {"success_rate", success_rate}, {"satisfied", satisfied}};
}

// A report of objects o0..o2, views 0 and 1, task handover, method task:combined:
// success(o, v) from `rate`, satisfied from `satisfied`; `empty` leaves (o0, v0) unanswered.
template <typename Rate, typename Satisfied>
std::string WriteReport(const std::string& name, Rate rate, Satisfied satisfied, bool empty = false,
                        int objects = 3) {
  Json clouds = Json::array();
  for (int o = 0; o < objects; ++o) {
    for (int v = 0; v < 2; ++v) {
      Json answer = Json::array();
      if (!(empty && o == 0 && v == 0)) answer.push_back(Grasp(rate(o, v), satisfied(o, v)));
      clouds.push_back({{"object", "o" + std::to_string(o)},
                        {"view", v},
                        {"cloud", "clouds/o" + std::to_string(o) + "_v" + std::to_string(v) + ".pcd"},
                        {"tasks", {{"handover", {{"task:combined", answer}, {"random", Json::array({Grasp(1.0, false)})}}}}}});
    }
  }
  const Json report = {{"format", "graspd-eval/1"}, {"config", {{"success_threshold", 0.5}}}, {"clouds", clouds}};
  const std::string dir = ::testing::TempDir() + "/graspd_eval_diff_" + std::to_string(getpid()) + "_" + name;
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/report.json") << report.dump();
  return dir;
}

Json Diff(const std::string& a, const std::string& b, std::string* err_text = nullptr) {
  client::EvalDiffArgs args;
  args.a = a;
  args.b = b;
  args.json = true;
  std::ostringstream out, err;
  const int code = client::RunEvalDiff(args, out, err);
  if (err_text != nullptr) *err_text = err.str();
  if (code != client::kOk) return Json();
  return Json::parse(out.str());
}

// B holds 0.1 more of every pair's trials: the paired difference is 0.1 in every resample.
// B satisfies the task on o0's two pairs only: the difference is 1 on one object of three and
// 0 on the others, so a resample's mean is k/3 with k ~ Binomial(3, 1/3): P(k = 0) = 0.30,
// P(k = 3) = 0.037, hence the 95 % interval [0, 1] around the mean 1/3.
TEST(EvalDiffTest, PairedDifferencesMatchClosedForms) {
  const std::string a = WriteReport(
      "a", [](int o, int v) { return 0.5 + 0.1 * o + 0.05 * v; }, [](int, int) { return false; });
  const std::string b = WriteReport(
      "b", [](int o, int v) { return 0.6 + 0.1 * o + 0.05 * v; }, [](int o, int) { return o == 0; });
  std::string err;
  const Json d = Diff(a, b, &err);
  ASSERT_TRUE(d.is_object()) << err;
  const Json& p = d["pooled"];
  EXPECT_EQ(p["pairs"], 6);
  EXPECT_EQ(p["objects"], 3);
  EXPECT_NEAR(p["top1_success"]["a"].get<double>(), 0.625, 1e-12);
  EXPECT_NEAR(p["top1_success"]["b"].get<double>(), 0.725, 1e-12);
  for (const char* bound : {"mean", "lo", "hi"}) {
    EXPECT_NEAR(p["top1_success"]["b_minus_a"][bound].get<double>(), 0.1, 1e-12) << bound;
  }
  EXPECT_NEAR(p["top1_satisfied"]["b_minus_a"]["mean"].get<double>(), 1.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(p["top1_satisfied"]["b_minus_a"]["lo"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(p["top1_satisfied"]["b_minus_a"]["hi"].get<double>(), 1.0);
  // Held and satisfied: o0's pairs hold (0.6, 0.65 >= 0.5) and are satisfied in B only.
  EXPECT_NEAR(p["top1_success_and_satisfied"]["b_minus_a"]["mean"].get<double>(), 1.0 / 3.0, 1e-12);
  EXPECT_TRUE(d["tasks"].contains("handover"));
  EXPECT_EQ(d["tasks"]["handover"]["pairs"], 6);

  // A report against itself: every difference is exactly 0.
  const Json same = Diff(a, a + "/report.json");
  ASSERT_TRUE(same.is_object());
  EXPECT_DOUBLE_EQ(same["pooled"]["top1_success"]["b_minus_a"]["lo"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(same["pooled"]["top1_success"]["b_minus_a"]["hi"].get<double>(), 0.0);
}

// An empty answer counts as a failure (success 0), as in the report's pooled table.
TEST(EvalDiffTest, EmptyAnswersCountAsFailures) {
  const auto rate = [](int, int) { return 0.8; };
  const auto unsatisfied = [](int, int) { return false; };
  const Json d = Diff(WriteReport("full", rate, unsatisfied), WriteReport("empty", rate, unsatisfied, /*empty=*/true));
  ASSERT_TRUE(d.is_object());
  EXPECT_NEAR(d["pooled"]["top1_success"]["b"].get<double>(), 0.8 * 5.0 / 6.0, 1e-12);
  EXPECT_NEAR(d["pooled"]["top1_success"]["b_minus_a"]["mean"].get<double>(), -0.8 / 6.0, 1e-12);
}

TEST(EvalDiffTest, RefusesDifferentPairsAndUnknownMethods) {
  const auto rate = [](int, int) { return 0.8; };
  const auto unsatisfied = [](int, int) { return false; };
  const std::string three = WriteReport("three", rate, unsatisfied);
  const std::string two = WriteReport("two", rate, unsatisfied, false, /*objects=*/2);
  std::string err;
  EXPECT_TRUE(Diff(three, two, &err).is_null());
  EXPECT_THAT(err, HasSubstr("different (cloud, task) pairs, e.g. o2/v0/handover (only in A) (2 in all)"));

  client::EvalDiffArgs args;
  args.a = three;
  args.b = three;
  args.method = "task:p";
  std::ostringstream out, err_stream;
  EXPECT_EQ(client::RunEvalDiff(args, out, err_stream), client::kLocalError);
  EXPECT_THAT(err_stream.str(), HasSubstr("method 'task:p' has no answers"));

  args.method = "task:combined";
  args.b = ::testing::TempDir();  // a directory without report.json
  std::ostringstream out2, err2;
  EXPECT_EQ(client::RunEvalDiff(args, out2, err2), client::kLocalError);
  EXPECT_THAT(err2.str(), HasSubstr("cannot read"));
}

// The markdown table: one row per task and the pooled row, B - A with its interval.
TEST(EvalDiffTest, PrintsAMarkdownTable) {
  const std::string a = WriteReport(
      "ma", [](int, int) { return 0.5; }, [](int, int) { return false; });
  const std::string b = WriteReport(
      "mb", [](int, int) { return 0.6; }, [](int, int) { return false; });
  client::EvalDiffArgs args;
  args.a = a;
  args.b = b;
  std::ostringstream out, err;
  ASSERT_EQ(client::RunEvalDiff(args, out, err), client::kOk) << err.str();
  EXPECT_THAT(out.str(), HasSubstr("over 6 (cloud, task) pairs on 3 objects"));
  EXPECT_THAT(out.str(), HasSubstr("| handover | 6 | 50.0 % | 60.0 % | +10.0 (+10.0 to +10.0) |"));
  EXPECT_THAT(out.str(), HasSubstr("| pooled | 6 | 50.0 % | 60.0 % | +10.0 (+10.0 to +10.0) |"));
}

}  // namespace
}  // namespace graspd::testing
