#include "sim/internal/ode_runtime.h"

#include <mutex>

namespace graspd::sim::internal {
namespace {

std::once_flag g_init_once;
std::mutex g_step_mutex;

struct ThreadData {
  ThreadData() { dAllocateODEDataForThread(dAllocateMaskAll); }
  ~ThreadData() { dCleanupODEAllDataForThread(); }
};

}  // namespace

void EnsureOdeReadyOnThisThread() {
  std::call_once(g_init_once, [] { dInitODE2(0); });
  thread_local ThreadData thread_data;
  (void)thread_data;
}

void StepWorld(dWorldID world, double dt, std::uint32_t* seed_state) {
  std::lock_guard<std::mutex> lock(g_step_mutex);
  dRandSetSeed(*seed_state);
  dWorldQuickStep(world, dt);
  *seed_state = static_cast<std::uint32_t>(dRandGetSeed());
}

}  // namespace graspd::sim::internal
