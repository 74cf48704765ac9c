// How the force stage cuts the particles: chunks of kBlock particles (the
// deterministic reductions' blocks, the unit of the fused drift and gather),
// blocks of ForceBlockSize particles (a block's pairs add to both particles
// when both lie in it), the threads' shares of the blocks, and the chunk
// plan of a contact list (ChunkPlan in engine/step.h).
#pragma once

#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

#include "state.h"
#include "step.h"

namespace segfill::detail {

// Rows per block of the deterministic reductions: sums are formed per block
// in a fixed order, then over blocks, whatever the thread count.
inline constexpr size_t kBlock = 256;

inline size_t BlockCount(size_t n) { return (n + kBlock - 1) / kBlock; }

// Particles per block of the force stage, for n particles: a sixteenth of
// them, in whole reduction blocks. A pair whose second particle lies beyond
// its block leaves that particle's share in its record, to be read back;
// larger blocks leave fewer (on the 20k yardstick bed a quarter of the
// candidate pairs at 256 particles per block, an eighth at its 1,280), and
// sixteen of them still spread over the threads. The size depends on n
// only, so the sums do not depend on the thread count.
inline size_t ForceBlockSize(size_t n) { return std::max(kBlock, BlockCount(n / 16) * kBlock); }

// The cost of the blocks of particles before each block, prefix sums
// (size blocks + 1): the force stage's measured seconds per block
// (Workspace::block_seconds) once every block has been timed, else its
// candidates, pair and wall, and particles.
std::vector<double> CostBefore(const ContactList& cl, const std::vector<double>& block_seconds,
                               size_t n, size_t block, size_t blocks);

// The blocks [first, last) that thread t of threads owns in the force stage:
// contiguous runs of about equal cost, so that none waits long for the
// others and each keeps the same particles (in its cache) from step to step
// and from stage to stage; a thread done early takes blocks from the back of
// another's run (BlockQueues). Which thread runs a block changes none of the
// block's sums, so the results do not depend on it.
std::pair<size_t, size_t> ThreadBlocks(const std::vector<double>& cost_before, int t, int threads);

// The particles [begin, end) of thread t of threads in the kick and drift:
// those of its blocks in the last force stage (Workspace::thread_begin)
// while the team and the particles are the same, else an equal share.
std::pair<size_t, size_t> ThreadParticles(const Workspace& ws, size_t n, int t, int threads);

// The chunks of kBlock particles the force stage runs in, for the contact
// list (Workspace::chunk_plan): through which chunk its rows' partners reach,
// and from which chunk on rows list pairs with its particles; and the share
// records' slots. Made again only for a new list.
const ChunkPlan& PlanChunks(const State& s, Workspace* ws);

}  // namespace segfill::detail
