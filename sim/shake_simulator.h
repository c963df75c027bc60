#pragma once
// ShakeSimulator: the ODE shake test of grasp-quality-gp-classification §IV.A for one
// parallel-jaw grasp, repeated over N seeded, perturbed trials.
//
// Protocol (ShakeProtocol): approach along the grasp's approach axis from the pre-grasp stand-off,
// close to the grip force, lift against gravity, shake (linear and rotational, in the palm frame),
// settle. The object floats in place (no gravity, no table) until the lift starts, so no floor is
// needed: the test asks whether the hand holds the object, not whether it can pick it up from a
// support. A trial succeeds (kHeld) when both fingers touch the object at the end and the object's
// drift and rotation in the palm frame since the lift started are under SuccessCriteria.
//
// Determinism: trial i of a run is a pure function of (object, grasp, spec, options, i):
// its seed is SplitMix64(options.seed, i); it seeds both the perturbations (std::mt19937_64) and
// ODE's random stream (dRandSetSeed, used by QuickStep's constraint reordering). Bodies are
// rebuilt for every trial. Same inputs -> bit-identical results, on any thread.
//
// Threads: a ShakeSimulator is not thread-safe; use one per worker thread (it owns its ODE world,
// space and contact group), or call RunShakeTest, which makes one per call. Simulators on
// different threads run fully in parallel: ODE's one global random stream is made thread-local
// (internal/ode_runtime.h; if that is unavailable, the solver steps are serialised instead).
// Results never depend on the thread or on what other threads do. No-copy engine; movable.
//
// Cost (sim_bench, 1 ms step, 4 s protocol, 50 QuickStep iterations): ~70 ms of one core per held
// trial on a primitive, ~90 ms on a 2k-triangle mesh, 90-96 % of it in QuickStep; failing trials
// stop as soon as their outcome is decided.

#include <cstdint>
#include <functional>
#include <memory>

#include "absl/status/statusor.h"
#include "grasp/types.h"
#include "sim/prepared_object.h"
#include "sim/shake_options.h"
#include "sim/shake_result.h"
#include "sim/sim_object.h"

namespace graspd::sim {

class ShakeSimulator {
 public:
  ShakeSimulator();
  ~ShakeSimulator();
  ShakeSimulator(ShakeSimulator&&) noexcept;
  ShakeSimulator& operator=(ShakeSimulator&&) noexcept;
  ShakeSimulator(const ShakeSimulator&) = delete;
  ShakeSimulator& operator=(const ShakeSimulator&) = delete;

  /// Runs options.num_trials trials of `grasp` (in C) on `object` with gripper `spec`.
  /// INVALID_ARGUMENT for a bad object, grasp (NaN pose, width over spec.max_width_m), spec or
  /// options, with the offending value; CANCELLED if `cancelled` returns true (checked every
  /// 100 simulated steps).
  absl::StatusOr<ShakeResult> Run(const SimObject& object, const grasp::Grasp& grasp,
                                  const grasp::GripperSpec& spec, const ShakeOptions& options,
                                  const std::function<bool()>& cancelled = nullptr);

  /// Same on an object prepared once (PrepareObject) and reused for many grasps.
  absl::StatusOr<ShakeResult> Run(const PreparedObject& object, const grasp::Grasp& grasp,
                                  const grasp::GripperSpec& spec, const ShakeOptions& options,
                                  const std::function<bool()>& cancelled = nullptr);

  /// Trial `index` alone (what Run computes as trials[index]); lets callers spread the trials of
  /// one grasp over several simulators/threads with identical results.
  absl::StatusOr<TrialResult> RunTrial(const PreparedObject& object, const grasp::Grasp& grasp,
                                       const grasp::GripperSpec& spec, const ShakeOptions& options, int index,
                                       const std::function<bool()>& cancelled = nullptr);

  /// The seed of trial `index` of a run seeded with `seed`.
  static std::uint64_t TrialSeed(std::uint64_t seed, int index);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-shot form for a service handler: a fresh simulator (its own ODE world) for this call.
/// Safe to call from any number of threads at once.
absl::StatusOr<ShakeResult> RunShakeTest(const SimObject& object, const grasp::Grasp& grasp,
                                         const grasp::GripperSpec& spec, const ShakeOptions& options,
                                         const std::function<bool()>& cancelled = nullptr);

/// Checks grasp, spec and options together (what Run checks before simulating):
/// ValidateGrasp, ValidateGripperSpec, width <= spec.max_width_m, options.Validate(spec).
absl::Status ValidateShakeRequest(const grasp::Grasp& grasp, const grasp::GripperSpec& spec,
                                  const ShakeOptions& options);

}  // namespace graspd::sim
