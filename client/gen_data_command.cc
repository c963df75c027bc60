#include "client/gen_data_command.h"

#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/commands.h"
#include "sim/teacher/task_teacher.h"

namespace graspd::client {

std::string ProgressBar(std::size_t done, std::size_t total, double elapsed_s, int width) {
  const double fraction = total == 0 ? 1.0 : std::min(1.0, static_cast<double>(done) / static_cast<double>(total));
  const int filled = static_cast<int>(std::lround(fraction * width));
  std::string bar = "[" + std::string(filled, '#') + std::string(width - filled, '.') + "]";
  std::string eta = "";
  if (done > 0 && done < total) {
    eta = absl::StrFormat(", ETA %.0f s", elapsed_s * (static_cast<double>(total) / done - 1.0));
  }
  return absl::StrFormat("%s %3.0f%% %d/%d grasps, %.1f s%s", bar, 100.0 * fraction, done, total, elapsed_s, eta);
}

int RunGenData(const GenDataArgs& args, std::ostream& out, std::ostream& err) {
  sim::DatasetOptions options = args.options;
  if (!args.classes.empty()) {
    options.classes.clear();
    for (absl::string_view name : absl::StrSplit(args.classes, ',', absl::SkipEmpty())) {
      absl::StatusOr<sim::ObjectClass> c = sim::ParseObjectClass(std::string_view(name.data(), name.size()));
      if (!c.ok()) {
        err << "graspctl gen-data: " << c.status().message() << "\n";
        return kLocalError;
      }
      options.classes.push_back(*c);
    }
  }
  const auto start = std::chrono::steady_clock::now();
  auto progress = [&](std::size_t done, std::size_t total) {
    if (!args.progress) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    err << "\r" << ProgressBar(done, total, s) << std::flush;
  };
  absl::StatusOr<sim::DatasetSummary> summary = sim::GenerateDataset(options, args.out_dir, progress);
  if (args.progress) err << "\n";
  if (!summary.ok()) {
    err << "graspctl gen-data: " << summary.status().message() << "\n";
    return kLocalError;
  }
  out << "wrote " << args.out_dir << ": " << summary->objects << " objects, " << summary->views << " clouds, "
      << summary->candidates << " candidates (" << summary->collision_free << " collision-free), "
      << summary->labelled << " labelled grasps (" << summary->successes << " hold in the shake test) in "
      << absl::StrFormat("%.1f", summary->seconds) << " s\n";
  if (summary->views_skipped > 0) {
    out << "  " << summary->views_skipped
        << " view(s) skipped: the request path refuses their cloud (manifest.json, objects[].skipped_views)\n";
  }
  for (int t = 0; t < sim::kNumTasks; ++t) {
    out << "  " << sim::TaskName(sim::AllTasks()[t]) << ": " << summary->positives[t] << " positive of "
        << summary->applicable[t] << "\n";
  }
  return kOk;
}

}  // namespace graspd::client
