// The mutable state of a run: particles (structure of arrays), the contact
// list with its per-contact history, the feeder cursor, time and energy
// accounts. It is the only thing a checkpoint saves.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "impact_cycle.h"
#include "model.h"

namespace segfill {

// Candidate contacts within the Verlet skin, as a half list in CSR form: the
// partners of particle i are partner[row[i] .. row[i+1]) in ascending order;
// each pair appears once, in the row of its lower-index particle.
// Wall candidates likewise, one entry per (particle, wall) pair.
struct ContactList {
  std::vector<int32_t> row;      // size n + 1
  std::vector<int32_t> partner;  // the other particle of the pair
  // the particle whose row holds the pair (row[owner[k]] <= k < row[owner[k]
  // + 1]): the force stage runs over a block's pairs in one flat loop
  std::vector<int32_t> owner;
  std::vector<Vec3> tangential;  // Mindlin spring displacement, m (friction)
  std::vector<Vec3> rolling;     // EPSD spring moment, N m (EPSD only)
  // the impact cycle's state (engine/impact_cycle.h; impacts sub-cycled)
  std::vector<ImpactCycle> impact;
  // transposed index: the pairs in which particle j is the partner, in
  // ascending pair order, so forces gather in a fixed order
  std::vector<int32_t> partner_row;
  std::vector<int32_t> partner_pair;
  // wall candidates
  std::vector<int32_t> wall_row;
  std::vector<int32_t> wall;
  std::vector<Vec3> wall_tangential;
  std::vector<Vec3> wall_rolling;
  std::vector<ImpactCycle> wall_impact;
  // candidates per particle (pairs as either side, and walls): the rolling
  // limiter shares one step's stopping moment among them
  std::vector<int32_t> degree;
  // The energy ledger's record of the force stage's result per pair and per
  // wall candidate (engine/energy_ledger.h, LedgerRecord, in single precision, laid
  // out for the effects of the stage that wrote it; empty without the
  // ledger and after a rebuild): the next step books from it the second
  // half of the contact's dissipation (at the velocities of the next half
  // step), so it is state: a checkpoint keeps it.
  std::vector<std::byte> ledger_records;
  std::vector<std::byte> wall_ledger_records;
  // The force stage's record of each pair whose second particle lies in a
  // later block (engine/energy_ledger.h, ShareRecord; numbered by
  // Workspace::chunk_plan): that particle adds its share of the contact's
  // forces from it at the end of the same stage. Scratch, not state.
  std::vector<std::byte> share_records;
  double pending_booking_dt = 0.0;  // s, the weight of the half still to book
};

// Calls f on every array of the contact list (a ContactList, const or not)
// but the force stage's records, so that saving or measuring the list
// cannot miss one.
template <typename List, typename F>
void ForEachListArray(List& l, F&& f) {
  f(l.row), f(l.partner), f(l.owner), f(l.tangential), f(l.rolling), f(l.partner_row);
  f(l.partner_pair), f(l.wall_row), f(l.wall), f(l.wall_tangential), f(l.wall_rolling);
  f(l.degree), f(l.impact), f(l.wall_impact);
}

// Energy accounts, J, integrated over the run.
struct EnergyAccounts {
  double dissipated_damping = 0.0;
  double dissipated_friction = 0.0;
  double dissipated_rolling = 0.0;
  double injected = 0.0;  // kinetic + potential of particles at release
  // mechanical energy of the explicit particles at t = 0, with the elastic
  // energy of the contacts they start in (initial_elastic)
  double initial = 0.0;
  double initial_elastic = 0.0;
};

struct State {
  // particles; reordered by cell (near in space, near in memory) at
  // neighbour-list rebuilds of large beds (for cache locality), so identify them by id
  std::vector<Vec3> x, v, w;        // m, m/s, rad/s
  std::vector<Vec3> force, torque;  // N, N m, from the last force computation
  std::vector<double> radius, mass, inv_mass, inv_inertia;  // m, kg, 1/kg, 1/(kg m^2)
  std::vector<int32_t> material;
  std::vector<int64_t> id;

  ContactList contacts;
  std::vector<Vec3> x_at_build;  // positions when the contact list was built
  // m, how far each particle may move from there before the list is rebuilt
  // (engine/neighbor_search.h, ParticleHalfSkin)
  std::vector<double> half_skin;

  int64_t step = 0;
  double time = 0.0;               // s
  int64_t next_feed = 0;           // index into Model::feeder.column
  double feed_clock = 0.0;         // s the chute column has moved (it waits while blocked)
  double feed_blocked_time = 0.0;  // s of simulated time the outlet was blocked by the heap
  double rest_since = -1.0;        // s, start of the current at-rest period (-1: moving)
  double max_overlap_ratio = 0.0;  // largest overlap / smaller diameter seen
  int64_t neighbor_rebuilds = 0;
  double particle_steps = 0.0;  // sum over steps of the free particles
  double wall_time = 0.0;  // s of wall time the run took up to its last checkpoint (all segments)
  double next_snapshot_time = 0.0;  // s
  int32_t snapshot_index = 0;
  EnergyAccounts energy;

  size_t size() const { return x.size(); }

  // Calls f on every per-particle array (each indexed like x), so that
  // reordering the particles cannot miss one.
  template <typename F>
  void ForEachParticleArray(F&& f) {
    f(x), f(v), f(w), f(force), f(torque), f(x_at_build), f(half_skin);
    f(radius), f(mass), f(inv_mass), f(inv_inertia);
    f(material), f(id);
  }
};

}  // namespace segfill
