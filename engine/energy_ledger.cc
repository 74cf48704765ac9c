#include "energy_ledger.h"

#include <algorithm>
#include <cstdint>
#include <vector>

#include "chunk_plan.h"
#include "force_stage.h"

namespace segfill::detail {

namespace {

// The dissipation still pending in the records of the contact list, booked
// at the current velocities (zero for a fresh list). The threads share the
// rows out by chunks of kBlock; each chunk is summed on its own and the
// chunks in order, so the sum does not depend on the thread count.
template <bool kFriction, RollingKind kRolling, bool kLedger>
Dissipation PendingDissipation(const State& s, int threads) {
  using Ledger = LedgerRecord<kFriction, kRolling>;
  const ContactList& cl = s.contacts;
  Dissipation lost;
  if (!kLedger || cl.ledger_records.size() != cl.partner.size() * sizeof(Ledger) ||
      cl.wall_ledger_records.size() != cl.wall.size() * sizeof(Ledger))
    return lost;
  const auto* records = reinterpret_cast<const Ledger*>(cl.ledger_records.data());
  const auto* wall_records = reinterpret_cast<const Ledger*>(cl.wall_ledger_records.data());
  const double weight = cl.pending_booking_dt;
  // the list's particles (one released since it was built has no candidates)
  const size_t listed = cl.row.empty() ? 0 : cl.row.size() - 1;
  std::vector<Dissipation> chunk_lost(BlockCount(listed));
#pragma omp parallel for schedule(static) num_threads(threads)
  for (size_t chunk = 0; chunk < chunk_lost.size(); ++chunk) {
    Dissipation& here = chunk_lost[chunk];
    for (size_t i = chunk * kBlock; i < std::min(listed, (chunk + 1) * kBlock); ++i) {
      for (int32_t kk = cl.row[i]; kk < cl.row[i + 1]; ++kk) {
        const auto k = static_cast<size_t>(kk);
        const auto j = static_cast<size_t>(cl.partner[k]);
        BookPending(records[k], PairMotion<kFriction, kRolling>(s, i, j), weight, &here);
      }
      for (int32_t kk = cl.wall_row[i]; kk < cl.wall_row[i + 1]; ++kk) {
        BookPending(wall_records[static_cast<size_t>(kk)], WallMotion<kFriction, kRolling>(s, i),
                    weight, &here);
      }
    }
  }
  for (const Dissipation& here : chunk_lost) lost += here;
  return lost;
}

}  // namespace

Dissipation PendingDissipation(const Model& model, const State& s, const Workspace& ws) {
  return WithEffects(EffectiveEffects(model, ws),
                     [&]<bool kFriction, RollingKind kRolling, bool kLedger>() {
                       return PendingDissipation<kFriction, kRolling, kLedger>(s, ws.threads);
                     });
}

}  // namespace segfill::detail
