#pragma once
// graspctl gen-data: a reproducible training set from procedural objects (sim/datagen), run
// locally (no server): clouds + candidate grasps + task labels + shake-test success labels +
// features and metrics, with a manifest. See sim/datagen/dataset_generator.h for the layout.

#include <cstdint>
#include <ostream>
#include <string>

#include "sim/datagen/dataset_generator.h"

namespace graspd::client {

struct GenDataArgs {
  std::string out_dir;
  std::string classes;  ///< comma-separated class names; empty = all seven
  sim::DatasetOptions options;
  bool progress = true;  ///< a progress bar on `err`
};

int RunGenData(const GenDataArgs& args, std::ostream& out, std::ostream& err);

/// "[#####.....]  42% 84/200 grasps, 12.3 s, ETA 17 s" (no newline).
std::string ProgressBar(std::size_t done, std::size_t total, double elapsed_s, int width = 30);

}  // namespace graspd::client
