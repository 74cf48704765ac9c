// One time step of the DEM: velocity Verlet with the stages
//   kick_drift  -> v += dt/2 a, w += dt/2 alpha, x += dt v
//   feed        -> release chute particles whose centre passed the exit
//   neighbours  -> rebuild the contact list when a particle moved its half skin
//   forces      -> pair and wall contacts (Hertz-Mindlin, rolling), gravity
//   kick        -> v += dt/2 a, w += dt/2 alpha
//   health      -> NaN/Inf and excessive overlap stop the run as data
// The force stage is specialised at compile time on the scene's Effects.
// While no particle is about to pass its half skin and the chute releases
// none, the first kick and drift run inside the force stage, chunk by chunk
// just ahead of the contacts that read them, and each chunk's closing kick
// right after the last contact that writes it: the same operations in the
// same order as the stages one after the other, in one sweep over memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "model.h"
#include "neighbor_search.h"
#include "state.h"

namespace segfill {

namespace detail {
class TraceCapture;  // engine/trace.h
}

// A numerical failure: which step, which particle, which quantity.
struct HealthError {
  std::string code;  // "diverged" or "overlap"
  std::string message;
  int64_t step = 0;
  int64_t particle = -1;  // particle id
  std::string quantity;
};

// Particle counts from which the state is reordered by cell at each
// neighbour-list rebuild: two force-stage blocks (chunk_plan.h's kBlock).
// From there the threads share the bed out by blocks of consecutive
// particles, and a block's partners should lie in it or next to it: a
// filling's particles enter in the order of their release, and unsorted,
// a heap's neighbours lie in many blocks, drifted and summed by the other
// thread (at 3,000 particles of the paper's filling two threads ran 1.26x
// one unsorted, 1.57x sorted). Beyond a few thousand particles the arrays
// also outgrow the core's L2 cache, where scattered partners cost one
// thread too.
constexpr size_t kSpatialSortMinParticles = 512;

// Bytes of the force stage's arrays (particles, candidates, springs and
// records) from which its contact stage prefetches the partners of the
// candidates ahead: there the partners' cache lines mostly come from memory
// (the ledger's records are prefetched on every bed: block_contacts.h).
// On the Zen 5 host prefetching moves the 20k yardstick bed with the energy
// ledger (about 9 MiB) and the 40k bed (19 MiB) by less than 1 % either way,
// slows the 20k bed without the ledger (about 5 MiB) by 1-12 % and speeds up
// the 200k bed by 3-5 % (bench/RESULTS.md, "Engine yardstick: settled bed").
constexpr size_t kPrefetchMinBytes = size_t{16} << 20;

// The force stage's chunks of 256 particles (engine/chunk_plan.h, kBlock) for one
// contact list: per chunk, the last chunk its rows' pairs reach (the chunks
// to drift before its rows run) and the first chunk whose rows list a pair
// with one of its particles (the rows to wait for before its gather). Made
// at the list's first force stage; list, pairs and rebuilds say which list.
struct ChunkPlan {
  std::vector<uint32_t> drift_through;
  std::vector<uint32_t> gather_after;
  // per pair candidate, the index of its share record
  // (ContactList::share_records) when its second particle lies in a later
  // block of the force stage (ForceBlockSize), else -1; share_records, how
  // many have one
  std::vector<int32_t> record_slot;
  size_t share_records = 0;
  const int32_t* list = nullptr;
  size_t pairs = 0;
  int64_t rebuilds = -1;
};

// What the stages need besides the State: the rebuild's scratch, which keeps
// its storage from one rebuild to the next, as the contact list does
// (engine/refill.h), and how to run.
struct Workspace {
  SavedHistory saved_history;
  std::vector<std::pair<uint64_t, int32_t>> cell_keys;  // (key, old index)
  std::vector<int32_t> old_to_new;                      // empty: order unchanged
  int threads = 1;
  // testing: run the general (all effects) force stage regardless of Effects
  bool force_general = false;
  // reorder the particles spatially from this many on (tests lower it)
  size_t spatial_sort_min_particles = kSpatialSortMinParticles;
  // prefetch the partners from this footprint on (tests lower it)
  size_t prefetch_min_bytes = kPrefetchMinBytes;
  // each particle's half skin from its speed at a rebuild (ParticleHalfSkin);
  // false: half the scene's skin for every particle (tests)
  bool particle_skins = true;
  // the force stage's seconds per block of particles, smoothed over steps:
  // how its blocks are shared among the threads (none of the results
  // depends on it)
  std::vector<double> block_seconds;
  // blocks of the force stage a thread took from another's share, since the
  // workspace was made (BlockQueues): how often the team rebalanced
  int64_t blocks_taken_from_others = 0;
  // thread t's particles in the last force stage, [thread_begin[t],
  // thread_begin[t + 1]): the next kick and drift gives it the same ones
  std::vector<size_t> thread_begin;
  // with the energy ledger, per pair candidate: 1 while its record acts
  // (the pair touched in the last force stage), so that the contact stage
  // finds the pairs that parted without reading every record; zeros for a
  // fresh list, taken from the records for a run resumed from a checkpoint
  std::vector<uint8_t> touched;
  // per thread, the force stage's scratch: the touching pair candidates of
  // the kBlock rows it works on, then the apart ones, then (with the energy
  // ledger) the ones that parted in this step; sized for a block's fullest
  // kBlock rows
  std::vector<std::vector<int32_t>> sorted_candidates;
  ChunkPlan chunk_plan;
  // the opening kick and drift run in the force stage, chunk by chunk, when
  // the last step found that the next drift can take no particle past its
  // half skin (on beds larger than the cache a particle's arrays then
  // come from memory once a step, not once per pass); false: always in a
  // pass of their own (tests compare the two)
  bool fuse_drift = true;
  // the step (State::step) whose drift the last step found to keep every
  // particle within its half skin (its drift's slack against its force
  // stage's accelerations: NextDriftStaysWithinSkin in engine/kick_drift.h), and
  // the state it was (-1: none)
  int64_t next_drift_within_skin = -1;
  const State* next_drift_state = nullptr;
  // steps whose kick and drift ran in the force stage
  int64_t drifts_in_force_stage = 0;
  // drifts in the force stage that took a particle past its half skin
  // after all (the state was changed between steps); each time the next
  // step rebuilds the list
  int64_t late_rebuilds = 0;
  // where the next force stage keeps the traced particles' contacts
  // (ContactTracer::Arm); null in the steps that do not trace
  detail::TraceCapture* trace = nullptr;
};

// Puts the explicit particles into a fresh state at t = 0 and computes the
// initial forces. Call once before the first Step.
void InitializeState(const Model& model, State* state, Workspace* ws);

// Rebuilds the contact list around the particles' current positions (with
// their history), renumbering them by cell first (near in space, near in
// memory) in beds of ws.spatial_sort_min_particles or more, each particle
// with a half skin from its speed now (ParticleHalfSkin). Step calls it when
// a particle moved its half skin or particles were released.
void RebuildContacts(const Model& model, State* state, Workspace& ws);

// A run stops with an "overlap" error when a contact's overlap passes this
// fraction of the smaller diameter (the smaller radius): there the time step
// no longer resolves the impacts, or the stiffness is far too low for them.
inline constexpr double kOverlapAbortRatio = 0.5;

// Beyond this fraction of the smaller diameter a contact is far outside the
// Hertz law's range. A run that went there is kept, and says so
// (RunSummary.max_overlap_ratio; OverlapWarning). At the draft preset a
// small sphere pinched between the floor and a large one reaches it: with
// the stop here, 2 of 10 seeds of the paper's draft glass filling stopped
// within 1.5 s (bench/RESULTS.md, "Neighbour-list rebuilds in a filling").
inline constexpr double kHertzRangeRatio = 0.25;

// What a report of a run says of its largest overlap (a fraction of the
// smaller diameter): a warning past kHertzRangeRatio, else nothing.
std::string OverlapWarning(double max_overlap_ratio);

// How far past the chute's exit, in d_min, the column may carry a particle
// before it is released (engine/feed.cc, Feed): it waits there for the next
// rebuild of the contact list, which the bed calls for anyway, so a filling
// does not rebuild the whole bed for each particle it releases. The particle
// then starts its fall up to this much lower, at the feed velocity, and up to
// kReleaseLag d_min / feed_velocity later (docs/model.md).
inline constexpr double kReleaseLag = 0.5;

// Advances the state by one time step. Returns an error (and leaves the state
// as it was after the failed step) when the numbers went bad.
std::optional<HealthError> Step(const Model& model, State* state, Workspace* ws);

// The energy accounts with the half of the last step's dissipation that the
// next step books (at its half-step velocities) taken now, at the current
// velocities: what a report of the run reads.
EnergyAccounts ClosedEnergyAccounts(const Model& model, const State& state, const Workspace& ws);

// Energy of the current state, J.
struct EnergySnapshot {
  double kinetic = 0.0;    // translational + rotational
  double potential = 0.0;  // -m g.x, relative to the origin
  double elastic = 0.0;    // Hertz + tangential springs
};
EnergySnapshot MeasureEnergy(const Model& model, const State& state);

// Mean kinetic energy per particle, J (0 without particles).
double MeanKineticEnergy(const State& state);

// Sums values in fixed blocks so that the result does not depend on the
// number of threads.
double DeterministicSum(const std::vector<double>& values);

}  // namespace segfill
