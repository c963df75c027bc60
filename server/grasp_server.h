#pragma once
// graspd's server: a grpc::Server with GraspPlanner, grpc.health.v1 (overall "" and
// "grasp.v1.GraspPlanner") and server reflection, the worker pool and the request tracker.
// Usable in-process (tests) as well as from main.cc:
//   auto server = GraspServer::Start(options);   // binds, starts serving, health SERVING
//   server.value()->port();                      // the bound port (options may ask for 0)
//   server.value()->Shutdown(absl::Seconds(10)); // NOT_SERVING, drain, stop
// Not copyable. Thread-safe: Shutdown may be called from any thread (e.g. a signal watcher).

#include <memory>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "server/model_registry.h"
#include "server/server_options.h"

namespace grpc {
class Server;
}

namespace graspd::server {

class GraspPlannerService;
class GripperSimService;
class RequestTracker;
class WorkerPool;

/// The service names used for the per-service health status.
inline constexpr char kGraspPlannerServiceName[] = "grasp.v1.GraspPlanner";
inline constexpr char kGripperSimServiceName[] = "grasp.v1.GripperSim";

class GraspServer {
 public:
  /// Validates `options`, binds options.listen and starts serving. `registry` null = an
  /// EmptyModelRegistry. UNAVAILABLE if the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<GraspServer>> Start(ServerOptions options,
                                                            std::shared_ptr<const ModelRegistry> registry = nullptr);
  ~GraspServer();  ///< Shutdown(0) unless already shut down.
  GraspServer(const GraspServer&) = delete;
  GraspServer& operator=(const GraspServer&) = delete;

  int port() const { return port_; }
  /// "HOST:PORT" with the bound port, e.g. "127.0.0.1:41234".
  const std::string& address() const { return address_; }
  const ServerOptions& options() const { return options_; }

  /// Shutdown step 1: health NOT_SERVING for every service, new calls answered UNAVAILABLE.
  /// In-flight calls continue. Idempotent.
  void EnterDraining();
  /// EnterDraining, wait up to `drain_timeout` for in-flight calls, stop the gRPC server
  /// (cancelling what is left) and the worker pool. True if every call finished within the
  /// timeout. Idempotent (later calls return the first result).
  bool Shutdown(absl::Duration drain_timeout);

  int in_flight() const;
  /// The pool, so tests can occupy it deterministically.
  WorkerPool* worker_pool_for_testing() { return pool_.get(); }

 private:
  GraspServer() = default;

  ServerOptions options_;
  std::shared_ptr<const ModelRegistry> registry_;
  std::unique_ptr<RequestTracker> tracker_;
  std::unique_ptr<WorkerPool> pool_;
  std::unique_ptr<GraspPlannerService> service_;
  std::unique_ptr<GripperSimService> sim_service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  std::string address_;

  std::mutex shutdown_mu_;
  bool shut_down_ = false;
  bool drained_ = false;
};

}  // namespace graspd::server
