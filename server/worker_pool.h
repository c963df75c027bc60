#pragma once
// A fixed set of application-owned threads with a bounded FIFO queue. The gRPC handlers hand
// the heavy work of a request to it (never running it on gRPC's threads); when every worker is
// busy and the queue is full, TrySubmit refuses instead of queueing without bound, and the
// handler answers RESOURCE_EXHAUSTED.
// Not copyable. Thread-safe. The destructor stops accepting work, runs what is queued, joins.

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "absl/status/status.h"

namespace graspd::server {

class WorkerPool {
 public:
  /// @pre num_threads >= 1, queue_capacity >= 0. With queue_capacity 0 a task is accepted only
  /// if a worker is idle.
  WorkerPool(int num_threads, int queue_capacity);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Queues `task`; RESOURCE_EXHAUSTED (naming threads and capacity) if the queue is full,
  /// UNAVAILABLE after Stop().
  absl::Status TrySubmit(std::function<void()> task);

  /// Stops accepting tasks, finishes the queued ones and joins the threads. Idempotent.
  void Stop();

  int num_threads() const { return static_cast<int>(threads_.size()); }
  int queue_capacity() const { return queue_capacity_; }
  /// Tasks queued or running right now.
  std::size_t pending() const;

 private:
  void Run();

  const int queue_capacity_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
  int idle_ = 0;     // workers waiting for a task
  int running_ = 0;  // workers running a task
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace graspd::server
