#include "server/worker_pool.h"

#include <atomic>
#include <future>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace graspd::server {
namespace {

TEST(WorkerPoolTest, RefusesWhenWorkersAndQueueAreFull) {
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  WorkerPool pool(/*num_threads=*/2, /*queue_capacity=*/1);
  auto block = [released] { released.wait(); };
  // Two tasks for the two workers, one for the queue: accepted whatever the scheduling.
  EXPECT_TRUE(pool.TrySubmit(block).ok());
  EXPECT_TRUE(pool.TrySubmit(block).ok());
  EXPECT_TRUE(pool.TrySubmit(block).ok());
  const absl::Status full = pool.TrySubmit(block);
  EXPECT_EQ(full.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(full.message()), ::testing::HasSubstr("all 2 workers are busy"));
  EXPECT_THAT(std::string(full.message()), ::testing::HasSubstr("capacity 1"));
  EXPECT_EQ(pool.pending(), 3u);
  release.set_value();
  pool.Stop();
  EXPECT_EQ(pool.pending(), 0u);
}

TEST(WorkerPoolTest, ZeroCapacityAcceptsOnlyWithAnIdleWorker) {
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  WorkerPool pool(1, 0);
  // Wait until the worker is idle (it starts asynchronously).
  absl::Status first;
  for (int i = 0; i < 1000 && !(first = pool.TrySubmit([released] { released.wait(); })).ok(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(pool.TrySubmit([] {}).code(), absl::StatusCode::kResourceExhausted);
  release.set_value();
}

TEST(WorkerPoolTest, StopRunsQueuedTasksThenRefuses) {
  std::atomic<int> ran{0};
  WorkerPool pool(1, 100);
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(pool.TrySubmit([&] { ++ran; }).ok());
  pool.Stop();
  EXPECT_EQ(ran.load(), 50);
  EXPECT_EQ(pool.TrySubmit([] {}).code(), absl::StatusCode::kUnavailable);
  pool.Stop();  // idempotent
}

}  // namespace
}  // namespace graspd::server
