#include "kick_drift.h"

#include <omp.h>

#include <cmath>

#include "chunk_plan.h"

namespace segfill::detail {

void KickAndDriftAll(State& s, const Workspace& ws, double dt, bool rotation, DriftSkin* skin,
                     int64_t* bad) {
  const size_t n = s.size();
#pragma omp parallel num_threads(ws.threads)
  {
    DriftSkin skin_here;
    int64_t bad_here = -1;
    const auto [begin, end] = ThreadParticles(ws, n, omp_get_thread_num(), omp_get_num_threads());
    for (size_t i = begin; i < end; ++i) {
      KickAndDrift(s, i, dt, rotation, &skin_here, &bad_here);
    }
#pragma omp critical
    {
      *skin |= skin_here;
      if (bad_here >= 0) KeepFirst(static_cast<size_t>(bad_here), bad);
    }
  }
}

bool NextDriftStaysWithinSkin(const DriftSkin& skin, double max_acceleration2, double dt) {
  return !skin.beyond && skin.slack > dt * dt * std::sqrt(max_acceleration2) + 1e-12;
}

}  // namespace segfill::detail
