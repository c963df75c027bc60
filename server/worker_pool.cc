#include "server/worker_pool.h"

#include "absl/strings/str_cat.h"

namespace graspd::server {

WorkerPool::WorkerPool(int num_threads, int queue_capacity) : queue_capacity_(queue_capacity) {
  threads_.reserve(num_threads);
  for (int i = 0; i < num_threads; ++i) threads_.emplace_back([this] { Run(); });
}

WorkerPool::~WorkerPool() { Stop(); }

absl::Status WorkerPool::TrySubmit(std::function<void()> task) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_) return absl::UnavailableError("worker pool is stopping");
    // Admission counts work, not thread wake-ups: a task fits while the tasks running plus
    // queued are fewer than workers + queue capacity (independent of thread scheduling).
    const std::size_t in_system = static_cast<std::size_t>(running_) + queue_.size();
    if (in_system >= threads_.size() + static_cast<std::size_t>(queue_capacity_)) {
      return absl::ResourceExhaustedError(absl::StrCat("server busy: all ", threads_.size(),
                                                       " workers are busy and the queue is full (capacity ",
                                                       queue_capacity_, "); retry later"));
    }
    queue_.push_back(std::move(task));
  }
  cv_.notify_one();
  return absl::OkStatus();
}

void WorkerPool::Stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
  }
  cv_.notify_all();
  for (std::thread& t : threads_) {
    if (t.joinable()) t.join();
  }
  std::lock_guard<std::mutex> lock(mu_);
  threads_.clear();
}

std::size_t WorkerPool::pending() const {
  std::lock_guard<std::mutex> lock(mu_);
  return queue_.size() + running_;
}

void WorkerPool::Run() {
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    ++idle_;
    cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    --idle_;
    if (queue_.empty()) return;  // stopping and nothing left
    std::function<void()> task = std::move(queue_.front());
    queue_.pop_front();
    ++running_;
    lock.unlock();
    task();
    lock.lock();
    --running_;
  }
}

}  // namespace graspd::server
