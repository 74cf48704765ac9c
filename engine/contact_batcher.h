// The contact batcher of the force stage: queues a block's touching
// contacts in batches of kContactLanes for the vectorised contact law
// (engine/contact_batch.h) and hands out their results to the particles and
// the records. The force stage inlines all of it (engine/force_stage.cc).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "contact_batch.h"
#include "energy_ledger.h"
#include "inline_ops.h"
#include "state.h"
#include "trace.h"

namespace segfill::detail {

// The touching contacts of one block of particles, batched for the contact
// law: each lane remembers its bodies and where its record and history
// springs live; a full batch is evaluated, its forces and torques added to
// the bodies (both, by Newton's third law, when the second particle is in
// the block; else its share goes to its share record) and its records
// written. kLedger: the contacts' dissipation is booked
// (output.energy_balance) by the contact law, this step's first half and the
// last step's second half from the ledger's records (ContactBatch::lost_damping).
template <bool kFriction, RollingKind kRolling, bool kLedger>
class ContactBatcher {
 public:
  using Share = ShareRecord<kFriction, kRolling>;
  using Ledger = LedgerRecord<kFriction, kRolling>;

  // s: the particles, whose force and torque arrays take the sums; lost
  // the contacts' dissipation (constants has the halves' weights); max_ratio
  // the largest overlap over the smaller diameter
  // shares: the block's share records, share_slot per pair candidate
  // (ChunkPlan::record_slot); trace: where the traced particles' contacts
  // are kept in a step that traces (engine/trace.h), else null
  ContactBatcher(const StepConstants& constants, State* s, Dissipation* lost, double* max_ratio,
                 Share* shares, const int32_t* share_slot, TraceLanes* trace = nullptr)
      : constants_(constants),
        s_(*s),
        lost_(lost),
        max_ratio_(max_ratio),
        shares_(shares),
        share_slot_(share_slot),
        trace_(trace) {}
  // (inlined as in one translation unit with its caller: an out-of-line
  // destructor is a call per block of the force stage)
  [[gnu::always_inline]] ~ContactBatcher() { Flush(); }

  // Queues a touching contact of particle i (a wall's with its inputs,
  // ContactInput; a pair's with its geometry, PairInput) whose second body
  // takes its share now (second >= 0, a particle of the block), or later
  // from the share record of pair candidate k (second = -2 - k: a slot
  // looked up only for these), or is a wall (-1), whose ledger record is
  // ledger (kLedger) and whose history springs are spring (friction) and
  // rolling_spring (EPSD), and whose impact cycle's state is impact (null:
  // impacts are not sub-cycled).
  template <typename Input>
  [[gnu::always_inline]] void Add(const Input& in, const PairCoefficients& c, size_t i,
                                  int64_t second, Ledger* ledger, Vec3* spring,
                                  Vec3* rolling_spring, ImpactCycle* impact) {
    const Vec3 zero = Vec3::Zero();
    const Vec3& spring_in = kFriction ? *spring : zero;
    const Vec3& rolling_in = kRolling == RollingKind::kEpsd ? *rolling_spring : zero;
    int l;
    if constexpr (std::is_same_v<Input, PairInput>) {
      l = batch_.AddPair<kFriction, kRolling>(in, c, spring_in, rolling_in);
    } else {
      l = batch_.Add<kFriction, kRolling>(in, c, spring_in, rolling_in);
    }
    first_[l] = i, second_[l] = second;
    ledger_[l] = ledger;
    spring_[l] = spring, rolling_spring_[l] = rolling_spring;
    batch_.impact_state[l] = impact;
    batch_.impact_steps_left[l] = impact != nullptr ? impact->steps_left : -1.0;
    if (batch_.count == kContactLanes) Flush();
  }

  // Pair candidate k's share record (none: its second particle is in the
  // block); a select, not a branch (near a block's end, rows mix partners
  // within and beyond it).
  [[gnu::always_inline]] Share* ShareOf(size_t k) const {
    const int32_t slot = share_slot_[k];
    Share* const share = shares_ + std::max(slot, 0);
    return slot >= 0 ? share : nullptr;
  }

  // Evaluates the queued contacts and hands out their results. Add and
  // Flush are always inlined: the force stage is past GCC's inlining
  // budget, and as calls (GCC makes them with Flush called at each chunk's
  // end) they run the 20k yardstick 1.04-1.13x slower (bench/RESULTS.md,
  // "Engine yardstick: settled bed").
  [[gnu::always_inline]] void Flush() {
    if (batch_.count == 0) return;
    if constexpr (kLedger) LoadLedgerRecords();
    EvaluateContacts<kFriction, kRolling, kLedger>(constants_, batch_);
    // the sums in locals over the lanes (registers; the members are pointers)
    Dissipation lost = *lost_;
    double max_ratio = *max_ratio_;
    for (int l = 0; l < batch_.count; ++l) {
      // the smaller diameter: a wall's particle has R* = r
      const double d_min = batch_.is_pair[l] != 0.0
                               ? 2.0 * std::min(batch_.radius_i[l], batch_.radius_j[l])
                               : 2.0 * batch_.r_star[l];
      if (batch_.overlap[l] > max_ratio * d_min) max_ratio = batch_.overlap[l] / d_min;
      const ContactOutput out = batch_.Output(l);
      if constexpr (kLedger) {
        lost.damping += batch_.lost_damping[l];
        if constexpr (kFriction) lost.friction += batch_.lost_friction[l];
        if constexpr (kRolling != RollingKind::kNone) lost.rolling += batch_.lost_rolling[l];
      }
      const Vec3 normal = batch_.normal.Get(l);
      if constexpr (kFriction) *spring_[l] = batch_.spring.Get(l);
      if constexpr (kRolling == RollingKind::kEpsd)
        *rolling_spring_[l] = batch_.rolling_spring.Get(l);
      // on the first body the force and the torque r_i arm + M; on the
      // second the opposite force and r_j arm - M
      const size_t i = first_[l];
      AddScaled(1.0, out.force, &s_.force[i]);
      if constexpr (kFriction) AddScaled(s_.radius[i], out.arm, &s_.torque[i]);
      if constexpr (kRolling != RollingKind::kNone) AddScaled(1.0, out.rolling, &s_.torque[i]);
      if (second_[l] >= 0) {
        const auto j = static_cast<size_t>(second_[l]);
        AddScaled(-1.0, out.force, &s_.force[j]);
        if constexpr (kFriction) AddScaled(s_.radius[j], out.arm, &s_.torque[j]);
        if constexpr (kRolling != RollingKind::kNone) AddScaled(-1.0, out.rolling, &s_.torque[j]);
      } else if (second_[l] <= -2) {
        Share* const rec = ShareOf(static_cast<size_t>(-2 - second_[l]));
        rec->normal = normal;
        rec->normal_force = out.normal_force;
        if constexpr (kFriction) rec->tangential = out.tangential;
        if constexpr (kRolling != RollingKind::kNone) rec->rolling = out.rolling;
      }
    }
    if constexpr (kLedger) StoreLedgerRecords();
    if (trace_ != nullptr) [[unlikely]]
      trace_->Keep(batch_, first_, second_);
    *lost_ = lost;
    *max_ratio_ = max_ratio;
    batch_.count = 0;
  }

 private:
  using Floats4 = float __attribute__((vector_size(16)));
  static constexpr int kRecordChunks = static_cast<int>(sizeof(Ledger) / sizeof(Floats4));

  // The batch's arrays of the ledger records' floats, in LedgerRecord's
  // order (its size asserted with it), a pad's to a scratch array.
  void RecordFields(float* field[4 * kRecordChunks]) {
    int f = 0;
    field[f++] = batch_.last_normal.x, field[f++] = batch_.last_normal.y;
    field[f++] = batch_.last_normal.z, field[f++] = batch_.last_damping;
    field[f++] = batch_.last_slide;
    if constexpr (kFriction) {
      field[f++] = batch_.last_tangential.x, field[f++] = batch_.last_tangential.y;
      field[f++] = batch_.last_tangential.z;
    }
    if constexpr (kRolling != RollingKind::kNone) {
      field[f++] = batch_.last_rolling.x, field[f++] = batch_.last_rolling.y;
      field[f++] = batch_.last_rolling.z;
    }
    while (f < 4 * kRecordChunks) field[f++] = batch_.last_pad;
  }

  // Four lanes' rows of four floats into four fields' columns.
  [[gnu::always_inline]] static void Transpose(Floats4* r) {
    using Index = int __attribute__((vector_size(16)));
    const Floats4 t0 = __builtin_shuffle(r[0], r[1], Index{0, 4, 1, 5});
    const Floats4 t1 = __builtin_shuffle(r[2], r[3], Index{0, 4, 1, 5});
    const Floats4 t2 = __builtin_shuffle(r[0], r[1], Index{2, 6, 3, 7});
    const Floats4 t3 = __builtin_shuffle(r[2], r[3], Index{2, 6, 3, 7});
    r[0] = __builtin_shuffle(t0, t1, Index{0, 1, 4, 5});
    r[1] = __builtin_shuffle(t0, t1, Index{2, 3, 6, 7});
    r[2] = __builtin_shuffle(t2, t3, Index{0, 1, 4, 5});
    r[3] = __builtin_shuffle(t2, t3, Index{2, 3, 6, 7});
  }

  // The lanes' ledger records into the batch, four lanes at a time: 16 B
  // loads, transposed, and 16 B stores (copied float by float as each
  // contact is queued, they cost the 20k yardstick 1.07x: bench/RESULTS.md,
  // "Engine yardstick: settled bed"). A batch's last lanes repeat its last
  // record.
  [[gnu::always_inline]] void LoadLedgerRecords() {
    float* field[4 * kRecordChunks];
    RecordFields(field);
    const int count = batch_.count;
    for (int g = 0; g < count; g += 4) {
      const std::byte* rec[4];
      for (int m = 0; m < 4; ++m)
        rec[m] = reinterpret_cast<const std::byte*>(ledger_[std::min(g + m, count - 1)]);
      for (int c = 0; c < kRecordChunks; ++c) {
        Floats4 r[4];
        for (int m = 0; m < 4; ++m) std::memcpy(&r[m], rec[m] + c * sizeof(Floats4), sizeof r[m]);
        Transpose(r);
        for (int f = 0; f < 4; ++f) std::memcpy(field[4 * c + f] + g, &r[f], sizeof r[f]);
      }
    }
  }

  // The batch's new ledger records (the contact law's, in the arrays it read
  // the last ones from) to the lanes' records, four lanes at a time, as
  // LoadLedgerRecords.
  [[gnu::always_inline]] void StoreLedgerRecords() {
    float* field[4 * kRecordChunks];
    RecordFields(field);
    const int count = batch_.count;
    for (int g = 0; g < count; g += 4) {
      const int lanes = std::min(4, count - g);
      for (int c = 0; c < kRecordChunks; ++c) {
        Floats4 r[4];
        for (int f = 0; f < 4; ++f) std::memcpy(&r[f], field[4 * c + f] + g, sizeof r[f]);
        Transpose(r);
        for (int m = 0; m < lanes; ++m)
          std::memcpy(reinterpret_cast<std::byte*>(ledger_[g + m]) + c * sizeof(Floats4), &r[m],
                      sizeof r[m]);
      }
    }
  }

  const StepConstants constants_;
  State& s_;
  Dissipation* const lost_;
  double* const max_ratio_;
  Share* const shares_;
  const int32_t* const share_slot_;
  TraceLanes* const trace_;
  ContactBatch batch_{};
  size_t first_[kContactLanes];
  int64_t second_[kContactLanes];
  Ledger* ledger_[kContactLanes];
  Vec3* spring_[kContactLanes];
  Vec3* rolling_spring_[kContactLanes];
};

}  // namespace segfill::detail
