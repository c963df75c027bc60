#include "server/shutdown_signal.h"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>

#include "absl/strings/str_cat.h"

namespace graspd::server {
namespace {

// The self-pipe; file descriptors are plain ints so the handler touches only async-signal-safe
// state.
int g_pipe[2] = {-1, -1};
std::atomic<bool> g_installed{false};

void OnSignal(int signo) {
  const int saved_errno = errno;
  const unsigned char byte = static_cast<unsigned char>(signo);
  if (g_pipe[1] >= 0) (void)!write(g_pipe[1], &byte, 1);
  errno = saved_errno;
}

}  // namespace

absl::StatusOr<std::unique_ptr<ShutdownSignal>> ShutdownSignal::Install(std::vector<int> signals) {
  bool expected = false;
  if (!g_installed.compare_exchange_strong(expected, true)) {
    return absl::FailedPreconditionError("a ShutdownSignal is already installed");
  }
  if (pipe2(g_pipe, O_CLOEXEC | O_NONBLOCK) != 0) {
    g_installed = false;
    return absl::InternalError(absl::StrCat("pipe2: ", std::strerror(errno)));
  }
  std::unique_ptr<ShutdownSignal> self(new ShutdownSignal());
  self->signals_ = std::move(signals);
  self->previous_.resize(self->signals_.size());
  struct sigaction action {};
  action.sa_handler = &OnSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  for (std::size_t i = 0; i < self->signals_.size(); ++i) {
    if (sigaction(self->signals_[i], &action, &self->previous_[i]) != 0) {
      return absl::InternalError(absl::StrCat("sigaction(", self->signals_[i], "): ", std::strerror(errno)));
    }
  }
  return self;
}

ShutdownSignal::~ShutdownSignal() {
  for (std::size_t i = 0; i < signals_.size(); ++i) sigaction(signals_[i], &previous_[i], nullptr);
  close(g_pipe[0]);
  close(g_pipe[1]);
  g_pipe[0] = g_pipe[1] = -1;
  g_installed = false;
}

int ShutdownSignal::Wait() { return WaitMs(-1); }

int ShutdownSignal::WaitFor(absl::Duration timeout) {
  return WaitMs(static_cast<int>(absl::ToInt64Milliseconds(timeout)));
}

void ShutdownSignal::Notify() {
  const unsigned char zero = 0;
  (void)!write(g_pipe[1], &zero, 1);
}

int ShutdownSignal::WaitMs(int timeout_ms) {
  while (true) {
    pollfd fd{g_pipe[0], POLLIN, 0};
    const int ready = poll(&fd, 1, timeout_ms);
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) return -1;
    unsigned char byte = 0;
    if (read(g_pipe[0], &byte, 1) == 1) return byte;
  }
}

}  // namespace graspd::server
