// The force stage's blocks of particles shared among its threads: each
// thread works off its own contiguous run of blocks from the front, and once
// that is done takes blocks from the back of another thread's run. So a
// thread that the host slows for a while (a vCPU lent elsewhere, another
// process on its core) does not hold the others at the stage's barrier, and
// each thread still keeps mostly the same particles from step to step.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace segfill {

class BlockQueues {
 public:
  // runs[t] = [first, last): thread t's own blocks
  explicit BlockQueues(const std::vector<std::pair<size_t, size_t>>& runs) : queues_(runs.size()) {
    for (size_t t = 0; t < runs.size(); ++t)
      queues_[t].run.store(uint64_t{runs[t].first} << 32 | runs[t].second,
                           std::memory_order_relaxed);
  }

  // Thread t's next block: the front of its own run, else the back of the
  // next thread's with blocks left (t + 1, t + 2, ...); -1 when every run
  // is done. Safe to call from all threads at once: each block is handed
  // out once. taken_from_others counts the blocks t took from other runs.
  int64_t Next(size_t t, int64_t* taken_from_others = nullptr) {
    const size_t threads = queues_.size();
    if (t < threads) {
      if (const int64_t b = Take(&queues_[t].run, /*front=*/true); b >= 0) return b;
    }
    for (size_t k = 1; k <= threads; ++k) {
      const size_t other = (t + k) % threads;
      if (other == t) continue;
      if (const int64_t b = Take(&queues_[other].run, /*front=*/false); b >= 0) {
        if (taken_from_others != nullptr) ++*taken_from_others;
        return b;
      }
    }
    return -1;
  }

 private:
  // a run as one word, first block << 32 | end block, so that its owner
  // (at the front) and a thief (at the back) cannot both take its last block
  struct alignas(64) Queue {
    std::atomic<uint64_t> run{0};
  };

  static int64_t Take(std::atomic<uint64_t>* run, bool front) {
    uint64_t now = run->load(std::memory_order_relaxed);
    for (;;) {
      const uint64_t first = now >> 32, last = now & 0xffffffffu;
      if (first >= last) return -1;
      const uint64_t left = front ? (first + 1) << 32 | last : first << 32 | (last - 1);
      if (run->compare_exchange_weak(now, left, std::memory_order_acq_rel))
        return static_cast<int64_t>(front ? first : last - 1);
    }
  }

  std::vector<Queue> queues_;
};

}  // namespace segfill
