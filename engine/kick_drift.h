// The opening kick and drift of velocity Verlet (Step's first stage):
// v += dt/2 F/m, w += dt/2 T/I, x += dt v, and what the drift found of the
// particles' half skins. The force stage runs the same per-particle
// operation chunk by chunk (engine/force_stage.cc), so it is inline here.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "inline_ops.h"
#include "state.h"
#include "step.h"

namespace segfill::detail {

// What the drift of a step found of the particles' half skins: whether one
// lies farther than its half skin from where the contact list was built
// (the list may miss its contacts: rebuild before the forces), and the
// least slack, m, any particle would have left after a second drift of the
// same length. The next drift differs from this one by dt^2 F/m (F the
// force the step computes, NextDriftStaysWithinSkin), so a slack larger
// than that for every particle means no particle passes its half skin in
// the next drift: it can run in the force stage.
struct DriftSkin {
  bool beyond = false;
  double slack = std::numeric_limits<double>::infinity();  // m
  // particle i, now at x with velocity v
  [[gnu::always_inline]] void Check(const State& s, size_t i, const Vec3& x, const Vec3& v,
                                    double dt) {
    const Vec3 moved = x - s.x_at_build[i];
    Vec3 ahead = moved;
    AddScaled(dt, v, &ahead);
    const double h = s.half_skin[i];  // m
    beyond = beyond || moved.squaredNorm() > h * h;
    // h - a = (h^2 - a^2) / (h + a) >= (h^2 - a^2) / (2 h): a lower bound
    // without a square root
    slack = std::min(slack, (h * h - ahead.squaredNorm()) * (0.5 / h));
  }
  void operator|=(const DriftSkin& o) {
    beyond = beyond || o.beyond;
    slack = std::min(slack, o.slack);
  }
};

// The opening kick of velocity Verlet and the drift of particle i:
// v += dt/2 F/m (w += dt/2 T/I with rotation), x += dt v; a position or spin
// not finite keeps the first such particle in *bad, and skin what the half
// skins say. The new values are kept in locals and stored once: read back
// from the arrays just after their components are stored one by one, they
// wait for the stores (a vector load is not forwarded from them).
[[gnu::always_inline]] inline void KickAndDrift(State& s, size_t i, double dt, bool rotation,
                                                DriftSkin* skin, int64_t* bad) {
  Vec3 v = s.v[i], w = s.w[i], x = s.x[i];
  AddScaled(0.5 * dt * s.inv_mass[i], s.force[i], &v);
  if (rotation) AddScaled(0.5 * dt * s.inv_inertia[i], s.torque[i], &w);
  AddScaled(dt, v, &x);
  s.v[i] = v, s.x[i] = x;
  if (rotation) s.w[i] = w;
  if (!BothFinite(x, w)) KeepFirst(i, bad);
  skin->Check(s, i, x, v, dt);
}

// The kick and drift of every particle in a pass of its own, each thread on
// the particles of its blocks in the last force stage (ThreadParticles):
// *skin takes what the drift found, *bad the first particle whose position
// or spin is not finite (-1: none).
void KickAndDriftAll(State& s, const Workspace& ws, double dt, bool rotation, DriftSkin* skin,
                     int64_t* bad);

// True when a drift whose DriftSkin is skin, followed by a force stage whose
// largest |F/m|^2 is max_acceleration2, leaves every particle within its
// half skin after the next drift (whose displacements differ from this
// one's by dt^2 F/m; 1 pm covers the rounding).
bool NextDriftStaysWithinSkin(const DriftSkin& skin, double max_acceleration2, double dt);

}  // namespace segfill::detail
