// The neighbours stage (engine/contact_rebuild.cc): the particles
// renumbered by cell without changing the motion, each particle's own half
// skin, no touching pair missed, the pending dissipation kept over a
// rebuild, and the storage refilled in place.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <limits>
#include <random>
#include <vector>

#include "neighbor_search.h"
#include "pile.h"
#include "step.h"
#include "test_scenes.h"

namespace segfill {
namespace {

// Reordering renumbers the particles but must not change the motion: the
// same pile with and without it agrees particle by particle (by id) to
// rounding (the sums run in another order), and the history carried over
// keeps the friction work the same.
TEST(ContactRebuild, ReorderingTheParticlesDoesNotChangeTheMotion) {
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
TEST(ContactRebuild, ARebuildNumbersTheParticlesByCellLongestAxisSlowest) {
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
TEST(ContactRebuild, TheDissipationBookedDoesNotDependOnHowOftenTheListIsRebuilt) {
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
TEST(ContactRebuild, AMovingParticleKeepsItsListForTheStepsItsOwnSkinIsSizedFor) {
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
TEST(ContactRebuild, EveryTouchingPairIsListedWithSkinsOfTheirOwn) {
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

// A rebuild refills the contact list, the pair records and its own scratch in
// the storage they already have (engine/refill.h): rebuilt at the same
// positions, nothing moves in memory, the particles' arrays included (they
// are renumbered in place). A rebuild that freed and reallocated them let
// the heap fragment.
TEST(ContactRebuild, ARebuildRefillsTheStorageItAlreadyHas) {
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

}  // namespace
}  // namespace segfill
