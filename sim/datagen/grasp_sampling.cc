#include "sim/datagen/grasp_sampling.h"

#include <algorithm>

namespace graspd::sim {

std::vector<std::size_t> PickLabelledGrasps(const std::vector<std::size_t>& order,
                                            const std::vector<TaskLabelRow>& labels, std::size_t count,
                                            int positives_per_task) {
  std::vector<std::size_t> pick;
  pick.reserve(std::min(count, order.size()));
  std::vector<bool> taken(order.size(), false);  // by position in `order`
  if (positives_per_task > 0 && !labels.empty()) {
    std::array<std::size_t, kNumTasks> next{};  // per task: where along `order` to look on
    for (int round = 0; round < positives_per_task && pick.size() < count; ++round) {
      for (int t = 0; t < kNumTasks && pick.size() < count; ++t) {
        std::size_t& i = next[t];
        while (i < order.size() && (taken[i] || labels[order[i]][t] != 1)) ++i;
        if (i == order.size()) continue;
        taken[i] = true;
        pick.push_back(order[i]);
      }
    }
  }
  for (std::size_t i = 0; i < order.size() && pick.size() < count; ++i) {
    if (taken[i]) continue;
    taken[i] = true;
    pick.push_back(order[i]);
  }
  std::sort(pick.begin(), pick.end());
  return pick;
}

}  // namespace graspd::sim
