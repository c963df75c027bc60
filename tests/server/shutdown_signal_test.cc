#include "server/shutdown_signal.h"

#include <signal.h>

#include <thread>

#include <gtest/gtest.h>

namespace graspd::server {
namespace {

TEST(ShutdownSignalTest, SigtermWakesWait) {
  auto signal = ShutdownSignal::Install();
  ASSERT_TRUE(signal.ok()) << signal.status();
  // A second instance is refused while the first is installed.
  EXPECT_EQ(ShutdownSignal::Install().status().code(), absl::StatusCode::kFailedPrecondition);
  ASSERT_EQ(raise(SIGTERM), 0);  // handled: the test process keeps running
  EXPECT_EQ((*signal)->WaitFor(absl::Seconds(10)), SIGTERM);
  ASSERT_EQ(kill(getpid(), SIGINT), 0);
  EXPECT_EQ((*signal)->WaitFor(absl::Seconds(10)), SIGINT);
}

TEST(ShutdownSignalTest, NotifyAndTimeout) {
  auto signal = ShutdownSignal::Install();
  ASSERT_TRUE(signal.ok()) << signal.status();
  EXPECT_EQ((*signal)->WaitFor(absl::Milliseconds(10)), -1);
  std::thread notifier([&] { (*signal)->Notify(); });
  EXPECT_EQ((*signal)->Wait(), 0);
  notifier.join();
}

TEST(ShutdownSignalTest, RestoresThePreviousHandler) {
  struct sigaction before {};
  sigaction(SIGTERM, nullptr, &before);
  {
    auto signal = ShutdownSignal::Install();
    ASSERT_TRUE(signal.ok());
    struct sigaction during {};
    sigaction(SIGTERM, nullptr, &during);
    EXPECT_NE(during.sa_handler, before.sa_handler);
  }
  struct sigaction after {};
  sigaction(SIGTERM, nullptr, &after);
  EXPECT_EQ(after.sa_handler, before.sa_handler);
}

}  // namespace
}  // namespace graspd::server
