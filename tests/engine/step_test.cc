// The step's stages in order (engine/step.cc): velocity Verlet against the
// closed form of free fall, and the opening kick and drift run inside the
// force stage against their own pass (the same operations, so the same bits;
// a particle about to pass its half skin drifts in its own pass and rebuilds
// on time).
#include "step.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>

#include "pile.h"
#include "test_scenes.h"

namespace segfill {
namespace {

class StepDrift : public ::testing::TestWithParam<v1::RollingModel> {};

TEST(Step, FreeFallIsExactForConstantGravity) {
  v1::Scene scene = TwoMaterialScene(1e7, 0.5, 0.0, 0.0);
  scene.mutable_gravity()->set_z(-9.81);
  AddParticle(&scene, 0, 0, 10.0, 0.01)->mutable_velocity()->set_x(0.3);
  scene.mutable_numerics()->set_time_step(1e-4);
  Simulation sim(CompileOrDie(scene));
  sim.Run(5000);
  const double t = 0.5;
  EXPECT_NEAR(sim.state.time, t, 1e-12);
  EXPECT_NEAR(sim.state.x[0].z(), 10.0 - 0.5 * 9.81 * t * t, 1e-9);
  EXPECT_NEAR(sim.state.v[0].z(), -9.81 * t, 1e-9);
  EXPECT_NEAR(sim.state.x[0].x(), 0.3 * t, 1e-12);
}

// The opening kick and drift run in the force stage, chunk by chunk, while
// no particle is about to pass its half skin, else in a pass of their own
// before it: the same operations in the same order, so the pile moves bitwise
// the same either way. Its four blocks make the chunks wait for each other
// on two threads.
TEST_P(StepDrift, TheDriftInTheForceStageMovesThePileAsItsOwnPass) {
  const v1::Scene scene = Pile(1024, 0.4, 4e-5, GetParam());
  Simulation own_pass(CompileOrDie(scene), 1);
  own_pass.ws.fuse_drift = false;
  own_pass.Run(600);
  EXPECT_EQ(own_pass.ws.drifts_in_force_stage, 0);
  for (const int threads : {1, 2}) {
    Simulation fused(CompileOrDie(scene), threads);
    fused.Run(600);
    EXPECT_GT(fused.ws.drifts_in_force_stage, 500) << threads << " threads";
    EXPECT_EQ(fused.ws.late_rebuilds, 0);
    EXPECT_GT(fused.state.neighbor_rebuilds, 2);
    EXPECT_EQ(fused.state.neighbor_rebuilds, own_pass.state.neighbor_rebuilds);
    ExpectSameEnd(own_pass.state, fused.state);
  }
}

// While the chute feeds, a step whose feed may release a particle drifts in
// its own pass (the outlet check reads the drifted bed); the others drift
// in the force stage. The filling releases the same particles at the same
// steps either way.
TEST(Step, TheDriftInTheForceStageFillsAsItsOwnPass) {
  Simulation own_pass(CompileOrDie(testing::TinyFilling()));
  Simulation fused(CompileOrDie(testing::TinyFilling()));
  own_pass.ws.fuse_drift = false;
  int step = 0;
  for (; step < 20000 && fused.state.next_feed <= 20; ++step) {
    own_pass.Run(1);
    fused.Run(1);
    ASSERT_EQ(own_pass.state.next_feed, fused.state.next_feed) << "step " << step;
  }
  EXPECT_GT(fused.state.next_feed, 20);
  EXPECT_GT(fused.ws.drifts_in_force_stage, step / 2);
  EXPECT_EQ(fused.ws.late_rebuilds, 0);
  EXPECT_EQ(own_pass.state.neighbor_rebuilds, fused.state.neighbor_rebuilds);
  ExpectSameState(own_pass.state, fused.state);
}

// A sphere falls from rest: after k steps it has moved g dt^2 k^2 / 2
// (velocity Verlet is exact for a constant force). Its half skin is set
// between the look-ahead of step 100 (this step's displacement again,
// g dt^2 (n^2 + 2n - 1) / 2 with n = 100) and where step 101 takes it
// (g dt^2 (n + 1)^2 / 2). A look-ahead blind to the acceleration would drift
// step 101 in the force stage and find the sphere past its skin a step too
// late; the slack must cover dt^2 g, so step 101 drifts in its own pass and
// rebuilds the list, as the separate passes do.
TEST(Step, AFallingSphereRebuildsOnTheStepItPassesItsSkin) {
  const double g = 9.81, dt = 1e-4, n = 100;                     // m/s^2, s, steps
  const double half_skin = 0.5 * g * dt * dt * (n * n + 2 * n);  // m
  v1::Scene scene = TwoMaterialScene(1e7, 0.5, 0.0, 0.0);
  scene.mutable_gravity()->set_z(-g);
  AddParticle(&scene, 0, 0, 10.0, 0.01);
  scene.mutable_numerics()->set_time_step(dt);
  scene.mutable_numerics()->set_neighbor_skin(2.0 * half_skin);
  Simulation sim(CompileOrDie(scene));
  ASSERT_EQ(sim.state.half_skin[0], half_skin);
  sim.Run(100);
  EXPECT_EQ(sim.state.neighbor_rebuilds, 0);
  EXPECT_GT(sim.ws.drifts_in_force_stage, 90);
  const int64_t fused = sim.ws.drifts_in_force_stage;
  sim.Run(1);
  EXPECT_EQ(sim.state.neighbor_rebuilds, 1);
  EXPECT_EQ(sim.ws.drifts_in_force_stage, fused);  // its own pass
  sim.Run(1000);
  EXPECT_EQ(sim.ws.late_rebuilds, 0);
}

// A particle moved past its half skin between two steps (the state edited,
// as a tool may) is found by the next drift; when that drift runs in the
// force stage, the list it used was a step too old, and the step after it
// rebuilds.
TEST(Step, AParticleMovedPastItsSkinBetweenStepsRebuildsTheListAStepLater) {
  Simulation sim(CompileOrDie(Pile(400, 0.4, 4e-5, v1::ROLLING_PAPER)));
  State& s = sim.state;
  sim.Run(20);
  for (int step = 0; step < 500 && sim.ws.next_drift_within_skin != s.step; ++step) sim.Run(1);
  ASSERT_EQ(sim.ws.next_drift_within_skin, s.step);  // the next drift runs in the force stage
  // the highest particle, lifted into the free space above the pile
  const auto top = static_cast<size_t>(
      std::max_element(s.x.begin(), s.x.end(),
                       [](const Vec3& a, const Vec3& b) { return a.z() < b.z(); }) -
      s.x.begin());
  s.x[top].z() += 2.0 * s.half_skin[top];  // m
  const int64_t rebuilds = s.neighbor_rebuilds;
  sim.Run(1);
  EXPECT_EQ(sim.ws.late_rebuilds, 1);
  EXPECT_EQ(s.neighbor_rebuilds, rebuilds);
  sim.Run(1);
  EXPECT_EQ(s.neighbor_rebuilds, rebuilds + 1);
  EXPECT_EQ(sim.ws.late_rebuilds, 1);
}

INSTANTIATE_TEST_SUITE_P(Rolling, StepDrift,
                         ::testing::Values(v1::ROLLING_NONE, v1::ROLLING_PAPER, v1::ROLLING_EPSD));

}  // namespace
}  // namespace segfill
