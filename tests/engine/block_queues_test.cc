#include "block_queues.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <thread>
#include <vector>

namespace segfill {
namespace {

// All the blocks thread t is handed, in order.
std::vector<int64_t> Drain(BlockQueues* queues, size_t t, int64_t* taken_from_others) {
  std::vector<int64_t> blocks;
  for (int64_t b = queues->Next(t, taken_from_others); b >= 0;
       b = queues->Next(t, taken_from_others))
    blocks.push_back(b);
  return blocks;
}

TEST(BlockQueues, AThreadWorksOffItsOwnRunThenTakesFromTheBackOfTheOthers) {
  BlockQueues queues({{0, 3}, {3, 5}, {5, 6}});
  int64_t taken = 0;
  EXPECT_EQ(Drain(&queues, 1, &taken), (std::vector<int64_t>{3, 4, 5, 2, 1, 0}));
  EXPECT_EQ(taken, 4);
  EXPECT_EQ(queues.Next(0), -1);
  EXPECT_EQ(queues.Next(2), -1);
}

TEST(BlockQueues, AnEmptyRunStealsAtOnceAndAThreadWithoutARunStillHelps) {
  BlockQueues queues({{0, 0}, {0, 2}});
  EXPECT_EQ(queues.Next(0), 1);  // the back of thread 1's run
  EXPECT_EQ(queues.Next(1), 0);  // its front
  EXPECT_EQ(queues.Next(1), -1);
  BlockQueues one_run({{0, 2}});
  EXPECT_EQ(one_run.Next(3), 1);  // a thread the runs did not count
  EXPECT_EQ(one_run.Next(0), 0);
  EXPECT_EQ(one_run.Next(0), -1);
}

// Four threads at once, over runs of very unequal length: every block is
// handed out exactly once, and each thread counts the blocks it took from
// the others' runs.
TEST(BlockQueues, ThreadsAtOnceTakeEveryBlockExactlyOnce) {
  constexpr size_t kBlocks = 20000;
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<std::pair<size_t, size_t>> runs = {
        {0, 10}, {10, 11}, {11, 11}, {11, kBlocks}};
    BlockQueues queues(runs);
    std::vector<std::vector<int64_t>> got(4);
    std::vector<int64_t> taken(4, 0);
    std::vector<std::thread> team;
    for (size_t t = 0; t < 4; ++t)
      team.emplace_back([&, t] { got[t] = Drain(&queues, t, &taken[t]); });
    for (std::thread& thread : team) thread.join();
    std::vector<int> times(kBlocks, 0);
    for (const auto& blocks : got)
      for (const int64_t b : blocks) ++times[static_cast<size_t>(b)];
    ASSERT_TRUE(std::all_of(times.begin(), times.end(), [](int k) { return k == 1; }))
        << "trial " << trial;
    // what each thread took from the others, as it counted it
    for (size_t t = 0; t < 4; ++t) {
      const auto own = std::count_if(got[t].begin(), got[t].end(), [&](int64_t b) {
        return static_cast<size_t>(b) >= runs[t].first && static_cast<size_t>(b) < runs[t].second;
      });
      EXPECT_EQ(taken[t], static_cast<int64_t>(got[t].size()) - own) << "thread " << t;
    }
  }
}

}  // namespace
}  // namespace segfill
