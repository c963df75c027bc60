#pragma once
// Helpers for the server and integration tests: an in-process GraspServer on 127.0.0.1:0 with
// real generated stubs, the test clouds as protos, and a child-process runner.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "client/cloud_convert.h"
#include "grasp/io/cloud_io.h"
#include "grasp/v1/grasp_planner.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "server/grasp_server.h"

namespace graspd::testing {

inline std::string DataPath(const std::string& name) { return std::string(GRASPD_TEST_DATA_DIR) + "/" + name; }
inline std::string BinPath(const std::string& name) { return std::string(GRASPD_BIN_DIR) + "/" + name; }

/// Options for a test server: loopback, any free port, small pool.
inline server::ServerOptions TestOptions() {
  server::ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.worker_threads = 2;
  options.queue_capacity = 16;
  options.log_level = "warn";
  return options;
}

/// A running in-process server plus stubs on one channel.
struct TestServer {
  std::unique_ptr<server::GraspServer> server;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<grasp::v1::GraspPlanner::Stub> planner;
  std::unique_ptr<grpc::health::v1::Health::Stub> health;

  static TestServer Start(server::ServerOptions options = TestOptions(),
                          std::shared_ptr<const server::ModelRegistry> registry = nullptr) {
    TestServer t;
    auto started = server::GraspServer::Start(std::move(options), std::move(registry));
    EXPECT_TRUE(started.ok()) << started.status();
    if (!started.ok()) return t;
    t.server = *std::move(started);
    grpc::ChannelArguments args;
    args.SetMaxSendMessageSize(256 << 20);
    args.SetMaxReceiveMessageSize(256 << 20);
    t.channel = grpc::CreateCustomChannel(t.server->address(), grpc::InsecureChannelCredentials(), args);
    t.planner = grasp::v1::GraspPlanner::NewStub(t.channel);
    t.health = grpc::health::v1::Health::NewStub(t.channel);
    return t;
  }
};

/// A context with a generous deadline (the Release pipeline takes milliseconds).
inline std::unique_ptr<grpc::ClientContext> Context(std::chrono::milliseconds timeout = std::chrono::seconds(60)) {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() + timeout);
  return context;
}

/// A test cloud as read from tests/data (non-finite points dropped), with frame "camera".
inline grasp::PointCloud LoadCoreCloud(const std::string& name) {
  auto cloud = grasp::ReadCloudFile(DataPath(name));
  EXPECT_TRUE(cloud.ok()) << cloud.status();
  grasp::PointCloud finite;
  if (!cloud.ok()) return finite;
  finite.viewpoint = cloud->viewpoint;
  finite.frame_id = "camera";
  for (const auto& p : cloud->points) {
    if (p.allFinite()) finite.points.push_back(p);
  }
  return finite;
}

inline grasp::v1::PointCloud PackedCloud(const grasp::PointCloud& cloud) {
  grasp::v1::PointCloud proto;
  client::EncodePacked(cloud, &proto);
  return proto;
}

inline grpc::health::v1::HealthCheckResponse::ServingStatus Health(grpc::health::v1::Health::Stub* stub,
                                                                   const std::string& service) {
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  auto context = Context(std::chrono::seconds(5));
  const grpc::Status status = stub->Check(context.get(), request, &response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return response.status();
}

/// A child process with stdout+stderr on one pipe.
class Child {
 public:
  explicit Child(const std::vector<std::string>& argv) {
    // Everything the child needs is built before fork: only async-signal-safe calls after it.
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    int fds[2];
    if (pipe(fds) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(fds[1], 1);
      dup2(fds[1], 2);
      close(fds[0]);
      close(fds[1]);
      execv(args[0], args.data());
      _exit(127);
    }
    close(fds[1]);
    fd_ = fds[0];
    fcntl(fd_, F_SETFL, O_NONBLOCK);
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (fd_ >= 0) close(fd_);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  pid_t pid() const { return pid_; }
  const std::string& output() const { return output_; }

  /// Reads output until `done(output)` holds (true) or `timeout` passes / the pipe closes.
  template <typename Predicate>
  bool WaitUntil(Predicate done, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (!done(output_)) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
      if (left.count() <= 0) return false;
      if (!ReadSome(static_cast<int>(left.count()))) return done(output_);
    }
    return true;
  }
  /// Reads output until it contains `needle`.
  bool WaitForOutput(const std::string& needle, std::chrono::milliseconds timeout) {
    return WaitUntil([&](const std::string& out) { return out.find(needle) != std::string::npos; }, timeout);
  }

  /// Waits for the exit; returns the exit code, 128 + signal if killed, -1 on timeout.
  int Wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      int status = 0;
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        reaped_ = true;
        while (ReadSome(0)) {
        }
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      ReadSome(20);
    }
    return -1;
  }

 private:
  // One poll + read; false when the pipe is closed.
  bool ReadSome(int timeout_ms) {
    if (fd_ < 0) return false;
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return true;
    char buf[4096];
    const ssize_t n = read(fd_, buf, sizeof buf);
    if (n > 0) {
      output_.append(buf, static_cast<std::size_t>(n));
      return true;
    }
    if (n < 0 && errno == EAGAIN) return true;
    return false;
  }

  pid_t pid_ = -1;
  int fd_ = -1;
  bool reaped_ = false;
  std::string output_;
};

}  // namespace graspd::testing
