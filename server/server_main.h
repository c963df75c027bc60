#pragma once
// main() of the server binaries (server_main.cc).

namespace graspd::server {

enum class ServerKind {
  kGraspd,       ///< GraspPlanner + GripperSim + task models
  kGripperSimd,  ///< GripperSim only
};

/// Parses flags, starts the server, waits for SIGTERM/SIGINT, drains; returns the exit code
/// (0 after a clean shutdown, 1 if the server cannot start, 2 for bad flags or config).
int RunServerMain(int argc, char** argv, ServerKind kind);

}  // namespace graspd::server
