#include "force_stage.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

#include "block_contacts.h"
#include "block_queues.h"
#include "chunk_plan.h"
#include "contact_batch.h"
#include "contact_batcher.h"
#include "energy_ledger.h"
#include "inline_ops.h"
#include "refill.h"
#include "trace.h"

namespace segfill::detail {

namespace {

// One turn of a wait for another thread (a few dozen cycles: the core's
// pipeline and its sibling hyperthread are left to the others).
inline void SpinPause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// Bytes of the arrays the force stage reads and writes for n particles and
// the given number of pair candidates.
template <bool kFriction, RollingKind kRolling, bool kLedger>
size_t ForceStageBytes(size_t n, size_t candidates, size_t share_records) {
  // x, v, w, force, torque; radius, mass, inverse mass and inertia; material, degree
  constexpr size_t kParticle = 5 * sizeof(Vec3) + 4 * sizeof(double) + 2 * sizeof(int32_t);
  // partner, owner and record slot, the springs, the ledger's record
  constexpr size_t kCandidate = 3 * sizeof(int32_t) + (kFriction ? sizeof(Vec3) : 0) +
                                (kRolling == RollingKind::kEpsd ? sizeof(Vec3) : 0) +
                                (kLedger ? sizeof(LedgerRecord<kFriction, kRolling>) : 0);
  return n * kParticle + candidates * kCandidate +
         share_records * sizeof(ShareRecord<kFriction, kRolling>);
}

// The force stage, in blocks of ForceBlockSize particles: each block's pair
// and wall contacts are evaluated once each in batches of the contact law and
// their forces added to both particles of a pair within the block (Newton's
// third law). Then each particle adds the shares of its pairs listed in earlier
// blocks' rows from their share records and - with closing_kick - takes the second
// half kick of velocity Verlet. A particle's sums thus run in a fixed order
// whatever the thread count. The dissipation is booked from the dissipative
// forces' power in two halves (BookPending), less what the tangential and
// EPSD springs stored; the Hertz spring is a potential and left to the
// measured energy. Without the kick (the initial forces act over half a
// step) each half weighs dt/4. Without kLedger nothing is booked.
//
// The stage runs as one sweep over the particles in chunks of kBlock, so
// that a chunk's arrays are read from memory once per step, not once per
// pass (on beds larger than the last-level cache each pass streams them):
// with stage_options.drift, a chunk takes the opening kick and drift just before the
// first rows whose pairs reach it (ChunkPlan::drift_through), and a chunk's
// gather and closing kick run as soon as every row listing one of its
// particles is done (ChunkPlan::gather_after), else after the barrier.
// Neither changes an operation or its order, so the results are those of
// the passes one after the other.
template <bool kFriction, RollingKind kRolling, bool kLedger>
ForceStageOutcome ComputeForces(const Model& model, State& s, Workspace& ws,
                                const ForceStageOptions& stage_options) {
  const bool closing_kick = stage_options.closing_kick;
  constexpr bool kRotation = kFriction || kRolling != RollingKind::kNone;
  constexpr bool kRollingOn = kRolling != RollingKind::kNone;
  ContactList& cl = s.contacts;
  const size_t n = s.size();
  const double dt = model.numerics.time_step;
  const double booked = closing_kick ? 0.5 * dt : 0.25 * dt;  // s, each half
  const double pending = cl.pending_booking_dt;
  // impacts are sub-cycled where the list keeps their cycles
  const bool impacts = model.numerics.sub_cycle_impacts && cl.impact.size() == cl.partner.size() &&
                       cl.wall_impact.size() == cl.wall.size();
  const StepConstants constants{dt,
                                1.0 / dt,
                                model.numerics.epsd_damping_ratio,
                                booked,
                                pending,
                                model.numerics.spin_floor * model.numerics.spin_floor,
                                impacts,
                                model.gravity.x(),
                                model.gravity.y(),
                                model.gravity.z()};
  using Share = ShareRecord<kFriction, kRolling>;
  using Ledger = LedgerRecord<kFriction, kRolling>;
  const size_t partners = cl.partner.size();
  // with the ledger, a pair's springs are zeros unless its record acts,
  // except on a fresh list (BlockStage::springs_follow_records)
  const bool springs_follow = kLedger && cl.ledger_records.size() == partners * sizeof(Ledger);
  Ledger* const ledger = RecordsIn<Ledger>(&cl.ledger_records, kLedger ? partners : 0);
  Ledger* const wall_ledger =
      RecordsIn<Ledger>(&cl.wall_ledger_records, kLedger ? cl.wall.size() : 0);
  // the flags follow the records: on a fresh list none acts; a resumed run
  // has its records read back, and the flags are taken from them
  if (kLedger && !springs_follow) {
    AssignForRefill(&ws.touched, partners, uint8_t{0});
  } else if (kLedger && ws.touched.size() != partners) {
    ResizeForRefill(&ws.touched, partners);
    for (size_t k = 0; k < partners; ++k) ws.touched[k] = ledger[k].acting() ? 1 : 0;
  }
  const ChunkPlan& plan = PlanChunks(s, &ws);
  Share* const shares = RecordsIn<Share>(&cl.share_records, plan.share_records);
  // (with the ledger on a list that is not fresh, the share records of the
  // pairs apart in the last stage are zeros, and those of the pairs that
  // part in this one are cleared as they part; on a fresh list every apart
  // pair's is cleared)
  const bool prefetch = ForceStageBytes<kFriction, kRolling, kLedger>(
                            n, partners, plan.share_records) >= ws.prefetch_min_bytes;
  const size_t block = ForceBlockSize(n);
  const size_t blocks = (n + block - 1) / block;
  std::vector<Dissipation> lost_by_block(blocks);
  double max_ratio = 0.0;
  const std::vector<double> cost_before = CostBefore(cl, ws.block_seconds, n, block, blocks);
  if (ws.block_seconds.size() != blocks) ws.block_seconds.assign(blocks, 0.0);
  ws.sorted_candidates.resize(static_cast<size_t>(std::max(ws.threads, 1)));
  // each thread's own blocks (ThreadBlocks), which the others may take from
  std::vector<std::pair<size_t, size_t>> runs(static_cast<size_t>(std::max(ws.threads, 1)));
  for (size_t t = 0; t < runs.size(); ++t)
    runs[t] = ThreadBlocks(cost_before, static_cast<int>(t), static_cast<int>(runs.size()));
  BlockQueues queues(runs);
  int64_t taken_from_others = 0;
  const size_t chunks = BlockCount(n);
  // per chunk: its drift (0 to do, 1 under way, 2 done), and whether its
  // rows' contacts are done (flushed: their forces and records written)
  const std::unique_ptr<std::atomic<uint8_t>[]> drifted(new std::atomic<uint8_t>[chunks]);
  const std::unique_ptr<std::atomic<uint8_t>[]> rows_done(new std::atomic<uint8_t>[chunks]);
  for (size_t c = 0; c < chunks; ++c) {
    drifted[c].store(stage_options.drift ? 0 : 2, std::memory_order_relaxed);
    rows_done[c].store(0, std::memory_order_relaxed);
  }
  const double half_dt = 0.5 * dt;  // s
  // the opening kick and drift of chunk c (the operations of KickAndDriftAll),
  // and its forces set to gravity; what it finds is kept in locals first (the
  // threads' outcomes share a cache line)
  const auto drift_chunk = [&](size_t c, ForceStageOutcome* out) [[gnu::noinline]] {
    DriftSkin skin;
    int64_t bad_position = -1;
    for (size_t i = c * kBlock; i < std::min(n, (c + 1) * kBlock); ++i) {
      KickAndDrift(s, i, dt, kRotation, &skin, &bad_position);
      s.force[i] = s.mass[i] * model.gravity;
      if constexpr (kRotation) s.torque[i].setZero();
    }
    out->skin |= skin;
    if (bad_position >= 0) KeepFirst(static_cast<size_t>(bad_position), &out->bad_position);
  };
  // chunks [first, last] drifted: each by the first thread to need it, the
  // others wait for it
  const auto drift_chunks = [&](size_t first, size_t last, ForceStageOutcome* out) {
    for (size_t c = first; c <= last; ++c) {
      uint8_t state = drifted[c].load(std::memory_order_acquire);
      if (state == 2) continue;
      if (state == 0 && drifted[c].compare_exchange_strong(state, 1, std::memory_order_acq_rel)) {
        drift_chunk(c, out);
        drifted[c].store(2, std::memory_order_release);
        continue;
      }
      while (drifted[c].load(std::memory_order_acquire) != 2) SpinPause();
    }
  };
  // the shares of chunk c's particles in pairs listed in earlier blocks'
  // rows, then the closing kick
  const auto gather_chunk = [&](size_t c, ForceStageOutcome* out) [[gnu::noinline]] {
    const size_t begin = c * kBlock, end = std::min(n, (c + 1) * kBlock);
    double max_acceleration2 = 0.0;  // m^2/s^4 (a local: see drift_chunk)
    // pairs from the block's first row on were added by the contact stage
    const int32_t own_pairs = cl.row[begin / block * block];
    for (size_t j = begin; j < end; ++j) {
      Vec3 f = s.force[j];
      Vec3 t = kRotation ? s.torque[j] : Vec3::Zero();
      // partner_pair is ascending: the pairs of earlier rows come first
      for (int32_t q = cl.partner_row[j]; q < cl.partner_row[j + 1]; ++q) {
        const int32_t k = cl.partner_pair[static_cast<size_t>(q)];
        if (k >= own_pairs) break;
        const Share& rec = shares[static_cast<size_t>(plan.record_slot[static_cast<size_t>(k)])];
        AddScaled(rec.normal_force, rec.normal, &f);
        if constexpr (kFriction) {
          AddScaled(-1.0, rec.tangential, &f);
          AddScaled(s.radius[j], rec.normal.cross(rec.tangential), &t);
        }
        if constexpr (kRollingOn) AddScaled(-1.0, rec.rolling, &t);
      }
      s.force[j] = f;
      if constexpr (kRotation) s.torque[j] = t;
      if (!closing_kick) continue;
      // (in locals, as in KickAndDrift)
      Vec3 v = s.v[j], w = s.w[j];
      AddScaled(half_dt * s.inv_mass[j], f, &v);
      s.v[j] = v;
      if constexpr (kRotation) {
        AddScaled(half_dt * s.inv_inertia[j], t, &w);
        s.w[j] = w;
      }
      if (!BothFinite(v, w)) KeepFirst(j, &out->bad_velocity);
      max_acceleration2 =
          std::max(max_acceleration2, f.squaredNorm() * s.inv_mass[j] * s.inv_mass[j]);
    }
    out->max_acceleration2 = std::max(out->max_acceleration2, max_acceleration2);
  };
  // true when every row listing a particle of chunk c is done
  const auto gather_ready = [&](size_t c) {
    for (size_t d = plan.gather_after[c]; d <= c; ++d)
      if (rows_done[d].load(std::memory_order_acquire) == 0) return false;
    return true;
  };
  std::vector<ForceStageOutcome> outcomes(runs.size());
  std::vector<size_t> left_waiting;  // the chunks still to gather at the barrier
  // a step that traces keeps the traced particles' contacts (engine/trace.h)
  detail::TraceCapture* const trace = ws.trace;
  if (trace != nullptr) trace->Begin(s, static_cast<int>(runs.size()), kFriction);

#pragma omp parallel num_threads(ws.threads) reduction(max : max_ratio) \
    reduction(+ : taken_from_others)
  {
    // contacts: a block writes only its own particles and records (a
    // thread whose own blocks are done takes another's: BlockQueues)
    const auto queue = static_cast<size_t>(omp_get_thread_num());
    ForceStageOutcome& out = outcomes[queue];
    // chunks whose rows this thread ran and whose gather waits for rows of
    // another thread's blocks
    std::vector<size_t> waiting;
    for (int64_t next = queues.Next(queue, &taken_from_others); next >= 0;
         next = queues.Next(queue, &taken_from_others)) {
      const auto b = static_cast<size_t>(next);
      const double started = omp_get_wtime();
      // the batcher's bookings, and the pending halves' (a sum of its own,
      // which the batcher cannot touch, so it stays in registers)
      Dissipation lost, pending_lost;
      const size_t begin = b * block, end = std::min(n, (b + 1) * block);
      if (!stage_options.drift) {
        for (size_t i = begin; i < end; ++i) {
          s.force[i] = s.mass[i] * model.gravity;
          if constexpr (kRotation) s.torque[i].setZero();
        }
      }
      ContactBatcher<kFriction, kRolling, kLedger> batcher(
          constants, &s, &lost, &max_ratio, shares, plan.record_slot.data(),
          trace != nullptr ? trace->Lanes(static_cast<int>(queue)) : nullptr);
      // the lists' room, for the pairs of the block's fullest kBlock rows
      int32_t fullest = 0;
      for (size_t rows_begin = begin; rows_begin < end; rows_begin += kBlock)
        fullest =
            std::max(fullest, cl.row[std::min(end, rows_begin + kBlock)] - cl.row[rows_begin]);
      std::vector<int32_t>& sorted =
          ws.sorted_candidates[static_cast<size_t>(omp_get_thread_num())];
      ResizeForRefill(&sorted, (kLedger ? 3 : 2) * static_cast<size_t>(fullest));
      const BlockStage<kFriction, kRolling, kLedger> stage{
          model,   s,        batcher,        ledger,  wall_ledger,       end,
          pending, prefetch, springs_follow, impacts, ws.touched.data(), &pending_lost};
      for (size_t rows_begin = begin; rows_begin < end; rows_begin += kBlock) {
        const size_t rows_end = std::min(end, rows_begin + kBlock);
        const size_t chunk = rows_begin / kBlock;
        drift_chunks(chunk, plan.drift_through[chunk], &out);
        QueuePairContacts(stage, rows_begin, rows_end, sorted.data());
        QueueWallContacts(stage, rows_begin, rows_end);
        batcher.Flush();
        rows_done[chunk].store(1, std::memory_order_release);
        waiting.push_back(chunk);
        std::erase_if(waiting, [&](size_t c) {
          if (!gather_ready(c)) return false;
          gather_chunk(c, &out);
          return true;
        });
      }
      lost += pending_lost;
      lost_by_block[b] = lost;
      // smoothed over steps, so that one slow step hardly moves the split
      double& seconds = ws.block_seconds[b];
      const double took = omp_get_wtime() - started;
      seconds = seconds > 0.0 ? 0.9 * seconds + 0.1 * took : took;
    }
    // the chunks whose rows listing them were still running, shared out
#pragma omp critical
    left_waiting.insert(left_waiting.end(), waiting.begin(), waiting.end());
#pragma omp barrier
#pragma omp for schedule(static)
    for (size_t q = 0; q < left_waiting.size(); ++q) gather_chunk(left_waiting[q], &out);
  }
  // the next kick and drift gives each thread the particles of its own run
  ws.thread_begin.resize(runs.size() + 1);
  for (size_t t = 0; t < runs.size(); ++t) ws.thread_begin[t] = std::min(n, runs[t].first * block);
  ws.thread_begin.back() = n;
  ws.blocks_taken_from_others += taken_from_others;
  s.max_overlap_ratio = std::max(s.max_overlap_ratio, max_ratio);
  Dissipation total;
  for (const Dissipation& lost : lost_by_block) total += lost;
  total.BookInto(&s.energy);
  cl.pending_booking_dt = booked;
  // the first bad particle of any thread; what the drifts found
  ForceStageOutcome outcome;
  for (const ForceStageOutcome& o : outcomes) {
    if (o.bad_velocity >= 0) KeepFirst(static_cast<size_t>(o.bad_velocity), &outcome.bad_velocity);
    if (o.bad_position >= 0) KeepFirst(static_cast<size_t>(o.bad_position), &outcome.bad_position);
    outcome.skin |= o.skin;
    outcome.max_acceleration2 = std::max(outcome.max_acceleration2, o.max_acceleration2);
  }
  return outcome;
}

}  // namespace

Effects EffectiveEffects(const Model& model, const Workspace& ws) {
  if (!ws.force_general) return model.effects;
  Effects all;
  all.friction = true;
  all.energy_ledger = model.effects.energy_ledger;
  all.rolling =
      model.effects.rolling == RollingKind::kNone ? RollingKind::kPaper : model.effects.rolling;
  return all;
}

ForceStageOutcome ComputeAllForces(const Model& model, State& s, Workspace& ws,
                                   const ForceStageOptions& options) {
  return WithEffects(EffectiveEffects(model, ws),
                     [&]<bool kFriction, RollingKind kRolling, bool kLedger>() {
                       return ComputeForces<kFriction, kRolling, kLedger>(model, s, ws, options);
                     });
}

}  // namespace segfill::detail
