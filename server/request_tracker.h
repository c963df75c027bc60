#pragma once
// Counts in-flight requests and gates new ones during shutdown: after StartDraining() no new
// request may begin, and WaitIdle() blocks until the in-flight ones have ended (or a timeout).
// Begin/End are paired by the caller. Not copyable. Thread-safe.

#include <condition_variable>
#include <mutex>

#include "absl/time/time.h"

namespace graspd::server {

class RequestTracker {
 public:
  RequestTracker() = default;
  RequestTracker(const RequestTracker&) = delete;
  RequestTracker& operator=(const RequestTracker&) = delete;

  /// Registers a new request; false (and nothing registered) once draining has started.
  bool TryBegin() {
    std::lock_guard<std::mutex> lock(mu_);
    if (draining_) return false;
    ++in_flight_;
    return true;
  }
  void End() {
    std::lock_guard<std::mutex> lock(mu_);
    if (--in_flight_ == 0) idle_.notify_all();
  }
  void StartDraining() {
    std::lock_guard<std::mutex> lock(mu_);
    draining_ = true;
  }
  /// True if no request is in flight within `timeout`.
  bool WaitIdle(absl::Duration timeout) {
    std::unique_lock<std::mutex> lock(mu_);
    return idle_.wait_for(lock, absl::ToChronoNanoseconds(timeout), [this] { return in_flight_ == 0; });
  }
  int in_flight() const {
    std::lock_guard<std::mutex> lock(mu_);
    return in_flight_;
  }
  bool draining() const {
    std::lock_guard<std::mutex> lock(mu_);
    return draining_;
  }

 private:
  mutable std::mutex mu_;
  std::condition_variable idle_;
  int in_flight_ = 0;
  bool draining_ = false;
};

}  // namespace graspd::server
