#pragma once
// Turns SIGTERM / SIGINT into an ordinary wake-up: Install() sets async-signal-safe handlers
// that write the signal number to a self-pipe; Wait() blocks on the pipe. Works whichever
// thread the kernel delivers the signal to. The destructor restores the previous handlers.
// At most one instance at a time per process. Not copyable.

#include <csignal>
#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace graspd::server {

class ShutdownSignal {
 public:
  /// Installs handlers for `signals` (default SIGTERM and SIGINT). FAILED_PRECONDITION if
  /// another ShutdownSignal is installed.
  static absl::StatusOr<std::unique_ptr<ShutdownSignal>> Install(std::vector<int> signals = {SIGTERM, SIGINT});
  ~ShutdownSignal();
  ShutdownSignal(const ShutdownSignal&) = delete;
  ShutdownSignal& operator=(const ShutdownSignal&) = delete;

  /// Blocks until one of the signals arrives (returns its number) or Notify() is called
  /// (returns 0). With a timeout, returns -1 when it expires first.
  int Wait();
  int WaitFor(absl::Duration timeout);
  /// Wakes Wait() as if a signal had arrived (returns 0 there). Thread-safe.
  void Notify();

 private:
  ShutdownSignal() = default;
  int WaitMs(int timeout_ms);

  std::vector<int> signals_;
  std::vector<struct sigaction> previous_;
};

}  // namespace graspd::server
