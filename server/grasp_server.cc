#include "server/grasp_server.h"

#include <algorithm>
#include <chrono>

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "grasp/features/feature_extractor.h"
#include "server/grasp_planner_service.h"
#include "server/gripper_sim_service.h"
#include "server/request_tracker.h"
#include "server/worker_pool.h"

namespace graspd::server {
namespace {

// Server reflection for one ServerBuilder, on or off. Loading libgrpc++_reflection registers the
// plugin for every builder of the process (a static initializer), so this option makes sure
// there is exactly one reflection plugin when enabled and none when disabled.
class ReflectionOption final : public grpc::ServerBuilderOption {
 public:
  explicit ReflectionOption(bool enabled) : enabled_(enabled) {}
  void UpdateArguments(grpc::ChannelArguments* /*args*/) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    auto plugin = std::make_unique<grpc::reflection::ProtoServerReflectionPlugin>();
    const std::string name = plugin->name();
    plugins->erase(std::remove_if(plugins->begin(), plugins->end(),
                                  [&](const std::unique_ptr<grpc::ServerBuilderPlugin>& p) { return p->name() == name; }),
                   plugins->end());
    if (enabled_) plugins->push_back(std::move(plugin));
  }

 private:
  const bool enabled_;
};

// "HOST:PORT" with the port replaced by the bound one.
std::string BoundAddress(const std::string& listen, int port) {
  return absl::StrCat(listen.substr(0, listen.rfind(':')), ":", port);
}

}  // namespace

absl::StatusOr<std::unique_ptr<GraspServer>> GraspServer::Start(ServerOptions options,
                                                                 std::shared_ptr<const ModelRegistry> registry) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  std::unique_ptr<GraspServer> self(new GraspServer());
  self->options_ = std::move(options);
  self->registry_ = registry ? std::move(registry) : std::make_shared<EmptyModelRegistry>();
  self->tracker_ = std::make_unique<RequestTracker>();
  self->pool_ = std::make_unique<WorkerPool>(self->options_.ResolvedWorkerThreads(), self->options_.queue_capacity);
  if (self->options_.serve_planner) {
    // The feature tables (FPFH codebook, OpenCV's Lab tables) are built on first use: build
    // them now, before health says SERVING, so the first request that describes grasps does not
    // pay for them (measured: features stage 120-200 ms on the first request after start, 5-7 ms
    // after).
    const auto warm_start = std::chrono::steady_clock::now();
    grasp::WarmUpFeatureTables();
    spdlog::debug("feature tables ready in {:.1f} ms",
                  std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - warm_start).count());
    self->service_ = std::make_unique<GraspPlannerService>(self->options_, self->registry_, self->pool_.get(),
                                                           self->tracker_.get());
  }
  if (self->options_.serve_sim) {
    self->sim_service_ = std::make_unique<GripperSimService>(self->options_, self->pool_.get(), self->tracker_.get());
  }

  grpc::EnableDefaultHealthCheckService(true);  // process-wide switch read by BuildAndStart
  grpc::ServerBuilder builder;
  builder.AddListeningPort(self->options_.listen, grpc::InsecureServerCredentials(), &self->port_);
  // No SO_REUSEPORT: a second graspd on a busy port must fail, not silently share it.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.SetMaxReceiveMessageSize(static_cast<int>(self->options_.max_receive_message_bytes));
  if (self->service_) builder.RegisterService(self->service_.get());
  if (self->sim_service_) builder.RegisterService(self->sim_service_.get());
  builder.SetOption(std::make_unique<ReflectionOption>(self->options_.enable_reflection));
  self->server_ = builder.BuildAndStart();
  if (self->server_ == nullptr || self->port_ == 0) {
    self->pool_->Stop();
    self->shut_down_ = true;  // nothing to shut down in the destructor
    return absl::UnavailableError(absl::StrCat("cannot listen on '", self->options_.listen,
                                               "' (address in use or invalid?)"));
  }
  self->address_ = BoundAddress(self->options_.listen, self->port_);
  grpc::HealthCheckServiceInterface* health = self->server_->GetHealthCheckService();
  if (health != nullptr) {
    health->SetServingStatus("", true);
    if (self->service_) health->SetServingStatus(kGraspPlannerServiceName, true);
    if (self->sim_service_) health->SetServingStatus(kGripperSimServiceName, true);
  }
  spdlog::info("graspd listening on {} (services:{}{})", self->address_,
               self->service_ ? " grasp.v1.GraspPlanner" : "", self->sim_service_ ? " grasp.v1.GripperSim" : "");
  spdlog::info("workers={} queue_capacity={} max_receive_message_bytes={} max_points={} max_candidates={} "
               "max_grasps={} grippers={} tasks={}",
               self->pool_->num_threads(), self->pool_->queue_capacity(), self->options_.max_receive_message_bytes,
               self->options_.limits.max_points, self->options_.limits.max_candidates,
               self->options_.limits.max_grasps, self->options_.grippers.size(),
               self->registry_->ListTasks().size());
  return self;
}

GraspServer::~GraspServer() { Shutdown(absl::ZeroDuration()); }

void GraspServer::EnterDraining() {
  if (server_ == nullptr || tracker_->draining()) return;
  tracker_->StartDraining();
  if (grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService()) {
    health->SetServingStatus(false);  // every service, including ""
  }
  spdlog::info("graspd draining: health NOT_SERVING, {} request(s) in flight", tracker_->in_flight());
}

bool GraspServer::Shutdown(absl::Duration drain_timeout) {
  std::lock_guard<std::mutex> lock(shutdown_mu_);
  if (shut_down_) return drained_;
  EnterDraining();
  drained_ = tracker_->WaitIdle(drain_timeout);
  if (!drained_) {
    spdlog::warn("graspd drain timeout ({} s) with {} request(s) still in flight; cancelling them",
                 absl::ToDoubleSeconds(drain_timeout), tracker_->in_flight());
  }
  if (grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService()) health->Shutdown();
  // Everything we serve has finished (or is being cancelled); the deadline bounds how long
  // open streams (health Watch) may hold the server.
  server_->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(200));
  pool_->Stop();
  shut_down_ = true;
  spdlog::info("graspd stopped ({})", drained_ ? "all requests drained" : "drain timed out");
  return drained_;
}

int GraspServer::in_flight() const { return tracker_->in_flight(); }

}  // namespace graspd::server
