// The feed of a step (Step's "feed" stage): the chute's column moves down at
// the feed velocity and releases the particles whose centre passed its exit
// into the bed; and how a particle, explicit or fed, enters the state.
#pragma once

#include <cstdint>

#include "model.h"
#include "state.h"

namespace segfill::detail {

// m, the half skin of a particle at rest: half the scene's skin (a moving
// one gets more at a rebuild, ParticleHalfSkin).
inline double RestingHalfSkin(const Model& model) { return 0.5 * model.numerics.neighbor_skin; }

// Appends particle p with id to the state, its force gravity's and its half
// skin RestingHalfSkin's until the rebuild its arrival calls for.
void AppendParticle(const InitialParticle& p, const Model& model, int64_t id, State* s);

// True when the feed of a step that ends on clock (s) may release a chute
// particle although no particle passed its half skin: one is due and has
// waited its lag time (Feed).
bool ChuteMayRelease(const Model& model, const State& s, double clock);

// The feed of the step of length dt whose drift took a particle past its
// half skin when beyond_skin (the list is rebuilt anyway): releases the
// chute particles due, books their energy as injected, and moves the column
// on unless its outlet is blocked. True when it released a particle (the
// contact list must be rebuilt before the forces).
bool Feed(const Model& model, State* s, double dt, bool beyond_skin);

}  // namespace segfill::detail
