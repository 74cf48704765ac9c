// Energy bookkeeping on cases whose losses are known: a bouncing sphere
// without friction (all loss in the normal dashpot), a sphere launched
// sliding (the slip phase loses 2/7 of the kinetic energy to friction), a
// rolling sphere stopped by the paper's rolling resistance, and a settling pile.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <tuple>

#include "chute_packing.h"
#include "contact_laws.h"
#include "energy_helpers.h"
#include "runner.h"
#include "size_distribution.h"
#include "test_scenes.h"

namespace segfill {
namespace {

using testing::MeasureBalance;
using testing::OneThread;

constexpr double kDiameter = 0.01;  // m
constexpr double kRadius = 0.5 * kDiameter;

v1::Scene FloorScene(double youngs, double restitution, double friction, double alpha) {
  v1::Scene scene = TwoMaterialScene(youngs, restitution, friction, alpha);
  scene.mutable_gravity()->set_z(-9.81);
  scene.mutable_rolling()->set_model(v1::ROLLING_PAPER);
  AddFloor(&scene);
  return scene;
}

double SphereMass() { return 2500 * std::numbers::pi / 6 * std::pow(kDiameter, 3); }

// a sphere dropped from 5 cm bounces on a frictionless floor for 0.5 s
TEST(EnergyBalance, BouncingSphereLosesEverythingInTheNormalDashpot) {
  for (double e : {0.0799, 0.5, 0.9}) {
    v1::Scene scene = FloorScene(4.9e8, e, 0.0, 0.0);
    AddParticle(&scene, 0, 0, 0.05 + kRadius, kDiameter);
    Simulation sim(CompileOrDie(scene));
    const int64_t steps = static_cast<int64_t>(std::ceil(0.5 / sim.model.numerics.time_step));
    sim.Run(steps);
    const auto b = MeasureBalance(sim);
    RecordProperty("error_e" + std::to_string(e), testing::Num(b.error()));
    EXPECT_NEAR(b.error(), 0.0, 0.01) << "e = " << e << ": input " << b.input << " J, now "
                                      << b.mechanical << " J, dissipated " << b.dissipated << " J";
    EXPECT_EQ(sim.state.energy.dissipated_friction, 0.0);
    EXPECT_EQ(sim.state.energy.dissipated_rolling, 0.0);
  }
}

// launched at v0 without spin on a floor with friction: slides until
// v = 5/7 v0, losing (2/7) m v0^2 / 2 to friction; then rolls on
TEST(EnergyBalance, SlipPhaseLosesTwoSeventhsOfTheKineticEnergyToFriction) {
  const double v0 = 1.0;
  v1::Scene scene = FloorScene(4.9e9, 0.5, 0.3, 0.0);
  auto* p = AddParticle(&scene, 0, 0, kRadius - 1.2e-7, kDiameter);  // near the resting overlap
  p->mutable_velocity()->set_x(v0);
  Simulation sim(CompileOrDie(scene));
  const double slip_time = 2.0 / 7.0 * v0 / (0.3 * 9.81);
  sim.Run(static_cast<int64_t>(std::ceil(3.0 * slip_time / sim.model.numerics.time_step)));
  const double expected = 2.0 / 7.0 * 0.5 * SphereMass() * v0 * v0;
  const auto& a = sim.state.energy;
  EXPECT_NEAR(a.dissipated_friction + a.dissipated_damping, expected, 0.02 * expected)
      << "friction " << a.dissipated_friction << " J, damping " << a.dissipated_damping << " J";
  const auto b = MeasureBalance(sim);
  RecordProperty("loss_over_theory",
                 testing::Num((a.dissipated_friction + a.dissipated_damping) / expected));
  RecordProperty("error", testing::Num(b.error()));
  EXPECT_NEAR(b.error(), 0.0, 0.01) << "input " << b.input << " J, now " << b.mechanical
                                    << " J, dissipated " << b.dissipated << " J";
}

// rolling without slip at 0.5 m/s, slowed by the paper's rolling moment:
// w(t) = w0 / (1 + k w0 t), k = alpha g / (1.4 R) (tests/validation/rolling_test.cc),
// kinetic energy (7/10) m v^2; the loss is the rolling account's
TEST(EnergyBalance, RollingResistanceTakesTheRollingEnergy) {
  const double v0 = 0.5, alpha = 2e-5, t = 1.0;
  v1::Scene scene = FloorScene(4.9e8, 0.5, 0.3, alpha);
  auto* p = AddParticle(&scene, 0, 0, kRadius - 5.6e-7, kDiameter);
  p->mutable_velocity()->set_x(v0);
  p->mutable_angular_velocity()->set_y(v0 / kRadius);
  Simulation sim(CompileOrDie(scene));
  sim.Run(static_cast<int64_t>(std::llround(t / sim.model.numerics.time_step)));
  const double k = alpha * 9.81 / (1.4 * kRadius);
  const double v = v0 / (1 + k * v0 / kRadius * sim.state.time);
  const double lost = 0.7 * SphereMass() * (v0 * v0 - v * v);
  const auto& a = sim.state.energy;
  RecordProperty("rolling_loss_over_theory", testing::Num(a.dissipated_rolling / lost));
  RecordProperty("error", testing::Num(MeasureBalance(sim).error()));
  EXPECT_NEAR(a.dissipated_rolling, lost, 0.02 * lost)
      << "damping " << a.dissipated_damping << " J, friction " << a.dissipated_friction << " J";
  const auto b = MeasureBalance(sim);
  EXPECT_NEAR(b.error(), 0.0, 0.01) << "input " << b.input << " J, now " << b.mechanical
                                    << " J, dissipated " << b.dissipated << " J";
}

// two spheres released at rest overlapping by 0.5 % of their diameter (zero
// gravity, no friction): the start holds the Hertz energy (8/15) E* sqrt(R*)
// delta^(5/2); at e = 1 it all flies off as kinetic energy, at e = 0.5 the
// kinetic energy and the dashpot's account share it, and the run's summary
// balances it
TEST(EnergyBalance, AStartInContactCountsTheElasticEnergyItHolds) {
  const double overlap = 0.005 * kDiameter;
  for (double e : {1.0, 0.5}) {
    SCOPED_TRACE("e = " + std::to_string(e));
    v1::Scene scene = TwoMaterialScene(4.9e8, e, 0.0, 0.0);
    scene.mutable_numerics()->set_max_initial_overlap(0.01);
    AddParticle(&scene, 0, 0, 0, kDiameter);
    AddParticle(&scene, kDiameter - overlap, 0, 0, kDiameter);
    Simulation sim(CompileOrDie(scene));
    const double stored = contact::HertzEnergy(sim.model.Pair(0, 0).youngs_star,
                                               contact::EffectiveRadius(kRadius, kRadius), overlap);
    EXPECT_NEAR(sim.state.energy.initial_elastic, stored, 1e-12 * stored);
    EXPECT_NEAR(sim.state.energy.initial, stored, 1e-12 * stored);
    while ((sim.state.x[1] - sim.state.x[0]).norm() < kDiameter) sim.Run(1);
    sim.Run(10);
    const EnergySnapshot now = MeasureEnergy(sim.model, sim.state);
    const auto b = MeasureBalance(sim);
    RecordProperty(e == 1.0 ? "elastic_kinetic_over_stored" : "damped_kinetic_over_stored",
                   testing::Num(now.kinetic / stored));
    EXPECT_EQ(now.elastic, 0.0);
    // within the integration's error at the automatic step (0.3-0.5 %;
    // below 1e-3 at half the step), as the other balances: 1 %
    EXPECT_NEAR(now.kinetic + b.dissipated, stored, 1e-2 * stored);
    if (e == 1.0) {
      EXPECT_NEAR(now.kinetic, stored, 1e-2 * stored);
    } else {
      EXPECT_LT(now.kinetic, 0.9 * stored);
    }
  }
}

// the summary's balance of that release: relative to the energy that could
// be dissipated, which is the stored energy
TEST(EnergyBalance, TheSummaryOfAStartInContactBalances) {
  v1::Scene scene = TwoMaterialScene(4.9e8, 0.5, 0.0, 0.0);
  scene.mutable_numerics()->set_max_initial_overlap(0.01);
  scene.mutable_numerics()->mutable_end()->set_max_time(2e-3);
  AddParticle(&scene, 0, 0, 0, kDiameter);
  AddParticle(&scene, kDiameter - 0.005 * kDiameter, 0, 0, kDiameter);
  const RunOutcome out = RunScene(scene, OneThread());
  ASSERT_EQ(out.status, RunStatus::kCompleted) << out.error.message();
  const v1::EnergyBalance& b = out.summary.energy();
  RecordProperty("relative_error", testing::Num(b.relative_error()));
  EXPECT_GT(b.initial_elastic(), 0.0);
  EXPECT_LT(b.relative_error(), 1e-2);
  EXPECT_NEAR(b.absolute_error(), b.relative_error() * b.initial_elastic(),
              1e-9 * b.initial_elastic());
}

// nothing can move (one sphere at rest, no gravity): the energy that could
// be dissipated is zero, and the balance is exactly zero, not 0/0
TEST(EnergyBalance, ARunWhereNothingMovesHasAZeroError) {
  v1::Scene scene = TwoMaterialScene(4.9e8, 0.5, 0.0, 0.0);
  scene.mutable_numerics()->mutable_end()->set_max_time(1e-4);
  AddParticle(&scene, 0, 0, 0, kDiameter);
  const RunOutcome out = RunScene(scene, OneThread());
  ASSERT_EQ(out.status, RunStatus::kCompleted) << out.error.message();
  EXPECT_EQ(out.summary.energy().relative_error(), 0.0);
  EXPECT_EQ(out.summary.energy().absolute_error(), 0.0);
}

// one oblique impact on a floor with friction 0.5 (E = 4.9 GPa): the
// tangential spring is loaded while the normal stiffness changes
class ObliqueBalance : public ::testing::TestWithParam<std::tuple<double, double>> {};

TEST_P(ObliqueBalance, OneObliqueImpactBalances) {
  const double theta = std::get<0>(GetParam()) * std::numbers::pi / 180;
  v1::Scene scene = FloorScene(4.9e9, std::get<1>(GetParam()), 0.5, 0.0);
  scene.mutable_gravity()->set_z(0.0);
  auto* p = AddParticle(&scene, 0, 0, kRadius + 1e-6, kDiameter);
  p->mutable_velocity()->set_x(2.0 * std::sin(theta));
  p->mutable_velocity()->set_z(-2.0 * std::cos(theta));
  Simulation sim(CompileOrDie(scene));
  bool touched = false;
  for (int i = 0; i < 100000; ++i) {
    sim.Run(1);
    touched |= sim.state.x[0].z() < kRadius;
    if (touched && sim.state.x[0].z() > kRadius) break;
  }
  ASSERT_TRUE(touched);
  const auto b = MeasureBalance(sim);
  const auto& a = sim.state.energy;
  RecordProperty("error", testing::Num(b.error()));
  EXPECT_NEAR(b.error(), 0.0, 0.01)
      << "input " << b.input << " J, now " << b.mechanical << " J, damping " << a.dissipated_damping
      << " J, friction " << a.dissipated_friction << " J";
}

INSTANTIATE_TEST_SUITE_P(Angles, ObliqueBalance,
                         ::testing::Combine(::testing::Values(10.0, 30.0, 50.0, 70.0, 85.0),
                                            ::testing::Values(0.0799, 0.5, 1.0)));

// a pile of 40 spheres of the paper's 2-20 mm distribution poured into a box
// at the demo scenes' stiffness (E/1000): many contacts, sliding, rolling,
// deep overlaps; (friction, rolling) off and on. 0.3 s: the spheres land
// from 0.14 s on, so the balance covers the impacts and the first settling
// (80 spheres for 0.4 s before the time step resolved the dashpot: 9x the
// steps since, the same cases)
class PileBalance : public ::testing::TestWithParam<std::tuple<double, double>> {};

TEST_P(PileBalance, SettlingPileBalances) {
  const auto [friction, alpha] = GetParam();
  v1::Scene scene = TwoMaterialScene(4.9e6, 0.0799, friction, alpha);
  scene.mutable_gravity()->set_z(-9.81);
  scene.mutable_rolling()->set_model(v1::ROLLING_PAPER);
  auto* box = scene.add_walls();
  box->set_material("wall");
  box->mutable_box()->mutable_max()->set_x(0.08);
  box->mutable_box()->mutable_max()->set_y(0.04);
  box->mutable_box()->mutable_max()->set_z(0.5);
  box->mutable_box()->set_open_top(true);
  std::mt19937_64 rng(3);
  const LogNormalSizes sizes{0.0084, 1.38, 0.002, 0.02};
  const auto packing = PackSpheres(Vec3(0, 0, 0.1), Vec3(0.08, 0.04, 0.25),
                                   SampleDiameters(sizes, 0.0, 40, rng), rng);
  ASSERT_TRUE(packing.error.empty());
  for (size_t i = 0; i < packing.centres.size(); ++i) {
    const Vec3& c = packing.centres[i];
    AddParticle(&scene, c.x(), c.y(), c.z(), packing.diameters[i])->mutable_velocity()->set_x(0.5);
  }
  Simulation sim(CompileOrDie(scene), 2);
  sim.Run(static_cast<int64_t>(std::llround(0.3 / sim.model.numerics.time_step)));
  const auto b = MeasureBalance(sim);
  const auto& a = sim.state.energy;
  RecordProperty("error", testing::Num(b.error()));
  EXPECT_NEAR(b.error(), 0.0, 0.01)
      << "input " << b.input << " J, now " << b.mechanical << " J, damping " << a.dissipated_damping
      << " J, friction " << a.dissipated_friction << " J, rolling " << a.dissipated_rolling
      << " J, max overlap " << sim.state.max_overlap_ratio;
}

INSTANTIATE_TEST_SUITE_P(Effects, PileBalance,
                         ::testing::Values(std::make_tuple(0.0, 0.0), std::make_tuple(0.13, 4e-6),
                                           std::make_tuple(0.5, 8e-5)));

}  // namespace
}  // namespace segfill
