// Sub-cycled impacts (engine/impact_cycle.h) against the closed forms they
// must keep: the rebound of a clamped Hertz impact is the input restitution
// e (the damping prefactor is solved for it, engine/restitution.h) at any
// impact speed, and a sphere at rest on a floor sits at the Hertz overlap
// (m g / K)^(2/3). At the collision cap's step, t_c / 10, the explicit law
// misses the first (the 126 % at e = 0.05); sub-cycled impacts hold
// it within 2 %.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "contact_laws.h"
#include "energy_helpers.h"
#include "test_scenes.h"

namespace segfill {
namespace {

// Two 2 mm spheres of E = 4.9e7 Pa meeting at 4 m/s, the case.
constexpr double kDiameter = 0.002, kYoungs = 4.9e7, kSpeed = 4.0;
constexpr int kPhases = 8;

struct Rebound {
  double worst = 0.0;  // largest |e_measured / e - 1| over the contact phases
  double mean = 0.0;   // mean e_measured
};

// The pair's rebound at dt = t_c / 10 from kPhases contact phases (the gap
// closes at a fraction p / kPhases of a step into the first touching step).
Rebound PairRebound(double e, bool explicit_impacts) {
  const double r = 0.5 * kDiameter;
  const double mass = 2500 * std::numbers::pi / 6 * std::pow(kDiameter, 3);
  const double e_star = contact::EffectiveYoungsModulus(kYoungs, 0.25, kYoungs, 0.25);
  const double t_c = contact::HertzContactDuration(0.5 * mass, e_star, 0.5 * r, kSpeed);
  const double dt = t_c / 10;
  Rebound out;
  for (int p = 0; p < kPhases; ++p) {
    v1::Scene scene = TwoMaterialScene(kYoungs, e, 0.0, 0.0);
    const double gap = (4.0 + static_cast<double>(p) / kPhases) * kSpeed * dt;
    AddParticle(&scene, -r - 0.5 * gap, 0, 0, kDiameter)->mutable_velocity()->set_x(0.5 * kSpeed);
    AddParticle(&scene, r + 0.5 * gap, 0, 0, kDiameter)->mutable_velocity()->set_x(-0.5 * kSpeed);
    scene.mutable_numerics()->set_time_step(dt);
    scene.mutable_numerics()->set_explicit_impacts(explicit_impacts);
    scene.mutable_numerics()->set_accept_coarse_time_step(true);
    Simulation sim(CompileOrDie(scene));
    const testing::ImpactTrace trace = testing::TraceImpact(
        sim, [&] { return kDiameter - (sim.state.x[1] - sim.state.x[0]).norm(); }, 0, 100000);
    EXPECT_GT(trace.duration, 0.0);
    const double measured = (sim.state.v[1].x() - sim.state.v[0].x()) / kSpeed;
    out.worst = std::max(out.worst, std::abs(measured / e - 1.0));
    out.mean += measured / kPhases;
  }
  return out;
}

class SubCycledPairImpact : public ::testing::TestWithParam<double> {};

TEST_P(SubCycledPairImpact, ReboundsWithinTwoPercentAtTheCollisionCapsStep) {
  const double e = GetParam();
  const Rebound sub_cycled = PairRebound(e, false);
  RecordProperty("worst_error", testing::Num(sub_cycled.worst));
  EXPECT_LT(sub_cycled.worst, 0.02) << "e " << e << ", mean rebound " << sub_cycled.mean;
}

// The explicit law at the same step: outside 2 % for e <= 0.5 (at 0.7 and
// 0.9 the spring's own error is below it, 1.7 % and 1.0 %), so the test
// above fails on it.
class ExplicitPairImpact : public ::testing::TestWithParam<double> {};

TEST_P(ExplicitPairImpact, MissesTheInputRestitutionAtTheCollisionCapsStep) {
  const double e = GetParam();
  const Rebound explicit_law = PairRebound(e, true);
  RecordProperty("worst_error", testing::Num(explicit_law.worst));
  EXPECT_GT(explicit_law.worst, 0.02) << "e " << e << ", mean rebound " << explicit_law.mean;
}

INSTANTIATE_TEST_SUITE_P(Restitution, SubCycledPairImpact,
                         ::testing::Values(0.05, 0.0799, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9));
INSTANTIATE_TEST_SUITE_P(Restitution, ExplicitPairImpact,
                         ::testing::Values(0.05, 0.0799, 0.1, 0.2, 0.3, 0.5));

// A sphere dropped on a floor under gravity at the automatic step (the
// dashpot no longer limits it): the rebound at the input e, and at rest it
// sits at the Hertz overlap of its weight, (m g / K)^(2/3), K = (4/3) E* sqrt(R*):
// the sub-cycle hands the contact back to the explicit law, which a static
// contact does not bias.
class SubCycledDrop : public ::testing::TestWithParam<double> {};

TEST_P(SubCycledDrop, ReboundsAtTheInputRestitutionAndRestsAtTheHertzOverlap) {
  const double e = GetParam();
  const double r = 0.5 * kDiameter, g = 9.81, speed = 4.0;
  v1::Scene scene = TwoMaterialScene(kYoungs, e, 0.0, 0.0);
  scene.mutable_gravity()->set_z(-g);
  AddFloor(&scene);
  AddParticle(&scene, 0, 0, r + 1e-6, kDiameter)->mutable_velocity()->set_z(-speed);
  scene.mutable_numerics()->mutable_end()->set_max_time(1.0);
  Simulation sim(CompileOrDie(scene));
  ASSERT_EQ(sim.model.numerics.time_step_report.binding() == "dashpot", false);
  const testing::ImpactTrace trace = testing::TraceImpact(
      sim, [&] { return r - sim.state.x[0].z(); }, 0, 100000);
  ASSERT_GT(trace.duration, 0.0);
  // gravity adds about g t_c = 1e-3 m/s over the impact: at 4 m/s under
  // 0.5 % of the rebound at e = 0.05
  EXPECT_NEAR(sim.state.v[0].z() / speed, e, 0.02 * e);
  if (e > 0.3) return;  // (at e = 0.9 the bounces last 8 s)
  // the bounces die out (e^n of 4 m/s, 0.35 s at e = 0.3): the sphere at
  // rest on the floor
  const double dt = sim.model.numerics.time_step;
  sim.Run(static_cast<int64_t>(std::ceil(0.8 / dt)));
  const double mass = 2500 * std::numbers::pi / 6 * std::pow(kDiameter, 3);
  const double e_star = contact::EffectiveYoungsModulus(kYoungs, 0.25, kYoungs, 0.25);
  const double k = 4.0 / 3.0 * e_star * std::sqrt(r);
  const double hertz = std::pow(mass * g / k, 2.0 / 3.0);
  EXPECT_LT(std::abs(sim.state.v[0].z()), 1e-4);
  EXPECT_NEAR(r - sim.state.x[0].z(), hertz, 1e-4 * hertz);
}

INSTANTIATE_TEST_SUITE_P(Restitution, SubCycledDrop, ::testing::Values(0.05, 0.3, 0.9));

// A sub-cycled impact in the energy ledger: what the dashpot took is what
// the pair lost, ½ m* v² (1 - e²), within the ledger's integration error.
TEST(SubCycledImpact, TheLedgerBooksWhatTheImpactLost) {
  const double e = 0.0799, r = 0.5 * kDiameter;
  v1::Scene scene = TwoMaterialScene(kYoungs, e, 0.0, 0.0);
  AddParticle(&scene, -r - 1e-6, 0, 0, kDiameter)->mutable_velocity()->set_x(0.5 * kSpeed);
  AddParticle(&scene, r + 1e-6, 0, 0, kDiameter)->mutable_velocity()->set_x(-0.5 * kSpeed);
  Simulation sim(CompileOrDie(scene));
  testing::TraceImpact(
      sim, [&] { return kDiameter - (sim.state.x[1] - sim.state.x[0]).norm(); }, 0, 100000);
  sim.Run(2);  // the last step's second half booked
  const double mass = 2500 * std::numbers::pi / 6 * std::pow(kDiameter, 3);
  const double rebound = (sim.state.v[1].x() - sim.state.v[0].x()) / kSpeed;
  const double lost = 0.25 * mass * kSpeed * kSpeed * (1.0 - rebound * rebound);
  EXPECT_NEAR(sim.state.energy.dissipated_damping, lost, 0.01 * lost);
}

}  // namespace
}  // namespace segfill
