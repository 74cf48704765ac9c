#include "feed.h"

#include <cmath>
#include <cstddef>
#include <numbers>

#include "energy_measures.h"
#include "step.h"

namespace segfill::detail {

namespace {

// True when a chute particle about to be released at p would overlap a free
// particle (only those within d_max of it in height can).
bool OutletBlocked(const InitialParticle& p, double d_max, const State& s) {
  const double r = 0.5 * p.diameter;
  for (size_t j = 0; j < s.size(); ++j) {
    if (std::abs(s.x[j].z() - p.position.z()) >= d_max) continue;
    const double reach = r + s.radius[j];
    if ((s.x[j] - p.position).squaredNorm() < reach * reach) return true;
  }
  return false;
}

// s, how long a chute particle due for release may wait in the column
// (kReleaseLag d_min at the feed velocity).
double ReleaseLagTime(const Model& model) {
  const double u = model.feeder.feed_velocity;  // m/s
  return u > 0.0 ? kReleaseLag * model.d_min / u : 0.0;
}

}  // namespace

void AppendParticle(const InitialParticle& p, const Model& model, int64_t id, State* s) {
  const MaterialProperties& mat = model.materials[static_cast<size_t>(p.material)];
  const double r = 0.5 * p.diameter;
  const double mass = mat.density * std::numbers::pi / 6.0 * p.diameter * p.diameter * p.diameter;
  s->x.push_back(p.position);
  s->v.push_back(p.velocity);
  s->w.push_back(p.angular_velocity);
  s->force.push_back(mass * model.gravity);
  s->torque.push_back(Vec3::Zero());
  s->radius.push_back(r);
  s->mass.push_back(mass);
  s->inv_mass.push_back(1.0 / mass);
  s->inv_inertia.push_back(1.0 / (0.4 * mass * r * r));
  s->material.push_back(p.material);
  s->id.push_back(id);
  s->x_at_build.push_back(p.position);
  s->half_skin.push_back(RestingHalfSkin(model));  // until the rebuild it calls for
}

bool ChuteMayRelease(const Model& model, const State& s, double clock) {
  const Feeder& feeder = model.feeder;
  if (s.next_feed >= static_cast<int64_t>(feeder.column.size())) return false;
  const double due = feeder.release_time[static_cast<size_t>(s.next_feed)];  // s
  return due <= clock && clock - due >= ReleaseLagTime(model);
}

// The column moves down at the feed velocity while its outlet is free; a
// heap grown up to the exit blocks it (the column waits, as a real chute
// stops discharging), so no particle is released into another. A particle
// that passed the exit waits in the column, moving with it, until the list
// is rebuilt anyway or the column has carried it kReleaseLag d_min past the
// exit (a rebuild per released particle would be most of a filling's
// rebuilds: bench/RESULTS.md, "Neighbour-list rebuilds in a filling"); then
// every particle past the exit is released at once.
bool Feed(const Model& model, State* state, double dt, bool beyond_skin) {
  State& s = *state;
  bool released = false;
  const Feeder& feeder = model.feeder;
  if (s.next_feed < static_cast<int64_t>(feeder.column.size())) {
    const double clock = s.feed_clock + dt;
    const double lag_time = ReleaseLagTime(model);
    bool blocked = false;
    while (s.next_feed < static_cast<int64_t>(feeder.column.size()) &&
           feeder.release_time[static_cast<size_t>(s.next_feed)] <= clock) {
      const double waited = clock - feeder.release_time[static_cast<size_t>(s.next_feed)];  // s
      if (!beyond_skin && !released && waited < lag_time) break;
      InitialParticle p = feeder.column[static_cast<size_t>(s.next_feed)];
      p.position.z() -= feeder.feed_velocity * clock;
      if (OutletBlocked(p, model.d_max, s)) {
        blocked = true;
        break;
      }
      AppendParticle(p, model, static_cast<int64_t>(model.particles.size()) + s.next_feed, &s);
      s.energy.injected += MechanicalEnergy(model, s, s.size() - 1);
      ++s.next_feed;
      released = true;
    }
    if (blocked) {
      s.feed_blocked_time += dt;
    } else {
      s.feed_clock = clock;
    }
  }
  return released;
}

}  // namespace segfill::detail
