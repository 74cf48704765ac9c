#include "chunk_plan.h"

#include <cstdint>

#include "refill.h"

namespace segfill::detail {

std::vector<double> CostBefore(const ContactList& cl, const std::vector<double>& block_seconds,
                               size_t n, size_t block, size_t blocks) {
  const bool timed =
      block_seconds.size() == blocks && std::all_of(block_seconds.begin(), block_seconds.end(),
                                                    [](double seconds) { return seconds > 0.0; });
  std::vector<double> cost_before(blocks + 1, 0.0);
  for (size_t b = 0; b < blocks; ++b) {
    const size_t begin = b * block, end = std::min(n, (b + 1) * block);
    const auto work = static_cast<double>(cl.row[end] - cl.row[begin] + cl.wall_row[end] -
                                          cl.wall_row[begin] + static_cast<int32_t>(end - begin));
    cost_before[b + 1] = cost_before[b] + (timed ? block_seconds[b] : work);
  }
  return cost_before;
}

std::pair<size_t, size_t> ThreadBlocks(const std::vector<double>& cost_before, int t, int threads) {
  const size_t blocks = cost_before.size() - 1;
  const auto split = [&](int k) -> size_t {
    if (k <= 0) return 0;
    if (k >= threads) return blocks;
    // the block boundary nearest to k / threads of the cost
    const double target = cost_before.back() * k / threads;
    const auto at = std::lower_bound(cost_before.begin(), cost_before.end() - 1, target);
    const auto b = static_cast<size_t>(at - cost_before.begin());
    return b > 0 && target - cost_before[b - 1] < cost_before[b] - target ? b - 1 : b;
  };
  return {split(t), split(t + 1)};
}

std::pair<size_t, size_t> ThreadParticles(const Workspace& ws, size_t n, int t, int threads) {
  const std::vector<size_t>& begin = ws.thread_begin;
  const auto k = static_cast<size_t>(t);
  if (begin.size() == static_cast<size_t>(threads) + 1 && begin.back() == n)
    return {begin[k], begin[k + 1]};
  const auto share = [&](size_t m) { return n * m / static_cast<size_t>(threads); };
  return {share(k), share(k + 1)};
}

const ChunkPlan& PlanChunks(const State& s, Workspace* ws) {
  const ContactList& cl = s.contacts;
  const size_t n = s.size(), chunks = BlockCount(n);
  ChunkPlan& plan = ws->chunk_plan;
  if (plan.list == cl.partner.data() && plan.pairs == cl.partner.size() &&
      plan.rebuilds == s.neighbor_rebuilds && plan.drift_through.size() == chunks)
    return plan;
  plan.drift_through.resize(chunks);
  plan.gather_after.resize(chunks);
  // the share records, block by block in pair order
  const size_t block = ForceBlockSize(n);
  ResizeForRefill(&plan.record_slot, cl.partner.size());
  int32_t shares = 0;
  for (size_t begin = 0; begin < n; begin += block) {
    const size_t end = std::min(n, begin + block);
    for (int32_t k = cl.row[begin]; k < cl.row[end]; ++k) {
      const bool later = static_cast<size_t>(cl.partner[static_cast<size_t>(k)]) >= end;
      plan.record_slot[static_cast<size_t>(k)] = later ? shares++ : -1;
    }
  }
  plan.share_records = static_cast<size_t>(shares);
  for (size_t c = 0; c < chunks; ++c) {
    const size_t begin = c * kBlock, end = std::min(n, (c + 1) * kBlock);
    size_t last = end - 1, first = begin;
    // a row's partners come after it, a particle's pairs' first bodies before it
    for (int32_t k = cl.row[begin]; k < cl.row[end]; ++k)
      last = std::max(last, static_cast<size_t>(cl.partner[static_cast<size_t>(k)]));
    for (size_t j = begin; j < end; ++j) {
      if (cl.partner_row[j] == cl.partner_row[j + 1]) continue;
      const int32_t k = cl.partner_pair[static_cast<size_t>(cl.partner_row[j])];
      first = std::min(first, static_cast<size_t>(cl.owner[static_cast<size_t>(k)]));
    }
    plan.drift_through[c] = last / kBlock;
    plan.gather_after[c] = first / kBlock;
  }
  plan.list = cl.partner.data();
  plan.pairs = cl.partner.size();
  plan.rebuilds = s.neighbor_rebuilds;
  return plan;
}

}  // namespace segfill::detail
