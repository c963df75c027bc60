#pragma once
// Process-wide ODE setup and the one piece of global state ODE has: its random stream.
// Internal to sim/ (includes ODE).
//
// ODE 0.16's QuickStep reorders constraints with dRandInt(), whose state is one process-global
// 32-bit seed (dRandSetSeed). Two simulators stepping at once on two threads would interleave
// draws from it and lose bit-reproducibility. StepWorld() gives every caller a private stream,
// in one of two ways (chosen once per process, see RandomStreamIsThreadLocal()):
//  1. thread-local (preferred): sim/ defines its own `dRandInt` (a 32-bit LCG over a
//     thread_local state). libode.so calls dRandInt through its PLT, so the executable's
//     definition interposes ODE's (ELF symbol interposition). StepWorld loads the caller's seed
//     into the thread's state, steps, and stores it back: no lock, steps run in parallel.
//  2. fallback, if the interposition is not in effect (e.g. ODE linked statically or built with
//     -Bsymbolic): under a process-wide mutex, dRandSetSeed(seed), step, seed = dRandGetSeed().
//     Still deterministic and thread-safe, but the steps of different threads are serialised.
// Either way, a trial's result depends only on its own seed.

#include <cstdint>

#include <ode/ode.h>

namespace graspd::sim::internal {

/// dInitODE2 once per process, dAllocateODEDataForThread(dAllocateMaskAll) once per calling
/// thread (released at thread exit). Call before any other ODE function on a thread.
/// Also required for concurrent worlds: each world needs its own threading implementation
/// (OdeWorld below); ODE's default one is shared by all worlds and asserts
/// ("m_dependencies_count != 0" in ReleaseAJob) when two threads step at once.
void EnsureOdeReadyOnThisThread();

/// A world with its own self-threaded step implementation (see above). No-copy engine.
class OdeWorld {
 public:
  OdeWorld();
  ~OdeWorld();
  OdeWorld(const OdeWorld&) = delete;
  OdeWorld& operator=(const OdeWorld&) = delete;
  dWorldID id() const { return world_; }

 private:
  dThreadingImplementationID threading_ = nullptr;
  dWorldID world_ = nullptr;
};

/// dWorldQuickStep(world, dt) with ODE's random stream set to *seed_state and *seed_state
/// advanced afterwards. Thread-safe; lock-free when RandomStreamIsThreadLocal().
void StepWorld(dWorldID world, double dt, std::uint32_t* seed_state);

/// True if libode's calls to dRandInt reach sim/'s thread-local definition (checked once with
/// dlsym(RTLD_DEFAULT, "dRandInt")).
bool RandomStreamIsThreadLocal();

}  // namespace graspd::sim::internal
