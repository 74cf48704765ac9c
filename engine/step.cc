// The step's driver: the stages of engine/step.h in order. Each stage's code
// lies in the file of its name: kick_drift, feed, contact_rebuild
// (neighbours), force_stage (forces and the closing kick; its parts in
// chunk_plan, block_contacts, contact_batcher and energy_ledger), health;
// the energy measures in energy_measures.
#include "step.h"

#include <cstddef>
#include <cstdint>
#include <optional>

#include "energy_measures.h"
#include "feed.h"
#include "force_stage.h"
#include "health.h"
#include "kick_drift.h"

namespace segfill {

void InitializeState(const Model& model, State* state, Workspace* ws) {
  *state = State();
  // every particle the run will have: no doubling while the chute feeds
  const size_t capacity = model.particles.size() + model.feeder.column.size();
  state->ForEachParticleArray([&](auto& array) { array.reserve(capacity); });
  for (size_t i = 0; i < model.particles.size(); ++i) {
    detail::AppendParticle(model.particles[i], model, static_cast<int64_t>(i), state);
    state->energy.initial += detail::MechanicalEnergy(model, *state, i);
  }
  state->next_snapshot_time = 0.0;
  RebuildContacts(model, state, *ws);
  state->neighbor_rebuilds = 0;
  // a start in contact holds elastic energy the balance must count in
  state->energy.initial_elastic = MeasureEnergy(model, *state).elastic;
  state->energy.initial += state->energy.initial_elastic;
  // the first kick applies these forces over half a step only
  detail::ComputeAllForces(model, *state, *ws, {.closing_kick = false});
}

std::optional<HealthError> Step(const Model& model, State* state, Workspace* ws) {
  State& s = *state;
  const double dt = model.numerics.time_step;

  // kick and drift: in the force stage, chunk by chunk, when the last
  // step's drift found that none will take a particle past its half skin
  // (DriftSkin) and no chute particle can be released (neither calls for a
  // rebuild before the forces), else here
  const bool fused = ws->fuse_drift && ws->next_drift_within_skin == s.step &&
                     ws->next_drift_state == &s &&
                     !detail::ChuteMayRelease(model, s, s.feed_clock + dt);
  detail::DriftSkin skin;
  int64_t bad = -1;
  if (!fused) {
    const bool rotation = detail::EffectiveEffects(model, *ws).rotation();
    detail::KickAndDriftAll(s, *ws, dt, rotation, &skin, &bad);
  }
  const int64_t this_step = s.step + 1;
  s.time = static_cast<double>(this_step) * dt;
  if (bad >= 0) return detail::PositionError(s, bad, this_step);

  // feed
  const bool released = detail::Feed(model, &s, dt, skin.beyond);

  // neighbours
  const bool rebuild = released || skin.beyond;
  if (rebuild) RebuildContacts(model, &s, *ws);

  // forces and the closing kick
  const detail::ForceStageOutcome outcome =
      detail::ComputeAllForces(model, s, *ws, {.drift = fused, .closing_kick = true});
  ++s.step;
  s.particle_steps += static_cast<double>(s.size());
  // the next step drifts in its force stage when no particle can pass its
  // half skin in it (NextDriftStaysWithinSkin) and the list is not new (its
  // skins are); a drift in the force stage that took one past (the state
  // was changed between steps: the step ran on a list a step too old)
  // leaves the next step to rebuild
  if (fused) {
    skin = outcome.skin;
    ++ws->drifts_in_force_stage;
  }
  if (fused && skin.beyond) ++ws->late_rebuilds;
  ws->next_drift_within_skin =
      !rebuild && detail::NextDriftStaysWithinSkin(skin, outcome.max_acceleration2, dt) ? s.step
                                                                                        : -1;
  ws->next_drift_state = &s;

  // health
  if (outcome.bad_position >= 0) return detail::PositionError(s, outcome.bad_position, s.step);
  if (outcome.bad_velocity >= 0) return detail::VelocityError(s, outcome.bad_velocity);
  if (s.max_overlap_ratio > kOverlapAbortRatio) return detail::OverlapError(model, s);
  return std::nullopt;
}

}  // namespace segfill
