// Contact candidates: a multi-level cell grid (one level per factor two in
// reach, a particle's radius plus its half skin) so that a 10:1 size ratio
// does not make small particles scan cells sized for the largest. Each
// particle queries only its own level and the coarser ones, 27 cells each.
// Candidate pairs are within r_i + r_j + h_i + h_j, h being each particle's
// half skin: no pair can touch before one of its particles has moved
// farther than its half skin from where the list was built.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "state.h"

namespace segfill {

// Which per-contact history a scene needs (the rest is not allocated).
struct HistoryKinds {
  bool tangential = true;  // Mindlin spring (friction)
  bool rolling = true;     // EPSD rolling spring
  bool impact = true;      // the impact cycle's state (engine/impact_cycle.h)
};

// Builds the half list and the wall candidates of the particles in x (m) with
// radii r (m) and half skins h (m): pairs within r_i + r_j + h_i + h_j, walls
// within r_i + 2 h_i. Each pair is listed once, in the row of its
// lower-index particle; rows are sorted.
// History fields are sized and zeroed; use CarryHistory to keep what the old
// list had.
void BuildContactList(const std::vector<Vec3>& x, const std::vector<double>& radius,
                      const std::vector<double>& half_skin, const std::vector<WallPlane>& walls,
                      int threads, const HistoryKinds& kinds, ContactList* list);
// The same with one skin (m) for every particle: half skins of skin / 2.
void BuildContactList(const std::vector<Vec3>& x, const std::vector<double>& radius,
                      const std::vector<WallPlane>& walls, double skin, int threads,
                      const HistoryKinds& kinds, ContactList* list);

// The non-zero history of a contact list, keyed by particle indices (and wall
// index), so that the list itself can be freed before the next one is built.
struct SavedHistory {
  template <typename Value>
  struct EntryOf {
    int32_t particle;  // index in the (renumbered) particle order
    int32_t other;     // the pair's other particle, or the wall
    Value value;
  };
  using Entry = EntryOf<Vec3>;
  // a contact on the explicit law, whose cycle is kExplicitCycle
  struct Key {
    int32_t particle;
    int32_t other;
  };
  std::vector<Entry> tangential, rolling, wall_tangential, wall_rolling;
  // the impact cycles under way, and the keys of the contacts past theirs
  // (most of a bed's: 8 B each instead of 24)
  std::vector<EntryOf<ImpactCycle>> impact, wall_impact;
  std::vector<Key> explicit_impact, wall_explicit_impact;
};

// Saves list's non-zero history into saved (its capacity is kept, so a run
// rebuilding every few steps allocates nothing here once it has grown);
// old_to_new renumbers the particles (they were reordered), nullptr keeps
// their indices. threads share the rows out; saved does not depend on their
// number.
void SaveHistory(const ContactList& list, const std::vector<int32_t>* old_to_new, int threads,
                 SavedHistory* saved);

// Puts saved history into the contacts of list that still exist. A history
// vector is seen from its row's particle, so a pair the new list lists under
// its other particle gets the negated vector (an impact cycle, not a vector,
// stays as it is). threads share the entries out.
void RestoreHistory(const SavedHistory& saved, int threads, ContactList* list);

// Copies the tangential and rolling history of every pair and wall contact
// present in both lists from old_list into new_list. old_to_new renumbers the
// old list's particles (the particles were reordered); nullptr: same order.
void CarryHistory(const ContactList& old_list, const std::vector<int32_t>* old_to_new,
                  ContactList* new_list);

// Steps that a particle moving at a rebuild is given before its own motion
// (at its speed then, and falling freely) would need the next one. On the
// first 3 s of the paper's draft glass filling 20 left 6,699 rebuilds, 60
// 2,483, 150 1,578 and 400 1,108, and 60 ran fastest: wider skins list
// ever more candidates for the fast particles (bench/RESULTS.md).
inline constexpr double kStepsPerParticleSkin = 60.0;

// The half skin of a particle at a rebuild, m: the distance it covers in
// kStepsPerParticleSkin steps of dt (s) at speed (m/s) under gravity g
// (m/s^2), at least floor (m, half the scene's skin) and at most cap (m).
// A filling's falling stream then no longer rebuilds the whole bed every few
// steps; it only lists more candidates for its own few particles.
double ParticleHalfSkin(double floor, double speed, double g, double dt, double cap);

// The O(N^2) reference: every pair (i < j) within r_i + r_j + h_i + h_j.
std::vector<std::pair<int, int>> BruteForcePairs(const std::vector<Vec3>& x,
                                                 const std::vector<double>& radius,
                                                 const std::vector<double>& half_skin);

// Signed distance of a point to a wall plane, m (positive on the particle side).
inline double WallDistance(const WallPlane& wall, const Vec3& p) {
  return (p - wall.point).dot(wall.normal);
}

}  // namespace segfill
