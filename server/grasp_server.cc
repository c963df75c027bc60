#include "server/grasp_server.h"

#include <chrono>

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "server/grasp_planner_service.h"
#include "server/request_tracker.h"
#include "server/worker_pool.h"

namespace graspd::server {
namespace {

// Adds the reflection plugin to one ServerBuilder (rather than to every builder of the
// process, which InitProtoReflectionServerBuilderPlugin would do).
class ReflectionOption final : public grpc::ServerBuilderOption {
 public:
  void UpdateArguments(grpc::ChannelArguments* /*args*/) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    plugins->push_back(std::make_unique<grpc::reflection::ProtoServerReflectionPlugin>());
  }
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
  self->service_ = std::make_unique<GraspPlannerService>(self->options_, self->registry_, self->pool_.get(),
                                                         self->tracker_.get());

  grpc::EnableDefaultHealthCheckService(true);  // process-wide switch read by BuildAndStart
  grpc::ServerBuilder builder;
  builder.AddListeningPort(self->options_.listen, grpc::InsecureServerCredentials(), &self->port_);
  builder.SetMaxReceiveMessageSize(static_cast<int>(self->options_.max_receive_message_bytes));
  builder.RegisterService(self->service_.get());
  if (self->options_.enable_reflection) builder.SetOption(std::make_unique<ReflectionOption>());
  self->server_ = builder.BuildAndStart();
  if (self->server_ == nullptr || self->port_ == 0) {
    self->pool_->Stop();
    return absl::UnavailableError(absl::StrCat("cannot listen on '", self->options_.listen,
                                               "' (address in use or invalid?)"));
  }
  self->address_ = BoundAddress(self->options_.listen, self->port_);
  grpc::HealthCheckServiceInterface* health = self->server_->GetHealthCheckService();
  if (health != nullptr) {
    health->SetServingStatus("", true);
    health->SetServingStatus(kGraspPlannerServiceName, true);
  }
  spdlog::info("graspd listening on {}", self->address_);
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
  if (tracker_->draining()) return;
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
