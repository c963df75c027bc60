#include "sim/internal/ode_runtime.h"

#include <dlfcn.h>

#include <mutex>

namespace {

// State of this thread's ODE random stream (see ode_runtime.h, way 1).
thread_local std::uint32_t t_rand_state = 0;

}  // namespace

// Interposes libode's dRandInt (declared in <ode/misc.h>): uniform integer in [0, n).
// state' = 1664525 state + 1013904223 (mod 2^32) (Numerical Recipes LCG); the result takes the
// high bits, r = floor(state' n / 2^32), because an LCG's low bits have short periods.
extern "C" __attribute__((visibility("default"))) int dRandInt(int n) {
  t_rand_state = 1664525u * t_rand_state + 1013904223u;
  if (n <= 1) return 0;
  return static_cast<int>((static_cast<std::uint64_t>(t_rand_state) * static_cast<std::uint64_t>(n)) >> 32);
}

namespace graspd::sim::internal {
namespace {

std::once_flag g_init_once;
std::mutex g_step_mutex;
bool g_thread_local_stream = false;

// dInitODE2(0) uses automatic tracking of per-thread data: ODE releases it itself
// (dCleanupODEAllDataForThread is only allowed with dInitFlagManualThreadCleanup).
struct ThreadData {
  ThreadData() { dAllocateODEDataForThread(dAllocateMaskAll); }
};

}  // namespace

void EnsureOdeReadyOnThisThread() {
  std::call_once(g_init_once, [] {
    dInitODE2(0);
    // The global lookup scope resolves "dRandInt" to our definition iff libode's PLT does.
    int (*ours)(int) = &dRandInt;
    g_thread_local_stream = dlsym(RTLD_DEFAULT, "dRandInt") == reinterpret_cast<void*>(ours);
  });
  thread_local ThreadData thread_data;
  (void)thread_data;
}

OdeWorld::OdeWorld() {
  EnsureOdeReadyOnThisThread();
  world_ = dWorldCreate();
  threading_ = dThreadingAllocateSelfThreadedImplementation();
  dWorldSetStepThreadingImplementation(world_, dThreadingImplementationGetFunctions(threading_), threading_);
}

OdeWorld::~OdeWorld() {
  EnsureOdeReadyOnThisThread();
  dWorldSetStepThreadingImplementation(world_, nullptr, nullptr);
  dWorldDestroy(world_);
  dThreadingFreeImplementation(threading_);
}

bool RandomStreamIsThreadLocal() {
  EnsureOdeReadyOnThisThread();
  return g_thread_local_stream;
}

void StepWorld(dWorldID world, double dt, std::uint32_t* seed_state) {
  if (g_thread_local_stream) {
    t_rand_state = *seed_state;
    dWorldQuickStep(world, dt);
    *seed_state = t_rand_state;
    return;
  }
  std::lock_guard<std::mutex> lock(g_step_mutex);
  dRandSetSeed(*seed_state);
  dWorldQuickStep(world, dt);
  *seed_state = static_cast<std::uint32_t>(dRandGetSeed());
}

}  // namespace graspd::sim::internal
