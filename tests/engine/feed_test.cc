// The feed stage (engine/feed.cc): chute particles released within the lag
// past the exit, from where the column carried them.
#include "feed.h"

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>

#include "test_scenes.h"

namespace segfill {
namespace {

// A particle past the chute's exit waits in the column, moving with it, for
// the next rebuild of the list, but no longer than the column takes to carry
// it kReleaseLag d_min past the exit; it then starts from where the column
// has carried it, and every particle past the exit goes with it.
TEST(Feed, AChuteParticleIsReleasedWithinTheLagPastTheExit) {
  Simulation sim(CompileOrDie(testing::TinyFilling()));
  const Feeder& feeder = sim.model.feeder;
  const double dt = sim.model.numerics.time_step;
  const double lag = kReleaseLag * sim.model.d_min;  // m
  const auto column = static_cast<int64_t>(feeder.column.size());
  int64_t releases = 0;
  while (sim.state.next_feed < column && sim.state.time < 0.3) {
    const int64_t first = sim.state.next_feed;
    const size_t particles = sim.state.size();
    sim.Run(1);
    const State& s = sim.state;
    ASSERT_EQ(s.feed_blocked_time, 0.0);
    // the first particle still in the column has not waited out the lag
    if (s.next_feed < column) {
      EXPECT_GT(feeder.release_time[static_cast<size_t>(s.next_feed)],
                s.feed_clock - lag / feeder.feed_velocity - 1e-12);
    }
    for (int64_t k = first; k < s.next_feed; ++k) {
      const auto uk = static_cast<size_t>(k);
      const size_t i = particles + static_cast<size_t>(k - first);  // appended in order
      EXPECT_LE(feeder.release_time[uk], s.feed_clock);
      EXPECT_EQ(s.x[i].z(), feeder.column[uk].position.z() - feeder.feed_velocity * s.feed_clock);
      EXPECT_LE(feeder.exit_height - s.x[i].z(), lag + feeder.feed_velocity * dt + 1e-12);
    }
    releases += s.next_feed > first ? 1 : 0;
  }
  ASSERT_GT(sim.state.next_feed, 20);
  EXPECT_LT(releases, sim.state.next_feed);  // some left together
}

}  // namespace
}  // namespace segfill
