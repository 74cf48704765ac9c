// Buffers refilled at every neighbour-list rebuild keep their storage from one
// rebuild to the next, so that a run allocates only while its arrays grow.
// std::vector's own growth would not do: resize past the capacity doubles it
// and holds old and new storage while it copies (3x the size at the peak),
// and freeing at each rebuild lets glibc's heap fragment (20,000 steps of the
// 20k settled bed peaked at 1,218 B per particle against 790 B held).
#pragma once

#include <algorithm>
#include <cstddef>

namespace segfill {

// Room kept beyond a buffer's size when it grows: 1/kRefillSlackDivisor of
// it, so that a filling that adds a particle every few dozen steps grows its
// lists every few percent instead of at each rebuild.
inline constexpr size_t kRefillSlackDivisor = 32;

// Resizes v to n elements for a refill: the old contents are not kept when it
// must grow (the old storage is freed before the new one is taken), nor
// otherwise promised; the caller writes every element.
template <typename Vector>
void ResizeForRefill(Vector* v, size_t n) {
  if (n > v->capacity()) {
    Vector().swap(*v);
    v->reserve(n + n / kRefillSlackDivisor);
  }
  v->resize(n);
}

// ResizeForRefill, then every element set to value.
template <typename Vector, typename Value>
void AssignForRefill(Vector* v, size_t n, const Value& value) {
  ResizeForRefill(v, n);
  std::fill(v->begin(), v->end(), value);
}

}  // namespace segfill
