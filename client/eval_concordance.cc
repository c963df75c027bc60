#include "client/eval_concordance.h"

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace graspd::client {

using Json = nlohmann::json;

Json WithinCloudConcordance(const Json& clouds) {
  struct Count {
    std::int64_t concordant = 0, discordant = 0, ties = 0;
    int groups = 0;
  };
  std::map<std::string, Count> counts;
  for (const Json& cloud : clouds) {
    if (!cloud.contains("tasks") || !cloud["tasks"].is_object()) continue;
    for (const auto& [task, methods] : cloud["tasks"].items()) {
      for (const char* score : kConcordanceScores) {
        // Distinct grasps (by candidate id) of the task-aware answers of this pair, each from the
        // first record that carries the score (validated_success_rate only in validated orders).
        std::map<std::int64_t, std::pair<double, double>> by_id;  // id -> (score, success rate)
        for (const auto& [method, list] : methods.items()) {
          if (method.rfind("task:", 0) != 0 || !list.is_array()) continue;
          for (const Json& g : list) {
            if (!g.contains("id") || !g.contains("success_rate") || !g.contains(score) || !g[score].is_number()) continue;
            by_id.emplace(g["id"].get<std::int64_t>(),
                          std::make_pair(g[score].get<double>(), g["success_rate"].get<double>()));
          }
        }
        std::vector<std::pair<double, double>> v;
        for (const auto& [id, value] : by_id) v.push_back(value);
        Count& c = counts[score];
        bool any = false;
        for (std::size_t i = 0; i < v.size(); ++i) {
          for (std::size_t j = i + 1; j < v.size(); ++j) {
            const double ds = v[i].second - v[j].second;
            if (ds == 0.0) continue;  // same success rate: no order to agree with
            any = true;
            const double dp = v[i].first - v[j].first;
            if (dp == 0.0) {
              ++c.ties;
            } else if ((dp > 0) == (ds > 0)) {
              ++c.concordant;
            } else {
              ++c.discordant;
            }
          }
        }
        c.groups += any;
      }
    }
  }
  Json out = Json::object();
  for (const auto& [score, c] : counts) {
    const std::int64_t pairs = c.concordant + c.discordant + c.ties;
    if (pairs == 0) continue;
    out[score] = {{"pairs", pairs},
                  {"concordant", c.concordant},
                  {"discordant", c.discordant},
                  {"ties", c.ties},
                  {"concordance", (static_cast<double>(c.concordant) + 0.5 * static_cast<double>(c.ties)) /
                                      static_cast<double>(pairs)},
                  {"groups", c.groups}};
  }
  return out;
}

}  // namespace graspd::client
