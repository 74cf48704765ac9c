// The force stage's records and the energy ledger's bookings: the share
// record of a pair whose second particle lies in a later block, the
// ledger's record of a contact's dissipative forces, and the booking of a
// record's pending half of the dissipation. The force stage inlines all of
// it (engine/force_stage.cc, engine/block_contacts.h).
#pragma once

#include <cstddef>
#include <type_traits>
#include <vector>

#include "model.h"
#include "refill.h"
#include "state.h"
#include "step.h"

namespace segfill::detail {

// Dissipation of one step, J, by mechanism; summed per block.
struct Dissipation {
  double damping = 0.0;
  double friction = 0.0;
  double rolling = 0.0;
  void operator+=(const Dissipation& o) {
    damping += o.damping;
    friction += o.friction;
    rolling += o.rolling;
  }
  void BookInto(EnergyAccounts* accounts) const {
    accounts->dissipated_damping += damping;
    accounts->dissipated_friction += friction;
    accounts->dissipated_rolling += rolling;
  }
};

struct Absent {};

// What the force stage keeps of a pair whose second particle lies in a later
// block: that particle's share of the contact's forces, from the first
// particle's side, with only the fields the effects need. A candidate out of
// contact holds zeros.
template <bool kFriction, RollingKind kRolling>
struct ShareRecord {
  Vec3 normal;          // unit, first particle towards the second
  double normal_force;  // f_n >= 0, N
  [[no_unique_address]] std::conditional_t<kFriction, Vec3, Absent> tangential;  // F_t, N
  [[no_unique_address]] std::conditional_t<kRolling != RollingKind::kNone, Vec3, Absent>
      rolling;  // rolling moment, N m

  void Clear() {
    normal.setZero();
    normal_force = 0.0;
    if constexpr (kFriction) tangential.setZero();
    if constexpr (kRolling != RollingKind::kNone) rolling.setZero();
  }
};

// What the energy ledger keeps of one contact (a pair's, from the first
// particle's side, or a wall's) for the second half of its dissipation, with
// only the fields the effects need, in single precision and padded to whole
// 16 B (48 B for Hertz-Mindlin with rolling, 88 B in double precision,
// which the 200k bed streams from memory each step): the batcher moves four
// lanes' records at a time in 16 B pieces, transposed, between the records
// and the batch (ContactBatcher::LoadLedgerRecords). The booking's relative
// rounding, about 6e-8, is far below the ledger's other errors
// (docs/validation.md). A candidate out of contact holds zeros.
template <bool kFriction, RollingKind kRolling>
struct alignas(16) LedgerRecord {
  using Vec3f = Eigen::Vector3f;
  Vec3f normal;   // unit, first particle towards the second
  float damping;  // f_n - f_elastic, N
  float slide;    // 1 when F_t sat on the Coulomb limit, else 0
  [[no_unique_address]] std::conditional_t<kFriction, Vec3f, Absent> tangential;  // F_t, N
  [[no_unique_address]] std::conditional_t<kRolling != RollingKind::kNone, Vec3f, Absent>
      rolling;  // rolling moment, N m

  // (no short cut: a branch here mispredicts in the force stage's sorting)
  bool acting() const {
    return static_cast<bool>(static_cast<int>(normal.x() != 0.0f) |
                             static_cast<int>(normal.y() != 0.0f) |
                             static_cast<int>(normal.z() != 0.0f));
  }
  void Clear() {
    normal.setZero();
    damping = 0.0f, slide = 0.0f;
    if constexpr (kFriction) tangential.setZero();
    if constexpr (kRolling != RollingKind::kNone) rolling.setZero();
  }
};
// the floats in the order ContactBatcher::RecordFields names them, then the pad
static_assert(sizeof(LedgerRecord<true, RollingKind::kPaper>) == 48);
static_assert(sizeof(LedgerRecord<true, RollingKind::kNone>) == 32);
static_assert(sizeof(LedgerRecord<false, RollingKind::kPaper>) == 32);
static_assert(sizeof(LedgerRecord<false, RollingKind::kNone>) == 32);

// The records of a buffer of the contact list, count of them: as they are
// when it holds count (the ledger's: the last step's, with their second
// halves of dissipation pending), else zeros (nothing pending: a fresh list).
template <typename Record>
Record* RecordsIn(std::vector<std::byte>* buffer, size_t count) {
  const size_t bytes = count * sizeof(Record);
  if (buffer->size() != bytes) AssignForRefill(buffer, bytes, std::byte{0});
  return reinterpret_cast<Record*>(buffer->data());
}

// How the bodies of a contact move against each other: v_rel = v_i - v_j,
// spin_arms = r_i w_i + r_j w_j (the contact point's velocity from spin is
// spin_arms x n; friction), w_rel = w_i - w_j (a wall's side zero). The
// fields an effect does not use stay zero. PairMotion and WallMotion are
// always inlined: the force stage's loop is past GCC's inlining budget, and
// as calls they cost 17 % more instructions per step (callgrind).
struct RelativeMotion {
  Vec3 v_rel = Vec3::Zero();      // m/s
  Vec3 spin_arms = Vec3::Zero();  // m/s
  Vec3 w_rel = Vec3::Zero();      // rad/s
};

// Particles: the State, or the arrays' addresses (ContactArrays).
template <bool kFriction, RollingKind kRolling, typename Particles>
[[gnu::always_inline]] inline RelativeMotion PairMotion(const Particles& s, size_t i, size_t j) {
  RelativeMotion m;
  m.v_rel = s.v[i] - s.v[j];
  if constexpr (kFriction) m.spin_arms = s.radius[i] * s.w[i] + s.radius[j] * s.w[j];
  if constexpr (kRolling != RollingKind::kNone) m.w_rel = s.w[i] - s.w[j];
  return m;
}

template <bool kFriction, RollingKind kRolling>
[[gnu::always_inline]] inline RelativeMotion WallMotion(const State& s, size_t i) {
  RelativeMotion m;
  m.v_rel = s.v[i];
  if constexpr (kFriction) m.spin_arms = s.radius[i] * s.w[i];
  if constexpr (kRolling != RollingKind::kNone) m.w_rel = s.w[i];
  return m;
}

// Velocity Verlet changes the kinetic energy over a step by dt F(t).v(t),
// and v(t) is the mean of the half-step velocities v(t - dt/2) and
// v(t + dt/2). So a contact's dissipative forces are booked in two halves:
// at the velocities the contact stage sees when it computes them, and at the
// next half step's, when the next step's contact stage (or a rebuild) comes
// to the record. For a contact that still touches the contact law books both
// (ContactBatch::lost_damping); this books the second of one that parted (or
// of every record, at a rebuild): weight (s) times the power of rec's
// dissipative forces at the bodies' motion now.
template <bool kFriction, RollingKind kRolling>
inline void BookPending(const LedgerRecord<kFriction, kRolling>& rec, const RelativeMotion& m,
                        double weight, Dissipation* lost) {
  const Vec3 normal = rec.normal.template cast<double>();
  lost->damping += weight * static_cast<double>(rec.damping) * normal.dot(m.v_rel);
  if constexpr (kFriction) {
    const Vec3 tangential = rec.tangential.template cast<double>();
    const double power = tangential.dot(m.v_rel + m.spin_arms.cross(normal));
    const auto slide = static_cast<double>(rec.slide);
    lost->friction -= slide * weight * power;
    lost->damping -= (1.0 - slide) * weight * power;
  }
  if constexpr (kRolling != RollingKind::kNone)
    lost->rolling -= weight * rec.rolling.template cast<double>().dot(m.w_rel);
}

// A candidate out of contact: nothing acts (its records, when given, are
// cleared: a record that does not act is known to be zeros), the history
// springs relax.
template <bool kFriction, RollingKind kRolling>
void ClearContact(ShareRecord<kFriction, kRolling>* share,
                  LedgerRecord<kFriction, kRolling>* ledger, Vec3* spring, Vec3* rolling_spring) {
  if (share != nullptr) share->Clear();
  if (ledger != nullptr) ledger->Clear();
  if constexpr (kFriction) spring->setZero();
  if constexpr (kRolling == RollingKind::kEpsd) rolling_spring->setZero();
}

// The dissipation still pending in the records of the contact list (the
// second halves of the last force stage's), booked at the current
// velocities; zero for a fresh list or without the ledger.
Dissipation PendingDissipation(const Model& model, const State& s, const Workspace& ws);

}  // namespace segfill::detail
