#include "step.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "chute_packing.h"
#include "contact_laws.h"
#include "neighbor_search.h"
#include "size_distribution.h"
#include "test_scenes.h"

namespace segfill {
namespace {

// n spheres of 3-9 mm packed at random in a 5 cm box with walls, under
// gravity, thrown (velocity components up to 0.15 m/s) and spinning: within
// the first hundred steps they collide with each other and with the walls.
v1::Scene Pile(int n, double friction, double alpha, v1::RollingModel rolling) {
  v1::Scene scene = TwoMaterialScene(5e6, 0.3, friction, alpha);
  scene.mutable_gravity()->set_z(-9.81);
  scene.mutable_rolling()->set_model(rolling);
  for (auto& m : *scene.mutable_materials())
    m.set_epsd_rolling_friction(rolling == v1::ROLLING_EPSD ? 0.1 : 0.0);
  auto* box = scene.add_walls();
  box->set_material("wall");
  box->mutable_box()->mutable_max()->set_x(0.05);
  box->mutable_box()->mutable_max()->set_y(0.05);
  box->mutable_box()->mutable_max()->set_z(0.5);
  box->mutable_box()->set_open_top(true);
  std::mt19937_64 rng(17);
  std::vector<double> d(static_cast<size_t>(n));
  for (double& di : d) di = 0.003 + 0.006 * Uniform01(rng);
  const auto packing = PackSpheres(Vec3(0, 0, 0), Vec3(0.05, 0.05, 0.2), d, rng);
  EXPECT_TRUE(packing.error.empty());
  for (size_t i = 0; i < packing.centres.size(); ++i) {
    const Vec3& c = packing.centres[i];
    auto* p = AddParticle(&scene, c.x(), c.y(), c.z(), packing.diameters[i]);
    p->mutable_angular_velocity()->set_x(20.0 * (Uniform01(rng) - 0.5));
    p->mutable_velocity()->set_x(0.3 * (Uniform01(rng) - 0.5));
    p->mutable_velocity()->set_y(0.3 * (Uniform01(rng) - 0.5));
    p->mutable_velocity()->set_z(0.3 * (Uniform01(rng) - 0.5));
  }
  return scene;
}

void ExpectSameState(const State& a, const State& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.x[i], b.x[i]) << "particle " << i;
    ASSERT_EQ(a.v[i], b.v[i]) << "particle " << i;
    ASSERT_EQ(a.w[i], b.w[i]) << "particle " << i;
  }
}

// Pairs of particles in contact now.
int TouchingPairs(const State& s) {
  int touching = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    for (int32_t k = s.contacts.row[i]; k < s.contacts.row[i + 1]; ++k) {
      const auto j = static_cast<size_t>(s.contacts.partner[static_cast<size_t>(k)]);
      touching += (s.x[j] - s.x[i]).norm() < s.radius[i] + s.radius[j];
    }
  }
  return touching;
}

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

TEST(Step, SpecialisedStepEqualsGeneralOneWithEffectOff) {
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

TEST(Step, FrictionWithoutRollingEqualsPaperRollingWithZeroAlpha) {
  v1::Scene scene = Pile(120, 0.3, 0.0, v1::ROLLING_PAPER);
  Simulation fast(CompileOrDie(scene), 1, false);
  Simulation general(CompileOrDie(scene), 1, true);
  EXPECT_TRUE(fast.model.effects.friction);
  fast.Run(3000);
  general.Run(3000);
  ExpectSameState(fast.state, general.state);
}

class Determinism : public ::testing::TestWithParam<v1::RollingModel> {};

// Two runs of one pile that touched end bitwise equal, their dissipation
// accounts too.
void ExpectSameEnd(const State& one, const State& two) {
  EXPECT_GT(TouchingPairs(one), 0);
  ExpectSameState(one, two);
  EXPECT_EQ(one.energy.dissipated_damping, two.energy.dissipated_damping);
  EXPECT_EQ(one.energy.dissipated_friction, two.energy.dissipated_friction);
  EXPECT_EQ(one.energy.dissipated_rolling, two.energy.dissipated_rolling);
}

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

// The opening kick and drift run in the force stage, chunk by chunk, while
// no particle is about to pass its half skin, else in a pass of their own
// before it: the same operations in the same order, so the pile moves bitwise
// the same either way. Its four blocks make the chunks wait for each other
// on two threads.
TEST_P(Determinism, TheDriftInTheForceStageMovesThePileAsItsOwnPass) {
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

// A pair whose first particle is the last of one force-stage block and
// whose second is the first of the next (512 spheres: two blocks of 256)
// hands the second its share through a share record. Once the pair has
// parted, nothing acts on either sphere (no gravity): both forces are
// exactly zero, and the pair's momentum is that before the impact, zero,
// to rounding. A share record left over from the contact would push the
// second sphere on. With and without the energy ledger (which clears the
// records of the pairs that part, not of every pair apart).
TEST(Step, APairAcrossTwoBlocksLeavesNoForceWhenItParts) {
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

// Reordering renumbers the particles but must not change the motion: the
// same pile with and without it agrees particle by particle (by id) to
// rounding (the sums run in another order), and the history carried over
// keeps the friction work the same.
TEST(Step, ReorderingTheParticlesDoesNotChangeTheMotion) {
  const v1::Scene scene = Pile(400, 0.4, 4e-5, v1::ROLLING_PAPER);
  Simulation plain(CompileOrDie(scene), 1, false, std::numeric_limits<size_t>::max());
  Simulation sorted(CompileOrDie(scene), 1, false, 0);
  plain.Run(2000);
  sorted.Run(2000);
  ASSERT_GT(sorted.state.neighbor_rebuilds, 0);
  ASSERT_EQ(plain.state.size(), sorted.state.size());
  std::vector<size_t> by_id(sorted.state.size());
  for (size_t k = 0; k < sorted.state.size(); ++k)
    by_id[static_cast<size_t>(sorted.state.id[k])] = k;
  bool renumbered = false;
  for (size_t i = 0; i < plain.state.size(); ++i) {
    const size_t k = by_id[static_cast<size_t>(plain.state.id[i])];
    renumbered |= k != i;
    EXPECT_LT((plain.state.x[i] - sorted.state.x[k]).norm(), 1e-9) << "particle " << i;
    EXPECT_LT((plain.state.v[i] - sorted.state.v[k]).norm(), 1e-6) << "particle " << i;
  }
  EXPECT_TRUE(renumbered);
  EXPECT_NEAR(plain.state.energy.dissipated_friction, sorted.state.energy.dissipated_friction,
              1e-6 * plain.state.energy.dissipated_friction);
}

// A large bed is renumbered by cell (cells of the smallest diameter, the
// longest axis slowest, the shortest fastest), so that the partners of a
// pair lie within a few layers of cells of each other in memory. Spheres on
// a jittered lattice in a box long in x and short in y, listed in a random
// order: along the arrays the cells come in lexicographic order (x, then z,
// then y), and no candidate pair is farther apart in index than the
// particles of three layers of cells across x (a pair touches within a
// diameter plus the skin, less than two cells).
TEST(Step, ARebuildNumbersTheParticlesByCellLongestAxisSlowest) {
  constexpr double kDiameter = 0.004;  // m
  constexpr double kSpacing = 0.005;   // m, of the lattice
  constexpr int kAlongX = 48, kAlongY = 8, kAlongZ = 12;
  constexpr int kParticles = kAlongX * kAlongY * kAlongZ;
  std::vector<Vec3> sites;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> jitter(-0.0004, 0.0004);
  for (int i = 0; i < kAlongX; ++i)
    for (int j = 0; j < kAlongY; ++j)
      for (int k = 0; k < kAlongZ; ++k)
        sites.push_back(kSpacing * Vec3(i, j, k) + Vec3(jitter(rng), jitter(rng), jitter(rng)));
  std::shuffle(sites.begin(), sites.end(), rng);
  v1::Scene scene = TwoMaterialScene(1e7, 0.5, 0.0, 0.0);
  for (const Vec3& x : sites) AddParticle(&scene, x.x(), x.y(), x.z(), kDiameter);
  Simulation sim(CompileOrDie(scene), 1, false, 0);
  const State& s = sim.state;
  ASSERT_EQ(s.size(), static_cast<size_t>(kParticles));
  Vec3 lo = s.x[0];
  for (const Vec3& x : s.x) lo = lo.cwiseMin(x);
  const auto cell = [&](size_t i) {
    const Vec3 c = (s.x[i] - lo) / kDiameter;
    return std::array<int64_t, 3>{static_cast<int64_t>(c.x()), static_cast<int64_t>(c.z()),
                                  static_cast<int64_t>(c.y())};
  };
  for (size_t i = 1; i < s.size(); ++i) ASSERT_LE(cell(i - 1), cell(i)) << "particle " << i;
  // particles per layer of cells across x, and the widest index gap of a pair
  const double per_layer = kParticles * kDiameter / (kAlongX * kSpacing);
  int32_t widest = 0;
  for (size_t i = 0; i < s.size(); ++i)
    for (int32_t k = s.contacts.row[i]; k < s.contacts.row[i + 1]; ++k)
      widest =
          std::max(widest, s.contacts.partner[static_cast<size_t>(k)] - static_cast<int32_t>(i));
  EXPECT_GT(widest, 0);
  EXPECT_LT(widest, 3.0 * per_layer) << "particles per layer " << per_layer;
}

// Each step books its contacts' dissipation in two halves, the second at the
// next half step's velocities: from the records at the next step, or at a
// neighbour-list rebuild before the records are dropped. A pile whose list is
// rebuilt at almost every step (a 1 nm skin) moves exactly as one rebuilt
// every few hundred steps - the same contacts act in the same order - and
// its accounts differ only by rounding; had a rebuild dropped the pending
// halves, they would be short by up to half.
TEST(Step, TheDissipationBookedDoesNotDependOnHowOftenTheListIsRebuilt) {
  v1::Scene scene = Pile(400, 0.4, 4e-5, v1::ROLLING_PAPER);
  // at 1e-5 s, near the step the explicit law's dashpot limit gave this
  // pile: at the sub-cycled automatic step (3.6e-5 s) the two runs part
  // after 62 steps under either law (the lists see a pair's first touch in
  // different steps), which is the list's matter, not the ledger's
  scene.mutable_numerics()->set_time_step(1e-5);
  Simulation rare(CompileOrDie(scene));
  scene.mutable_numerics()->set_neighbor_skin(1e-9);
  Simulation every(CompileOrDie(scene));
  every.ws.particle_skins = false;  // (a moving particle's own skin would outlast a step)
  rare.Run(2000);
  every.Run(2000);
  EXPECT_LT(rare.state.neighbor_rebuilds, 20);
  EXPECT_GT(every.state.neighbor_rebuilds, 1900);
  ExpectSameState(rare.state, every.state);
  const EnergyAccounts a = ClosedEnergyAccounts(rare.model, rare.state, rare.ws);
  const EnergyAccounts b = ClosedEnergyAccounts(every.model, every.state, every.ws);
  ASSERT_GT(a.dissipated_damping, 0.0);
  ASSERT_GT(a.dissipated_friction, 0.0);
  ASSERT_GT(a.dissipated_rolling, 0.0);
  EXPECT_NEAR(b.dissipated_damping, a.dissipated_damping, 1e-10 * a.dissipated_damping);
  EXPECT_NEAR(b.dissipated_friction, a.dissipated_friction, 1e-10 * a.dissipated_friction);
  EXPECT_NEAR(b.dissipated_rolling, a.dissipated_rolling, 1e-10 * a.dissipated_rolling);
}

// A particle moving at a rebuild gets a half skin of what it travels in
// kStepsPerParticleSkin steps. Alone at 1 m/s without gravity it then
// rebuilds its list every 60 or 61 steps (the 60th step ends on the skin's
// edge, to rounding), not every 11 steps as the scene's 0.105 mm half skin
// (10.5 steps of travel) alone would have it.
TEST(Step, AMovingParticleKeepsItsListForTheStepsItsOwnSkinIsSizedFor) {
  ASSERT_EQ(kStepsPerParticleSkin, 60.0);
  v1::Scene scene = TwoMaterialScene(5e6, 0.5, 0.3, 0.0);
  AddParticle(&scene, 0.0, 0.0, 0.0, 0.004)->mutable_velocity()->set_x(1.0);  // m/s
  scene.mutable_numerics()->set_time_step(1e-5);                              // s
  scene.mutable_numerics()->set_neighbor_skin(2.0 * 10.5 * 1e-5);             // m
  Simulation own(CompileOrDie(scene)), shared(CompileOrDie(scene));
  // (the first list was built with the particle's own skin)
  shared.ws.particle_skins = false;
  RebuildContacts(shared.model, &shared.state, shared.ws);
  shared.state.neighbor_rebuilds = 0;
  own.Run(1220);
  shared.Run(1220);
  EXPECT_EQ(own.state.neighbor_rebuilds, 20);      // 1220 / 61 = 20, 1220 / 60 = 20.3
  EXPECT_EQ(shared.state.neighbor_rebuilds, 110);  // 1220 / 11 = 110.9
  ExpectSameState(own.state, shared.state);
}

// With skins of their own (wider for the fast), every pair of particles that
// touches is in the contact list at every step: a brute-force count over all
// pairs against the touching pairs listed. One particle in ten is thrown down
// at 1.5 m/s into the pile, whose skin is 0.2 mm.
TEST(Step, EveryTouchingPairIsListedWithSkinsOfTheirOwn) {
  v1::Scene scene = Pile(300, 0.4, 4e-5, v1::ROLLING_PAPER);
  for (int i = 0; i < scene.particles_size(); i += 10)
    scene.mutable_particles(i)->mutable_velocity()->set_z(-1.5);
  scene.mutable_numerics()->set_neighbor_skin(2e-4);
  Simulation sim(CompileOrDie(scene));
  const double floor = 0.5 * sim.model.numerics.neighbor_skin;
  double widest = 0.0;
  for (int step = 0; step < 800; ++step) {
    sim.Run(1);
    const State& s = sim.state;
    // every pair within r_i + r_j: the brute-force reference with no skin
    const size_t touching =
        BruteForcePairs(s.x, s.radius, std::vector<double>(s.size(), 0.0)).size();
    ASSERT_EQ(static_cast<size_t>(TouchingPairs(s)), touching) << "step " << step;
    widest = std::max(widest, *std::max_element(s.half_skin.begin(), s.half_skin.end()));
  }
  EXPECT_GT(widest, 3.0 * floor);  // the thrown particles had skins of their own
  EXPECT_GT(sim.state.neighbor_rebuilds, 5);
}

// A particle past the chute's exit waits in the column, moving with it, for
// the next rebuild of the list, but no longer than the column takes to carry
// it kReleaseLag d_min past the exit; it then starts from where the column
// has carried it, and every particle past the exit goes with it.
TEST(Step, AChuteParticleIsReleasedWithinTheLagPastTheExit) {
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
TEST(Step, PrefetchingThePartnersChangesNoMotion) {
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

// A rebuild refills the contact list, the pair records and its own scratch in
// the storage they already have (engine/refill.h): rebuilt at the same
// positions, nothing moves in memory, the particles' arrays included (they
// are renumbered in place). A rebuild that freed and reallocated them let
// the heap fragment.
TEST(Step, ARebuildRefillsTheStorageItAlreadyHas) {
  Simulation sim(CompileOrDie(Pile(400, 0.4, 4e-5, v1::ROLLING_PAPER)), 1, false, 0);
  sim.Run(10000);  // the pile has fallen onto the floor and onto itself
  ASSERT_GT(sim.state.neighbor_rebuilds, 0);
  RebuildContacts(sim.model, &sim.state, sim.ws);  // saves the pile's friction history
  ASSERT_FALSE(sim.ws.saved_history.tangential.empty());
  const ContactList& list = sim.state.contacts;
  auto storage = [&] {
    return std::vector<const void*>{
        list.row.data(),           list.partner.data(),
        list.tangential.data(),    list.partner_pair.data(),
        list.wall.data(),          list.ledger_records.data(),
        list.share_records.data(), sim.ws.saved_history.tangential.data(),
        sim.state.x.data(),        sim.state.v.data()};
  };
  const std::vector<const void*> before = storage();
  const size_t pairs = list.partner.size();
  RebuildContacts(sim.model, &sim.state, sim.ws);
  ASSERT_FALSE(Step(sim.model, &sim.state, &sim.ws).has_value());
  ASSERT_EQ(list.partner.size(), pairs);
  const std::vector<const void*> after = storage();
  EXPECT_EQ(before, after);
}

TEST(Step, HealthCheckStopsAnExplodingRun) {
  // a sphere driven into a soft floor at 100 m/s while the time step was
  // chosen for 1 cm/s: the overlap passes half the radius and the step says so
  v1::Scene scene = TwoMaterialScene(1e5, 0.5, 0.0, 0.0);
  AddFloor(&scene);
  AddParticle(&scene, 0, 0, 0.0051, 0.01)->mutable_velocity()->set_z(-100);
  scene.mutable_numerics()->set_max_impact_speed(0.01);
  Model model = CompileOrDie(scene);
  State state;
  Workspace ws;
  InitializeState(model, &state, &ws);
  std::optional<HealthError> error;
  for (int i = 0; i < 1000 && !error; ++i) error = Step(model, &state, &ws);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code, "overlap");
  EXPECT_EQ(error->quantity, "overlap");
  EXPECT_GT(error->step, 0);
}

TEST(Step, AnImpactPastTheHertzRangeIsKeptAndMeasured) {
  // a sphere (d = 1 cm) thrown at a floor at the speed whose undamped Hertz
  // peak overlap is 35 % of its diameter, with a time step for that speed:
  // past the Hertz range, short of the stop, so the run goes on and keeps
  // the peak it reached
  constexpr double kRatio = 0.35, d = 0.01, youngs = 1e6, nu = 0.25;  // -, m, Pa, -
  v1::Scene scene = TwoMaterialScene(youngs, 0.99, 0.0, 0.0);
  AddFloor(&scene);
  const double r = 0.5 * d, mass = 2500 * std::numbers::pi / 6 * d * d * d;  // m, kg
  const double e_star = youngs / (2 * (1 - nu * nu));                        // Pa, like on like
  // HertzPeakOverlap solved for the speed: delta^(5/2) = 15 m v^2 / (16 E* sqrt(R))
  const double speed =
      std::sqrt(std::pow(kRatio * d, 2.5) * 16 * e_star * std::sqrt(r) / (15 * mass));
  ASSERT_NEAR(contact::HertzPeakOverlap(mass, e_star, r, speed), kRatio * d, 1e-12);
  AddParticle(&scene, 0, 0, 1.0001 * r, d)->mutable_velocity()->set_z(-speed);
  scene.mutable_numerics()->set_max_impact_speed(speed);
  Simulation sim(CompileOrDie(scene));
  for (int i = 0; i < 20000 && sim.state.v[0].z() < 0.0; ++i) {
    ASSERT_FALSE(Step(sim.model, &sim.state, &sim.ws).has_value()) << "step " << i;
  }
  ASSERT_GT(sim.state.v[0].z(), 0.0) << "the sphere turned back";
  EXPECT_GT(sim.state.max_overlap_ratio, kHertzRangeRatio);
  EXPECT_LT(sim.state.max_overlap_ratio, kOverlapAbortRatio);
  // the sampled peak, a little short of the undamped one (e = 0.99)
  EXPECT_NEAR(sim.state.max_overlap_ratio, kRatio, 0.02 * kRatio);
}

TEST(Step, TheOverlapWarningNamesAnOverlapPastTheHertzRangeOnly) {
  EXPECT_EQ(OverlapWarning(0.0), "");
  EXPECT_EQ(OverlapWarning(kHertzRangeRatio), "");
  const std::string warning = OverlapWarning(0.326);
  EXPECT_NE(warning.find("32.6 % of the smaller diameter"), std::string::npos) << warning;
  EXPECT_NE(warning.find("stiffness_scale"), std::string::npos) << warning;
}

}  // namespace
}  // namespace segfill
