#include "sim/shake_result.h"

namespace graspd::sim {

std::string_view TrialOutcomeName(TrialOutcome outcome) {
  switch (outcome) {
    case TrialOutcome::kHeld: return "held";
    case TrialOutcome::kSlippedInLift: return "slipped_in_lift";
    case TrialOutcome::kDroppedInShake: return "dropped_in_shake";
    case TrialOutcome::kSlippedInShake: return "slipped_in_shake";
    case TrialOutcome::kCollidedOnApproach: return "collided_on_approach";
    case TrialOutcome::kDidNotClose: return "did_not_close";
    case TrialOutcome::kUnstable: return "unstable";
  }
  return "unknown";
}

int ShakeResult::CountOutcome(TrialOutcome outcome) const {
  int n = 0;
  for (const auto& t : trials) n += (t.outcome == outcome) ? 1 : 0;
  return n;
}

}  // namespace graspd::sim
