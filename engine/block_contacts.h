// The contacts of one block of rows of the force stage: the pair
// candidates sorted into the touching and the apart, the touching queued
// for the contact batcher with their inputs, the apart cleared, and with
// the energy ledger the pending halves of the pairs that parted booked; the
// wall candidates likewise. The force stage inlines all of it
// (engine/force_stage.cc).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "contact_batcher.h"
#include "energy_ledger.h"
#include "model.h"
#include "neighbor_search.h"
#include "state.h"

namespace segfill::detail {

// Candidates ahead whose partner the contact stage prefetches
// (Workspace::prefetch_min_bytes): 8 runs the 200k bed 1.08-1.28x faster
// than none, 16 less, and prefetching a row's partners two rows ahead less
// again (bench/RESULTS.md, "Engine yardstick: settled bed").
inline constexpr size_t kPrefetchAhead = 8;

// Candidates ahead whose ledger record the sort loop prefetches, on every
// bed (every line of them is asked for, some twice): the records, 32-48 B
// per candidate, outgrow the L2 cache from a few thousand particles on, and
// the 20k yardstick runs 1.11-1.12x faster with them asked for than without;
// 16 runs the 200k bed 1.03-1.04x faster than none, and 32 (measured with
// double-precision records) no faster than 16 (bench/RESULTS.md, "Engine
// yardstick: settled bed").
inline constexpr size_t kRecordPrefetchAhead = 16;

// The arrays the contact stage reads of the particles and the pair
// candidates, their addresses taken once: the lanes' pointer stores may
// alias a vector's own, and GCC reads every address again after each.
struct ContactArrays {
  const Vec3* x;
  const Vec3* v;
  const Vec3* w;
  const double* radius;
  const double* inv_mass;
  const double* inv_inertia;
  const double* mass;
  const int32_t* material;
  const int32_t* degree;  // candidates per particle
  const int32_t* owner;
  const int32_t* partner;
  Vec3* tangential;     // per pair candidate (friction)
  Vec3* rolling;        // per pair candidate (EPSD)
  ImpactCycle* impact;  // per pair candidate (impacts sub-cycled)
  const PairCoefficients* pair_table;
  size_t materials;
  ContactArrays(const Model& model, State& s)
      : x(s.x.data()),
        v(s.v.data()),
        w(s.w.data()),
        radius(s.radius.data()),
        inv_mass(s.inv_mass.data()),
        inv_inertia(s.inv_inertia.data()),
        mass(s.mass.data()),
        material(s.material.data()),
        degree(s.contacts.degree.data()),
        owner(s.contacts.owner.data()),
        partner(s.contacts.partner.data()),
        tangential(s.contacts.tangential.data()),
        rolling(s.contacts.rolling.data()),
        impact(s.contacts.impact.data()),
        pair_table(model.pair_table.data()),
        materials(model.materials.size()) {}
  // What the contact stage asks for of a particle ahead: its position,
  // velocity, spin and radius.
  void Prefetch(int32_t j) const {
    const auto p = static_cast<size_t>(j);
    __builtin_prefetch(&x[p]);
    __builtin_prefetch(&v[p]);
    __builtin_prefetch(&w[p]);
    __builtin_prefetch(&radius[p]);
  }
  const PairCoefficients& Pair(size_t i, size_t j) const {
    return pair_table[static_cast<size_t>(material[i]) * materials +
                      static_cast<size_t>(material[j])];
  }
};

// What one block of the force stage hands to the functions that queue its
// contacts: the particles, the batcher, where the records and the pending
// halves of the dissipation go.
template <bool kFriction, RollingKind kRolling, bool kLedger>
struct BlockStage {
  using Ledger = LedgerRecord<kFriction, kRolling>;
  const Model& model;
  State& s;
  ContactBatcher<kFriction, kRolling, kLedger>& batcher;  // (it has the share records)
  Ledger* ledger;                                         // per pair candidate (the ledger's)
  Ledger* wall_ledger;                                    // per wall candidate (the ledger's)
  size_t end;      // the block's: a pair whose second particle lies beyond has a share record
  double pending;  // s, the weight of the last step's pending halves (of the parted)
  bool prefetch;   // ask for the partners kPrefetchAhead candidates ahead
  // the ledger's records are last step's: a pair's springs are zeros unless
  // its record acts (so only the parted need clearing); false on a fresh
  // list, whose springs came from the old list
  bool springs_follow_records;
  bool impacts;               // the list keeps impact cycles (engine/impact_cycle.h)
  uint8_t* touched;           // per pair candidate, the ledger's (Workspace::touched)
  Dissipation* pending_lost;  // takes the pending halves of the parted
};

// Queues the touching pair contacts of rows [rows_begin, rows_end) of the
// block, and clears the apart ones. The candidates are first sorted, without
// a branch, into the touching and the apart (a branch on touching
// mispredicts in a dense bed, as does the end of a row: the loop runs over
// the rows' pairs at once), and with the ledger the apart whose record still
// acts (the pair parted in this step: the last step's second half is
// booked); then each list is worked off in order. scratch holds two
// entries per candidate of the rows (three with the ledger). A particle's sums run in the same
// order as row by row: a row's pairs add to no particle before it.
template <bool kFriction, RollingKind kRolling, bool kLedger>
[[gnu::always_inline]] inline void QueuePairContacts(
    const BlockStage<kFriction, kRolling, kLedger>& stage, size_t rows_begin, size_t rows_end,
    int32_t* scratch) {
  constexpr bool kRollingOn = kRolling != RollingKind::kNone;
  constexpr bool kEpsd = kRolling == RollingKind::kEpsd;
  State& s = stage.s;
  ContactList& cl = s.contacts;
  const size_t partners = cl.partner.size();
  const auto first_pair = static_cast<size_t>(cl.row[rows_begin]);
  const auto last_pair = static_cast<size_t>(cl.row[rows_end]);
  const size_t listed = last_pair - first_pair;
  int32_t* const touching_k = scratch;
  int32_t* const apart_k = touching_k + listed;
  int32_t* const parted_k = apart_k + listed;  // (the ledger's)
  size_t touching_count = 0, apart_count = 0, parted_count = 0;
  // the arrays in locals: the byte stores to touched may alias anything, and
  // GCC reads every array's address again after each
  const ContactArrays a(stage.model, s);
  const int32_t* const owner = a.owner;
  const int32_t* const partner = a.partner;
  const Vec3* const x = a.x;
  const double* const radius = a.radius;
  uint8_t* const touched = stage.touched;
  const bool prefetch = stage.prefetch;
  for (size_t k = first_pair; k < last_pair; ++k) {
    const auto i = static_cast<size_t>(owner[k]);
    const auto j = static_cast<size_t>(partner[k]);
    if (prefetch && k + kPrefetchAhead < partners) a.Prefetch(partner[k + kPrefetchAhead]);
    // the touching pairs' ledger records, tangential springs and impact
    // cycles are read after the sort: ask for them while the sort runs (the
    // springs and cycles gain the rolling models 1.08-1.15x and no rolling
    // nothing; EPSD's rolling springs asked for as well gain nothing)
    if (k + kRecordPrefetchAhead < last_pair) {
      if constexpr (kLedger) __builtin_prefetch(&stage.ledger[k + kRecordPrefetchAhead]);
      if constexpr (kFriction) __builtin_prefetch(&a.tangential[k + kRecordPrefetchAhead]);
      if (stage.impacts) __builtin_prefetch(&a.impact[k + kRecordPrefetchAhead]);
    }
    const double reach = radius[i] + radius[j];
    const bool touching = (x[j] - x[i]).squaredNorm() < reach * reach;
    touching_k[touching_count] = static_cast<int32_t>(k);
    apart_k[apart_count] = static_cast<int32_t>(k);
    touching_count += touching ? 1 : 0;
    apart_count += touching ? 0 : 1;
    if constexpr (kLedger) {
      parted_k[parted_count] = static_cast<int32_t>(k);
      const bool acting = touched[k] != 0;  // as records[k].acting()
      touched[k] = static_cast<uint8_t>(touching);
      parted_count += static_cast<size_t>(static_cast<int>(acting) & static_cast<int>(!touching));
    }
  }
  // the last step's second half, at this half step's velocities, and the
  // record cleared (a record of a pair apart in both steps is zeros already
  // and is skipped)
  for (size_t q = 0; q < parted_count; ++q) {
    const auto k = static_cast<size_t>(parted_k[q]);
    BookPending(stage.ledger[k],
                PairMotion<kFriction, kRolling>(s, static_cast<size_t>(cl.owner[k]),
                                                static_cast<size_t>(cl.partner[k])),
                stage.pending, stage.pending_lost);
    stage.ledger[k].Clear();
    if (auto* const share = stage.batcher.ShareOf(k); share != nullptr) share->Clear();
    if (stage.springs_follow_records) {
      if constexpr (kFriction) cl.tangential[k].setZero();
      if constexpr (kEpsd) cl.rolling[k].setZero();
      if (stage.impacts) cl.impact[k] = ImpactCycle{};
    }
  }
  // the springs and share records relax (but where they follow the
  // ledger's records: those of the parted were cleared above, and the
  // others are zeros)
  const size_t apart_to_clear = stage.springs_follow_records ? 0 : apart_count;
  for (size_t q = 0; q < apart_to_clear; ++q) {
    const auto k = static_cast<size_t>(apart_k[q]);
    ClearContact<kFriction, kRolling>(stage.batcher.ShareOf(k), nullptr,
                                      kFriction ? &cl.tangential[k] : nullptr,
                                      kEpsd ? &cl.rolling[k] : nullptr);
    if (stage.impacts) cl.impact[k] = ImpactCycle{};
  }
  for (size_t q = 0; q < touching_count; ++q) {
    const auto k = static_cast<size_t>(touching_k[q]);
    const auto i = static_cast<size_t>(owner[k]);
    const auto j = static_cast<size_t>(partner[k]);
    const RelativeMotion motion = PairMotion<kFriction, kRolling>(a, i, j);
    PairInput in;
    in.separation = x[j] - x[i];
    in.distance2 = in.separation.squaredNorm();
    in.radius_i = radius[i], in.radius_j = radius[j];
    in.inv_mass_sum = a.inv_mass[i] + a.inv_mass[j];
    in.v_rel = motion.v_rel;
    in.spin_arms = motion.spin_arms;
    if constexpr (kRollingOn) {
      in.w_rel = motion.w_rel;
      in.inv_inertia_sum = a.inv_inertia[i] + a.inv_inertia[j];
      in.busiest = std::max({a.degree[i], a.degree[j], 1});
      in.arm_inertia = radius[i] * a.inv_inertia[i] - radius[j] * a.inv_inertia[j];
    }
    if constexpr (kEpsd) {
      in.inv_inertia_i = a.inv_inertia[i], in.inv_inertia_j = a.inv_inertia[j];
      in.mass_i = a.mass[i], in.mass_j = a.mass[j];
    }
    const int64_t second = j < stage.end ? static_cast<int64_t>(j) : -2 - static_cast<int64_t>(k);
    stage.batcher.Add(in, a.Pair(i, j), i, second, kLedger ? &stage.ledger[k] : nullptr,
                      kFriction ? &a.tangential[k] : nullptr, kEpsd ? &a.rolling[k] : nullptr,
                      stage.impacts ? &a.impact[k] : nullptr);
  }
}

// Queues the touching wall contacts of rows [rows_begin, rows_end) of the
// block (after their pairs), and clears the apart ones.
template <bool kFriction, RollingKind kRolling, bool kLedger>
[[gnu::always_inline]] inline void QueueWallContacts(
    const BlockStage<kFriction, kRolling, kLedger>& stage, size_t rows_begin, size_t rows_end) {
  constexpr bool kRollingOn = kRolling != RollingKind::kNone;
  constexpr bool kEpsd = kRolling == RollingKind::kEpsd;
  using Ledger = LedgerRecord<kFriction, kRolling>;
  State& s = stage.s;
  ContactList& cl = s.contacts;
  for (size_t i = rows_begin; i < rows_end; ++i) {
    for (int32_t kk = cl.wall_row[i]; kk < cl.wall_row[i + 1]; ++kk) {
      const auto k = static_cast<size_t>(kk);
      const WallPlane& wall = stage.model.walls[static_cast<size_t>(cl.wall[k])];
      Vec3* const spring = kFriction ? &cl.wall_tangential[k] : nullptr;
      Vec3* const rolling_spring = kEpsd ? &cl.wall_rolling[k] : nullptr;
      ImpactCycle* const impact = stage.impacts ? &cl.wall_impact[k] : nullptr;
      const double overlap = s.radius[i] - WallDistance(wall, s.x[i]);
      const RelativeMotion motion = WallMotion<kFriction, kRolling>(s, i);
      // (a wall has no share record)
      Ledger* const rec = kLedger ? &stage.wall_ledger[k] : nullptr;
      if (overlap <= 0.0) {
        // parted: the last step's second half
        if constexpr (kLedger) {
          if (rec->acting()) BookPending(*rec, motion, stage.pending, stage.pending_lost);
        }
        ClearContact<kFriction, kRolling>(nullptr, rec, spring, rolling_spring);
        if (impact != nullptr) *impact = ImpactCycle{};
        continue;
      }
      ContactInput in;
      in.normal = -wall.normal;
      in.overlap = overlap;
      in.v_rel = motion.v_rel;
      if constexpr (kFriction) in.v_spin = s.radius[i] * s.w[i].cross(in.normal);
      if constexpr (kRollingOn) {
        in.w_rel = motion.w_rel;
        in.inv_inertia_sum = s.inv_inertia[i];
        in.r_roll = s.radius[i];
        in.limit_share = 1.0 / std::max(cl.degree[i], 1);
        in.arm_inertia = s.radius[i] * s.inv_inertia[i];
      }
      if constexpr (kEpsd) {
        in.rolling_inertia = 1.0 / s.inv_inertia[i] + s.mass[i] * s.radius[i] * s.radius[i];
      }
      in.r_star = s.radius[i];
      in.m_star = s.mass[i];
      stage.batcher.Add(in, stage.model.Pair(s.material[i], wall.material), i, -1, rec, spring,
                        rolling_spring, impact);
    }
  }
}

}  // namespace segfill::detail
