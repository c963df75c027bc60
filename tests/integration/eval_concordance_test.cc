// client/eval_concordance.h on hand-made report records, against counts worked out by hand.
#include "client/eval_concordance.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace graspd::testing {
namespace {

using Json = nlohmann::json;
using client::WithinCloudConcordance;

Json Grasp(int id, double success, double p) { return {{"id", id}, {"success_rate", success}, {"p_success", p}}; }

TEST(WithinCloudConcordanceTest, CountsOrderedPairsWithinEachCloudAndTask) {
  // Cloud 1, handover: rates 1.0 > 0.5 > 0.0 scored 0.9, 0.2, 0.4: of the 3 pairs, (1.0, 0.5)
  // and (1.0, 0.0) agree, (0.5, 0.0) does not. Grasp 1 also appears in a second order and counts once;
  // geometric answers are not task-aware and are left out.
  // Cloud 2, handover: equal rates give no pair; a tie in the score counts half.
  const Json clouds = Json::array({
      {{"tasks",
        {{"handover",
          {{"task:combined", {Grasp(1, 1.0, 0.9), Grasp(2, 0.5, 0.2), Grasp(3, 0.0, 0.4)}},
           {"task:kde", {Grasp(1, 1.0, 0.9)}},
           {"geometric", {Grasp(7, 0.0, 0.99)}},
           {"satisfiable_candidates", 3}}}}}},
      {{"tasks",
        {{"handover",
          {{"task:combined", {Grasp(4, 0.8, 0.5), Grasp(5, 0.8, 0.1), Grasp(6, 0.2, 0.5)}}}}}}},
  });
  const Json c = WithinCloudConcordance(clouds);
  ASSERT_TRUE(c.contains("p_success")) << c.dump();
  const Json& p = c["p_success"];
  // Cloud 2: (4, 6) tie, (5, 6) discordant (0.1 < 0.5 but 0.8 > 0.2), (4, 5) same rate.
  EXPECT_EQ(p["concordant"], 2);
  EXPECT_EQ(p["discordant"], 2);
  EXPECT_EQ(p["ties"], 1);
  EXPECT_EQ(p["pairs"], 5);
  EXPECT_EQ(p["groups"], 2);
  EXPECT_DOUBLE_EQ(p["concordance"].get<double>(), 2.5 / 5.0);
  // No record carries the other scores: no entry for them.
  EXPECT_FALSE(c.contains("kde_log_likelihood"));
}

TEST(WithinCloudConcordanceTest, AScoreIsReadFromTheRecordThatCarriesIt) {
  // The validated order repeats grasps 1 and 2 with the reconstruction's rate; the unvalidated
  // order, listed first, has none. The validated rate orders the pair wrongly.
  Json plain1 = Grasp(1, 1.0, 0.9), plain2 = Grasp(2, 0.0, 0.1);
  Json valid1 = plain1, valid2 = plain2;
  valid1["validated_success_rate"] = 0.2;
  valid2["validated_success_rate"] = 0.6;
  const Json c = WithinCloudConcordance(Json::array(
      {{{"tasks", {{"pouring", {{"task:combined", {plain1, plain2}}, {"task:combined+validated", {valid2, valid1}}}}}}}}));
  EXPECT_DOUBLE_EQ(c["p_success"]["concordance"].get<double>(), 1.0);
  EXPECT_EQ(c["p_success"]["pairs"], 1);
  EXPECT_DOUBLE_EQ(c["validated_success_rate"]["concordance"].get<double>(), 0.0);
}

TEST(WithinCloudConcordanceTest, PerfectAndReversedOrders) {
  Json up = Json::array(), down = Json::array();
  for (int i = 0; i < 4; ++i) {
    up.push_back(Grasp(i, 0.25 * i, 0.1 * i));
    down.push_back(Grasp(i, 0.25 * i, -0.1 * i));
  }
  const Json a = WithinCloudConcordance(Json::array({{{"tasks", {{"lift_up", {{"task:p", up}}}}}}}));
  const Json b = WithinCloudConcordance(Json::array({{{"tasks", {{"lift_up", {{"task:p", down}}}}}}}));
  EXPECT_EQ(a["p_success"]["pairs"], 6);
  EXPECT_DOUBLE_EQ(a["p_success"]["concordance"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(b["p_success"]["concordance"].get<double>(), 0.0);
  EXPECT_TRUE(WithinCloudConcordance(Json::array()).empty());
}

}  // namespace
}  // namespace graspd::testing
