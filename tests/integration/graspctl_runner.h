#pragma once
// Runs the real graspctl binary as a child process (tests of the CLI against an in-process
// server): exit code, stdout and stderr.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/integration/test_server.h"

namespace graspd::testing {

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs graspctl with `args` (no shell quoting needed: the arguments are plain paths/words).
inline CommandResult Graspctl(const std::string& target, const std::string& args) {
  // One stderr file per call and process: ctest runs test cases of this binary in parallel.
  static int calls = 0;
  const std::string err_path = ::testing::TempDir() + "/graspctl-stderr-" + std::to_string(getpid()) + "-" +
                               std::to_string(++calls) + ".txt";
  const std::string command = BinPath("graspctl") + " --target " + target + " " + args + " 2>" + err_path;
  CommandResult run;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return run;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) run.out.append(buf, n);
  const int status = pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.err = ReadFile(err_path);
  return run;
}

}  // namespace graspd::testing
