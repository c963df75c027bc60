// The shared main() of graspd and gripper-simd: flags, config file, logging, signals, start,
// wait for SIGTERM/SIGINT, drain, exit code. Only flags live here; see grasp_server.h.
//   graspd --listen HOST:PORT --models DIR [--config FILE] [--log-format text|json] [--log-level L]
//   gripper-simd --listen HOST:PORT [--config FILE] ...   (GripperSim only, no task models)
// Precedence: built-in defaults < --config file < flags given on the command line.
// SIGTERM / SIGINT: health NOT_SERVING, drain in-flight requests (drain_timeout_s), exit 0.

#include "server/server_main.h"

#include <filesystem>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "server/grasp_server.h"
#include "server/logging.h"
#include "server/model_repository.h"
#include "server/server_config.h"
#include "server/shutdown_signal.h"

namespace graspd::server {

int RunServerMain(int argc, char** argv, ServerKind kind) {
  const bool sim_only = kind == ServerKind::kGripperSimd;
  const char* const name = sim_only ? "gripper-simd" : "graspd";
  CLI::App app{sim_only ? "gripper-simd: the ODE shake test of parallel-jaw grasps over gRPC (grasp.v1.GripperSim)"
                        : "graspd: grasp synthesis, scoring and shake tests over gRPC (grasp.v1.GraspPlanner, grasp.v1.GripperSim)"};
  std::string listen, models, config, log_format, log_level;
  int workers = -1, queue = -1, gp_max_scored = -1, validation_threads = -1;
  double drain_timeout_s = -1;
  app.add_option("--listen", listen, "HOST:PORT to listen on (port 0 = any free port)");
  if (!sim_only) app.add_option("--models", models, "task model directory (models/zoo/<task>/<version>/)");
  if (!sim_only) {
    app.add_option("--gp-max-scored", gp_max_scored,
                   "task models: the GP scores at most this many accepted grasps a request, the best by KDE "
                   "(0 = all)");
    app.add_option("--validation-threads", validation_threads,
                   "threads one ScoreGrasps validation spreads its shake trials over (0 = one per core)");
  }
  app.add_option("--config", config, "JSON config file (see deploy/example-config.json)")->check(CLI::ExistingFile);
  app.add_option("--log-format", log_format, "text or json")->check(CLI::IsMember({"text", "json"}));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off");
  app.add_option("--workers", workers, "worker threads (0 = one per core)");
  app.add_option("--queue-capacity", queue, "requests waiting for a worker before RESOURCE_EXHAUSTED");
  app.add_option("--drain-timeout-s", drain_timeout_s, "seconds to wait for in-flight requests on shutdown");
  CLI11_PARSE(app, argc, argv);

  ServerOptions options;
  if (sim_only) options.serve_planner = false;
  if (!config.empty()) {
    if (absl::Status s = graspd::server::ApplyConfigFile(config, &options); !s.ok()) {
      std::cerr << name << ": " << s.message() << "\n";
      return 2;
    }
  }
  if (!listen.empty()) options.listen = listen;
  if (!models.empty()) options.models_dir = models;
  if (!log_format.empty()) options.log_format = log_format;
  if (!log_level.empty()) options.log_level = log_level;
  if (gp_max_scored >= 0) options.gp_max_scored = gp_max_scored;
  if (workers >= 0) options.worker_threads = workers;
  if (validation_threads >= 0) options.validation_threads = validation_threads;
  if (queue >= 0) options.queue_capacity = queue;
  if (drain_timeout_s >= 0) options.drain_timeout_s = drain_timeout_s;
  if (absl::Status s = options.Validate(); !s.ok()) {
    std::cerr << name << ": invalid options: " << s.message() << "\n";
    return 2;
  }
  if (absl::Status s = graspd::server::ConfigureLogging(options.log_format, options.log_level); !s.ok()) {
    std::cerr << name << ": " << s.message() << "\n";
    return 2;
  }

  // Handlers first, so a signal during start-up is not lost.
  auto signal = graspd::server::ShutdownSignal::Install();
  if (!signal.ok()) {
    spdlog::critical("{}", signal.status().ToString());
    return 1;
  }
  std::error_code ec;
  std::shared_ptr<const ModelRegistry> registry;
  if (sim_only) {
    // no task models: GripperSim only
  } else if (!std::filesystem::is_directory(options.models_dir, ec)) {
    spdlog::warn("models directory '{}' does not exist; serving without task models", options.models_dir);
  } else {
    // Every task is loaded (and checked against the feature extractor) before serving; a bad
    // model is logged and reported FAILED by ListTasks, the others serve.
    ModelRepositoryOptions repository_options = ModelRepositoryOptions::ForFeatureExtractor(options.models_dir);
    repository_options.gp_max_scored = options.gp_max_scored;
    auto repository = ModelRepository::Open(repository_options);
    if (!repository.ok()) {
      spdlog::critical("models directory '{}': {}", options.models_dir, repository.status().ToString());
      return 1;
    }
    for (const TaskInfo& info : (*repository)->ListTasks()) {
      if (info.state == TaskModelState::kServing) {
        spdlog::info("task '{}' version {} serving ({})", info.task, info.version, info.model_path);
      } else {
        spdlog::error("task '{}' not served: {}", info.task, info.status_message);
      }
    }
    registry = std::shared_ptr<const ModelRegistry>(std::move(*repository));
  }
  auto server = graspd::server::GraspServer::Start(options, registry);
  if (!server.ok()) {
    spdlog::critical("{}", server.status().ToString());
    return 1;
  }
  const int signo = (*signal)->Wait();
  spdlog::info("{} received signal {}; shutting down (drain timeout {} s)", name, signo, options.drain_timeout_s);
  (*server)->Shutdown(absl::Seconds(options.drain_timeout_s));
  return 0;
}

}  // namespace graspd::server
