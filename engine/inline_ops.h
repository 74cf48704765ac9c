// Small operations of the step's particle loops (kick and drift, force
// stage, contact batcher), always inlined: as Eigen calls they are calls in
// the large loops.
#pragma once

#include <cstddef>
#include <cstdint>

#include "model.h"

namespace segfill::detail {

// True when every component of a and b is finite (x - x is 0 unless x is
// infinite or NaN), inline: Eigen's allFinite is a call in the large loops.
[[gnu::always_inline]] inline bool BothFinite(const Vec3& a, const Vec3& b) {
  const Vec3 zero = (a - a) + (b - b);
  return zero.x() + zero.y() + zero.z() == 0.0;
}

// *to += c from, component by component, inline (Eigen's += of a scaled
// vector is a call in the large loops).
[[gnu::always_inline]] inline void AddScaled(double c, const Vec3& from, Vec3* to) {
  to->x() += c * from.x();
  to->y() += c * from.y();
  to->z() += c * from.z();
}

// *first = i when i comes before it (-1: none yet).
inline void KeepFirst(size_t i, int64_t* first) {
  if (*first < 0 || static_cast<int64_t>(i) < *first) *first = static_cast<int64_t>(i);
}

}  // namespace segfill::detail
