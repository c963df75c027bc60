#pragma once
// Process-wide ODE setup and the one piece of global state ODE has: its random seed.
// Internal to sim/ (includes ODE).
//
// ODE 0.16's QuickStep reorders constraints with dRandInt(), whose seed is one process-global
// 32-bit LCG state. Two simulators stepping at once on two threads would interleave draws from
// it and lose bit-reproducibility. StepWorld() therefore gives every caller a private stream:
// under a process-wide mutex it loads the caller's seed, steps, and stores the advanced seed back.
// Collision detection (the other large cost) runs outside the lock.

#include <cstdint>

#include <ode/ode.h>

namespace graspd::sim::internal {

/// dInitODE2 once per process, dAllocateODEDataForThread(dAllocateMaskAll) once per calling
/// thread (released at thread exit). Call before any other ODE function on a thread.
void EnsureOdeReadyOnThisThread();

/// dWorldQuickStep(world, dt) with ODE's random stream set to *seed_state and *seed_state
/// advanced afterwards. Serialised across threads.
void StepWorld(dWorldID world, double dt, std::uint32_t* seed_state);

}  // namespace graspd::sim::internal
