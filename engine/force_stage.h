// The force stage of a step (Step's "forces" and closing "kick"): pair and
// wall contacts, gravity and the closing kick of velocity Verlet, with the
// opening kick and drift fused in chunk by chunk when the step allows it.
// It is compiled once per combination of the scene's effects (friction,
// rolling, the energy ledger); WithEffects maps the run-time Effects to
// those instances.
#pragma once

#include <cstdint>

#include "kick_drift.h"
#include "model.h"
#include "state.h"
#include "step.h"

namespace segfill::detail {

// What the force stage does besides the forces (ComputeForces).
struct ForceStageOptions {
  bool drift = false;        // the opening kick and drift first, chunk by chunk
  bool closing_kick = true;  // the closing kick (not for the initial forces)
};

// What it found: the first particle whose position (in its drift) or
// velocity (after its closing kick) is not finite, or -1; and, with the
// drift, what DriftSkin found.
struct ForceStageOutcome {
  int64_t bad_position = -1;
  int64_t bad_velocity = -1;
  DriftSkin skin;
  double max_acceleration2 = 0.0;  // m^2/s^4, the largest |F/m|^2 of the closing kick
};

// Calls visit.template operator()<kFriction, kRolling, kLedger>() for the
// effects e: the one place that maps run-time effects to the compiled stages.
template <bool kLedger, typename Visit>
auto WithForceEffects(const Effects& e, Visit&& visit) {
  switch (e.rolling) {
    case RollingKind::kNone:
      return e.friction ? visit.template operator()<true, RollingKind::kNone, kLedger>()
                        : visit.template operator()<false, RollingKind::kNone, kLedger>();
    case RollingKind::kPaper:
      return e.friction ? visit.template operator()<true, RollingKind::kPaper, kLedger>()
                        : visit.template operator()<false, RollingKind::kPaper, kLedger>();
    case RollingKind::kEpsd:
      break;
  }
  return e.friction ? visit.template operator()<true, RollingKind::kEpsd, kLedger>()
                    : visit.template operator()<false, RollingKind::kEpsd, kLedger>();
}

template <typename Visit>
auto WithEffects(const Effects& e, Visit&& visit) {
  return e.energy_ledger ? WithForceEffects<true>(e, visit) : WithForceEffects<false>(e, visit);
}

// The effects the force stage runs with: the scene's, or with
// Workspace::force_general friction and rolling (the paper's unless the
// scene's is EPSD) and the scene's energy ledger.
Effects EffectiveEffects(const Model& model, const Workspace& ws);

// The force stage for the effects EffectiveEffects gives (ComputeForces in
// engine/force_stage.cc): the forces, and with options.closing_kick the
// closing kick; with options.drift the opening kick and drift first.
ForceStageOutcome ComputeAllForces(const Model& model, State& s, Workspace& ws,
                                   const ForceStageOptions& options);

}  // namespace segfill::detail
