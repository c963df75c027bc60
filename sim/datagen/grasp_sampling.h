#pragma once
// Which collision-free candidates of a cloud gen-data labels (DatasetOptions::grasps_per_view,
// task_positives_per_view). The shake test is what costs; the teacher's task labels are cheap,
// so they can steer the sample toward rare positives (a cap is a small part: a uniform sample of
// 16 grasps on a bottle seldom holds one on it).

#include <array>
#include <cstddef>
#include <vector>

#include "sim/teacher/task_teacher.h"

namespace graspd::sim {

/// Per candidate and task (AllTasks() order): 1 positive, 0 negative, -1 task not applicable.
using TaskLabelRow = std::array<int, kNumTasks>;

/// Picks up to `count` candidate indices, returned in increasing order. `order` is a seeded
/// permutation of the candidates. First `positives_per_task` rounds; in each, every task (in
/// AllTasks() order) takes the next candidate along `order` that is positive for it and not yet
/// picked, so a tight `count` is shared among the tasks rather than spent on the first; then the
/// rest of `order` until `count`. With positives_per_task = 0 (or empty `labels`) this is
/// the first `count` of `order` — the uniform seeded sample.
std::vector<std::size_t> PickLabelledGrasps(const std::vector<std::size_t>& order,
                                            const std::vector<TaskLabelRow>& labels, std::size_t count,
                                            int positives_per_task);

}  // namespace graspd::sim
