// The neighbours stage of a step: the contact list rebuilt around the
// particles' positions, after the particles are reordered by cell in large
// beds.
#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "energy_ledger.h"
#include "feed.h"
#include "neighbor_search.h"
#include "refill.h"
#include "step.h"

namespace segfill {

namespace {

// Reorders the particles by cell, over cells of the smallest diameter, in
// lexicographic order with the bed's longest axis slowest and its shortest
// fastest, so that particles near in space are near in memory: a pair's
// partners lie within a few layers of cells of each other, a window of a few
// thousand particles at most, which stays in the core's cache as the force
// stage sweeps the rows. A Morton curve keeps most pairs closer but sends
// some across the bed at its coarse boundaries: in paired runs the 20k bed
// runs 1.04-1.14x and the 200k bed 0.95-1.16x as fast in cell order
// (bench/RESULTS.md, "Engine yardstick: settled bed"). The threads sort a
// share of the keys each and merge them, then permute an array each. Leaves
// old index -> new index in ws->old_to_new (empty when the order did not
// change).
void ReorderSpatially(State* s, Workspace* ws) {
  ws->old_to_new.clear();
  const size_t n = s->size();
  Vec3 lo = s->x[0], hi = s->x[0];
  double d_min = 2.0 * s->radius[0];
  for (size_t i = 1; i < n; ++i) {
    lo = lo.cwiseMin(s->x[i]);
    hi = hi.cwiseMax(s->x[i]);
    d_min = std::min(d_min, 2.0 * s->radius[i]);
  }
  // at most 2^21 cells per axis, so a key fits 63 bits; a stray particle
  // far out coarsens the cells
  constexpr double kCellsPerAxis = 2097151.0;
  const double cell = std::max(d_min, (hi - lo).maxCoeff() / kCellsPerAxis);
  const Vec3 span = (hi - lo) / cell;  // cells per axis, less one
  int slow = 0, fast = 0;
  span.maxCoeff(&slow);
  span.minCoeff(&fast);
  if (fast == slow) fast = (slow + 1) % 3;  // a cube
  const int mid = 3 - slow - fast;
  const auto cells = [&](int axis) { return static_cast<uint64_t>(span[axis]) + 1; };
  const uint64_t n_mid = cells(mid), n_fast = cells(fast);
  std::vector<std::pair<uint64_t, int32_t>>& keyed = ws->cell_keys;
  ResizeForRefill(&keyed, n);
  // the keys are unique (each holds its index), so the sorted order is the
  // same for any split of the sort among the threads
  const int threads = std::max(1, ws->threads);
  std::vector<size_t> part(static_cast<size_t>(threads) + 1);
  for (size_t t = 0; t < part.size(); ++t) part[t] = n * t / static_cast<size_t>(threads);
  const auto at = [&](size_t t) { return keyed.begin() + static_cast<std::ptrdiff_t>(part[t]); };
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int t = 0; t < threads; ++t) {
    for (size_t i = part[static_cast<size_t>(t)]; i < part[static_cast<size_t>(t) + 1]; ++i) {
      const Vec3 c = (s->x[i] - lo) / cell;
      const auto on = [&](int axis) { return static_cast<uint64_t>(c[axis]); };
      keyed[i] = {(on(slow) * n_mid + on(mid)) * n_fast + on(fast), static_cast<int32_t>(i)};
    }
    std::sort(at(static_cast<size_t>(t)), at(static_cast<size_t>(t) + 1));
  }
  for (size_t t = 1; t < static_cast<size_t>(threads); ++t)
    std::inplace_merge(at(0), at(t), at(t + 1));
  bool unchanged = true;
  for (size_t k = 0; k < n && unchanged; ++k)
    unchanged = keyed[k].second == static_cast<int32_t>(k);
  if (unchanged) return;
  ResizeForRefill(&ws->old_to_new, n);
  for (size_t k = 0; k < n; ++k)
    ws->old_to_new[static_cast<size_t>(keyed[k].second)] = static_cast<int32_t>(k);
#pragma omp parallel num_threads(threads)
  {
    // array[k] = old array[keyed[k].second], in place: each cycle of the
    // permutation is walked once, one element held aside (no second
    // array); the arrays are dealt out to the threads in turn
    const int thread = omp_get_thread_num(), team = omp_get_num_threads();
    std::vector<bool> placed;
    int array_index = 0;
    s->ForEachParticleArray([&](auto& array) {
      if (array_index++ % team != thread) return;
      placed.assign(n, false);
      for (size_t start = 0; start < n; ++start) {
        if (placed[start]) continue;
        auto held = array[start];
        size_t k = start;
        for (;;) {
          placed[k] = true;
          const auto from = static_cast<size_t>(keyed[k].second);
          if (from == start) break;
          array[k] = array[from];
          k = from;
        }
        array[k] = held;
      }
    });
  }
}

}  // namespace

void RebuildContacts(const Model& model, State* s, Workspace& ws) {
  // the old list's pending dissipation, at the velocities of this half step
  // (as the next contact stage would have booked it); the new list's records
  // start at zero
  detail::PendingDissipation(model, *s, ws).BookInto(&s->energy);
  s->contacts.ledger_records.clear();
  s->contacts.wall_ledger_records.clear();
  if (s->size() >= std::max<size_t>(1, ws.spatial_sort_min_particles)) {
    ReorderSpatially(s, &ws);
  } else {
    ws.old_to_new.clear();  // order kept
  }
  // keep only the history, then build the new list into the old one's
  // arrays: the two lists never coexist (memory)
  SaveHistory(s->contacts, ws.old_to_new.empty() ? nullptr : &ws.old_to_new, ws.threads,
              &ws.saved_history);
  HistoryKinds kinds;
  kinds.tangential = model.effects.friction || ws.force_general;
  kinds.rolling = model.effects.rolling == RollingKind::kEpsd;
  kinds.impact = model.numerics.sub_cycle_impacts;
  // each particle's half skin from its speed now: a fast one (a filling's
  // falling stream) gets a wider one, so that it does not rebuild the bed
  // every few steps
  const double floor = detail::RestingHalfSkin(model), g = model.gravity.norm();
  for (size_t i = 0; i < s->size(); ++i) {
    s->half_skin[i] = ws.particle_skins ? ParticleHalfSkin(floor, s->v[i].norm(), g,
                                                           model.numerics.time_step, model.d_max)
                                        : floor;
  }
  BuildContactList(s->x, s->radius, s->half_skin, model.walls, ws.threads, kinds, &s->contacts);
  RestoreHistory(ws.saved_history, ws.threads, &s->contacts);
  s->x_at_build = s->x;
  ++s->neighbor_rebuilds;
  ws.next_drift_within_skin = -1;  // the skins changed: the next drift checks
  ws.chunk_plan.rebuilds = -1;     // a new list
}

}  // namespace segfill
