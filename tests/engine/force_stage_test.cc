// The force stage (engine/force_stage.cc and the block stage it inlines):
// the rolling laws through it against closed forms, the stage specialised
// on a scene's effects against the general one, and its bitwise
// determinism over threads, stolen blocks, prefetching, the energy ledger
// and pairs that part across blocks.
#include "force_stage.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>

#include "pile.h"
#include "test_scenes.h"

namespace segfill {
namespace {

// A sphere resting on a floor, spinning about y at 1000 rad/s.
v1::Scene SpinningOnFloor(double friction, double alpha) {
  v1::Scene scene = TwoMaterialScene(4.9e9, 0.0799, friction, alpha);
  scene.mutable_gravity()->set_z(-9.81);
  scene.mutable_rolling()->set_model(v1::ROLLING_PAPER);
  AddFloor(&scene);
  AddParticle(&scene, 0, 0, 0.005, 0.01)->mutable_angular_velocity()->set_y(1000.0);
  return scene;
}

TEST(RollingFriction, SpinDecaysAsThePapersLawSays) {
  // frictionless floor: I dw/dt = -alpha w^2 R m g, so w(t) = w0 / (1 + k w0 t),
  // k = alpha R m g / I = 2.5 alpha g / R (I = 0.4 m R^2); the alumina alpha
  const double alpha = 8e-5, r = 0.005, w0 = 1000.0;
  Simulation sim(CompileOrDie(SpinningOnFloor(0.0, alpha)));
  sim.Run(2000);  // let the contact settle under gravity
  const double t0 = sim.state.time, w_start = sim.state.w[0].y();
  sim.Run(20000);
  const double k = 2.5 * alpha * 9.81 / r;
  const double t = sim.state.time - t0;
  EXPECT_NEAR(sim.state.w[0].y(), w_start / (1.0 + k * w_start * t), 0.01 * sim.state.w[0].y());
  EXPECT_LT(w_start, w0);
}

// With a huge shape coefficient the moment would flip the spin within one
// step: the limiter must stop it at zero instead. With friction the Mindlin
// spring, loaded while the sphere slid, recoils once the spin has stopped:
// that elastic recoil is the only reversal allowed: at most the spring's
// energy (mu m g)^2 / (2 S_t) turned into spin, w = mu m g / sqrt(S_t I).
class RollingLimiter : public ::testing::TestWithParam<double> {};

TEST_P(RollingLimiter, SpinningSphereOnPlaneNeverReverses) {
  const double friction = GetParam();
  Simulation sim(CompileOrDie(SpinningOnFloor(friction, 10.0)));
  const double r = 0.005, mass = 2500 * M_PI / 6 * 1e-6, weight = mass * 9.81;
  const double e_star = 4.9e9 / (2 * (1 - 0.0625)), g_star = 4.9e9 / (4 * 1.75 * 1.25);
  const double overlap = std::pow(weight / (4.0 / 3.0 * e_star * std::sqrt(r)), 2.0 / 3.0);
  const double s_t = 8 * g_star * std::sqrt(r * overlap);
  const double recoil = friction * weight / std::sqrt(s_t * 0.4 * mass * r * r);
  double previous = 1000.0;
  // the paper's law alone gives w0 / (1 + k w0 t) -> 1 / (k t), with
  // k = alpha R m g / I = 2.5 alpha g / R; rolling without slip (friction)
  // spins the mass too, I -> I + m R^2 = 1.4 m R^2. The limiter may only slow
  // the first steps, where the law would reverse the spin; it must not stall it.
  const double k = 2.5 * 10.0 * 9.81 / r * (friction > 0.0 ? 0.4 / 1.4 : 1.0);
  for (int i = 0; sim.state.time < 0.02; ++i) {
    sim.Run(1);
    const double w = sim.state.w[0].y();
    ASSERT_GE(w, -recoil) << "spin reversed at step " << i;
    if (friction == 0.0) {
      ASSERT_LE(w, previous) << "spin grew at step " << i;
    }
    previous = w;
  }
  EXPECT_LT(std::abs(sim.state.w[0].y()), 1.05 / (k * sim.state.time));
  EXPECT_LT(std::abs(sim.state.v[0].x()), 0.05);
}

INSTANTIATE_TEST_SUITE_P(Friction, RollingLimiter, ::testing::Values(0.0, 0.3));

TEST(ForceStage, SpecialisedStepEqualsGeneralOneWithEffectOff) {
  // no friction and no shape coefficient: the specialised step skips
  // tangential history, rolling and rotation; the general step computes them
  // with zero coefficients. Both must give the same numbers.
  for (auto rolling : {v1::ROLLING_PAPER, v1::ROLLING_NONE}) {
    const v1::Scene scene = Pile(120, 0.0, 0.0, rolling);
    Simulation fast(CompileOrDie(scene), 1, false);
    Simulation general(CompileOrDie(scene), 1, true);
    EXPECT_FALSE(fast.model.effects.friction);
    EXPECT_EQ(fast.model.effects.rolling, RollingKind::kNone);
    fast.Run(3000);
    general.Run(3000);
    ExpectSameState(fast.state, general.state);
  }
}

TEST(ForceStage, FrictionWithoutRollingEqualsPaperRollingWithZeroAlpha) {
  v1::Scene scene = Pile(120, 0.3, 0.0, v1::ROLLING_PAPER);
  Simulation fast(CompileOrDie(scene), 1, false);
  Simulation general(CompileOrDie(scene), 1, true);
  EXPECT_TRUE(fast.model.effects.friction);
  fast.Run(3000);
  general.Run(3000);
  ExpectSameState(fast.state, general.state);
}

class Determinism : public ::testing::TestWithParam<v1::RollingModel> {};

// A pile run on 1 and on threads threads ends bitwise equal.
void ExpectSameAsOnOneThread(v1::RollingModel rolling, size_t spatial_sort_min_particles,
                             int threads) {
  const v1::Scene scene = Pile(400, 0.4, 4e-5, rolling);
  Simulation one(CompileOrDie(scene), 1, false, spatial_sort_min_particles);
  Simulation many(CompileOrDie(scene), threads, false, spatial_sort_min_particles);
  one.Run(2000);
  many.Run(2000);
  EXPECT_GT(one.state.neighbor_rebuilds, 0);
  ExpectSameEnd(one.state, many.state);
}

TEST_P(Determinism, SameResultForAnyThreadCount) {
  ExpectSameAsOnOneThread(GetParam(), kSpatialSortMinParticles, 2);
}

// As a large bed runs: the particles are renumbered by cell at every
// neighbour-list rebuild (the threads sort shares of the keys and merge
// them, and permute the arrays), and the contact history follows them (the
// threads save and restore shares of it). Three threads split the sort
// unevenly and merge twice.
TEST_P(Determinism, SameResultForAnyThreadCountWithTheParticlesReordered) {
  ExpectSameAsOnOneThread(GetParam(), 0, 2);
  ExpectSameAsOnOneThread(GetParam(), 0, 3);
}

// A thread whose own blocks of the force stage are done takes another's
// (BlockQueues). The blocks' measured costs are set before each step so that
// thread 1 owns one block of four and thread 0 three; thread 1 then takes
// thread 0's last block in most steps, and the pile still moves bitwise as
// on one thread.
TEST_P(Determinism, SameResultWhenAThreadTakesAnothersBlocks) {
  const v1::Scene scene = Pile(1024, 0.4, 4e-5, GetParam());
  Simulation one(CompileOrDie(scene), 1);
  Simulation two(CompileOrDie(scene), 2);
  ASSERT_EQ(two.state.size(), 1024u);  // blocks of 256 particles: four
  for (int step = 0; step < 600; ++step) {
    two.ws.block_seconds.assign(4, 1e-9);  // s
    two.ws.block_seconds[3] = 1.0;
    two.Run(1);
  }
  one.Run(600);
  EXPECT_GT(two.ws.blocks_taken_from_others, 0);
  ExpectSameEnd(one.state, two.state);
}

// A pair whose first particle is the last of one force-stage block and
// whose second is the first of the next (512 spheres: two blocks of 256)
// hands the second its share through a share record. Once the pair has
// parted, nothing acts on either sphere (no gravity): both forces are
// exactly zero, and the pair's momentum is that before the impact, zero,
// to rounding. A share record left over from the contact would push the
// second sphere on. With and without the energy ledger (which clears the
// records of the pairs that part, not of every pair apart).
TEST(ForceStage, APairAcrossTwoBlocksLeavesNoForceWhenItParts) {
  for (const bool ledger : {true, false}) {
    SCOPED_TRACE(ledger ? "with the energy ledger" : "without it");
    // elastic (with a dashpot, the non-pulling normal force falls to zero
    // before the spheres part, and so would a record left over)
    v1::Scene scene = TwoMaterialScene(1e7, 1.0, 0.3, 0.0);
    const double d = 0.01, speed = 0.05;  // m, m/s
    for (int i = 0; i < 512; ++i) {
      // 3 d apart, but spheres 255 and 256 a twentieth of d apart, closing
      const double x = i < 256 ? 3.0 * d * i : 3.0 * d * 255 + 1.05 * d + 3.0 * d * (i - 256);
      v1::Particle* p = AddParticle(&scene, x, 0.0, 0.0, d);
      if (i == 255) p->mutable_velocity()->set_x(speed);
      if (i == 256) p->mutable_velocity()->set_x(-speed);
    }
    scene.mutable_output()->set_energy_balance(ledger);
    Simulation sim(CompileOrDie(scene), 1, false, size_t{1} << 20);  // (the order kept)
    const State& s = sim.state;
    const auto gap = [&] { return (s.x[256] - s.x[255]).norm() - d; };
    int steps = 0;
    for (; steps < 200000 && gap() > 0.0; ++steps) sim.Run(1);
    ASSERT_LE(gap(), 0.0) << "no impact";
    for (; steps < 400000 && gap() <= 0.0; ++steps) sim.Run(1);
    ASSERT_GT(gap(), 0.0) << "the pair did not part";
    ASSERT_GT(s.x[256].x() - s.x[255].x(), 0.0);
    sim.Run(2);
    EXPECT_EQ(s.force[255], Vec3::Zero());
    EXPECT_EQ(s.force[256], Vec3::Zero());
    const double p = s.mass[255] * s.v[255].x() + s.mass[256] * s.v[256].x();  // kg m/s
    EXPECT_NEAR(p, 0.0, 1e-12 * s.mass[255] * speed);
    EXPECT_LT(s.v[255].x(), 0.0);  // they rebound
  }
}

// The energy ledger (output.energy_balance) books the dissipation and
// changes no force: a pile run without it moves bit for bit as with it, on
// one thread and on two (its records are then kept only for the pairs whose
// second particle lies in a later block of the force stage: the pile spans
// two), and books nothing.
TEST_P(Determinism, WithoutTheEnergyLedgerThePileMovesTheSame) {
  v1::Scene scene = Pile(400, 0.4, 4e-5, GetParam());
  Simulation with(CompileOrDie(scene), 1, false, 0);
  scene.mutable_output()->set_energy_balance(false);
  Simulation without(CompileOrDie(scene), 1, false, 0);
  Simulation without_on_two(CompileOrDie(scene), 2, false, 0);
  ASSERT_TRUE(with.model.effects.energy_ledger);
  ASSERT_FALSE(without.model.effects.energy_ledger);
  with.Run(2000);
  without.Run(2000);
  without_on_two.Run(2000);
  EXPECT_GT(with.state.neighbor_rebuilds, 0);
  EXPECT_GT(TouchingPairs(with.state), 0);
  ExpectSameState(with.state, without.state);
  ExpectSameState(with.state, without_on_two.state);
  const EnergyAccounts booked = ClosedEnergyAccounts(with.model, with.state, with.ws);
  const EnergyAccounts none = ClosedEnergyAccounts(without.model, without.state, without.ws);
  EXPECT_GT(booked.dissipated_damping, 0.0);
  EXPECT_EQ(none.dissipated_damping, 0.0);
  EXPECT_EQ(none.dissipated_friction, 0.0);
  EXPECT_EQ(none.dissipated_rolling, 0.0);
}

// With the energy ledger the contact stage clears only the springs of the
// pairs that parted in the step (their record acted), on the invariant that
// a pair out of contact holds no spring. Two spheres sheared against each
// other load their springs; pulled apart between two steps, by far less than
// their skin (the list stays), the pair parts, and its springs are let go.
TEST_P(Determinism, APairThatPartsWithItsSpringsLoadedLetsThemGo) {
  v1::Scene scene = TwoMaterialScene(5e6, 0.9, 0.5, 4e-5);
  scene.mutable_rolling()->set_model(GetParam());
  for (auto& m : *scene.mutable_materials()) m.set_epsd_rolling_friction(0.1);
  const double d = 0.004, overlap = 1e-5;  // m
  AddParticle(&scene, 0.0, 0.0, 0.0, d);
  v1::Particle* sheared = AddParticle(&scene, d - overlap, 0.0, 0.0, d);
  sheared->mutable_velocity()->set_x(-0.02);  // m/s, pressing on
  sheared->mutable_velocity()->set_y(0.05);
  sheared->mutable_angular_velocity()->set_z(10.0);  // rad/s
  Simulation sim(CompileOrDie(scene));
  ASSERT_TRUE(sim.model.effects.energy_ledger);
  sim.Run(10);
  State& s = sim.state;
  ASSERT_EQ(s.contacts.partner.size(), 1u);
  ASSERT_LT((s.x[1] - s.x[0]).norm(), d) << "still touching";
  const bool epsd = GetParam() == v1::ROLLING_EPSD;
  ASSERT_GT(s.contacts.tangential[0].norm(), 0.0);
  if (epsd) {
    ASSERT_GT(s.contacts.rolling[0].norm(), 0.0);
  }
  const int64_t rebuilds = s.neighbor_rebuilds;
  const Vec3 normal = (s.x[1] - s.x[0]).normalized();
  s.x[1] += (d - (s.x[1] - s.x[0]).norm() + 1e-6) * normal;  // 1 um apart
  sim.Run(1);
  ASSERT_EQ(s.neighbor_rebuilds, rebuilds) << "the pair parted on the same list";
  ASSERT_GT((s.x[1] - s.x[0]).norm(), d);
  EXPECT_EQ(s.contacts.tangential[0], Vec3::Zero());
  if (epsd) {
    EXPECT_EQ(s.contacts.rolling[0], Vec3::Zero());
  }
}

// Large beds prefetch the candidates' partners ahead (kPrefetchMinBytes); a
// prefetch is only a hint, so the pile, made to take that path, moves the
// same as without it.
TEST(ForceStage, PrefetchingThePartnersChangesNoMotion) {
  const v1::Scene scene = Pile(400, 0.4, 4e-5, v1::ROLLING_PAPER);
  Simulation plain(CompileOrDie(scene));
  Simulation prefetching(CompileOrDie(scene));
  ASSERT_GT(plain.ws.prefetch_min_bytes, size_t{1} << 20);  // far above this pile's
  prefetching.ws.prefetch_min_bytes = 0;
  plain.Run(2000);
  prefetching.Run(2000);
  EXPECT_GT(TouchingPairs(plain.state), 0);
  ExpectSameState(plain.state, prefetching.state);
}

INSTANTIATE_TEST_SUITE_P(Rolling, Determinism,
                         ::testing::Values(v1::ROLLING_NONE, v1::ROLLING_PAPER, v1::ROLLING_EPSD));

}  // namespace
}  // namespace segfill
