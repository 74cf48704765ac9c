// Normal impacts beyond tests/engine/impact_test.cc (equal spheres, a fine
// step): the rebound restitution over e = 0.08 ... 1 and 0.2 ... 10 m/s with
// the automatic time step the runs use, and two spheres of very different
// size and density (5:1 in diameter, 6.6:1 in density) against Hertz theory
// with m* and R*, momentum conservation and the input restitution.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <tuple>

#include "contact_laws.h"
#include "energy_helpers.h"
#include "restitution.h"
#include "test_scenes.h"
#include "time_step.h"

namespace segfill {
namespace {

constexpr double kDiameter = 0.01;  // m

// (wall, E in Pa, speed in m/s, e)
class AutomaticStepRestitution
    : public ::testing::TestWithParam<std::tuple<bool, double, double, double>> {};

TEST_P(AutomaticStepRestitution, ReboundsAtTheInputRestitution) {
  const auto [wall, youngs, speed, e] = GetParam();
  v1::Scene scene = TwoMaterialScene(youngs, e, 0.0, 0.0);
  const double r = 0.5 * kDiameter, gap = 1e-6;
  if (wall) {
    AddFloor(&scene);
    AddParticle(&scene, 0, 0, r + gap, kDiameter)->mutable_velocity()->set_z(-speed);
  } else {
    AddParticle(&scene, -r - gap, 0, 0, kDiameter)->mutable_velocity()->set_x(0.5 * speed);
    AddParticle(&scene, r + gap, 0, 0, kDiameter)->mutable_velocity()->set_x(-0.5 * speed);
  }
  Simulation sim(CompileOrDie(scene));  // automatic time step
  auto approach = [&]() {
    const State& s = sim.state;
    return wall ? -s.v[0].z() : s.v[0].x() - s.v[1].x();
  };
  auto touching = [&]() {
    const State& s = sim.state;
    return wall ? s.x[0].z() < r : (s.x[1] - s.x[0]).norm() < 2 * r;
  };
  bool touched = false;
  int steps = 0;
  for (; steps < 100000; ++steps) {
    sim.Run(1);
    touched |= touching();
    if (touched && !touching()) break;
  }
  ASSERT_TRUE(touched);
  const double measured = -approach() / speed;
  // impacts are sub-cycled (engine/impact_cycle.h) at the automatic step,
  // which the dashpot no longer limits: the input e within
  // kRestitutionTolerance (3 %) at every e
  RecordProperty("restitution", testing::Num(measured));
  RecordProperty("time_step", testing::Num(sim.model.numerics.time_step));
  EXPECT_NEAR(measured, e, kRestitutionTolerance * e)
      << "time step " << sim.model.numerics.time_step << " s";
  EXPECT_LE(measured, 1.0 + 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Sweep, AutomaticStepRestitution,
                         ::testing::Combine(::testing::Bool(), ::testing::Values(2e10, 2e11),
                                            ::testing::Values(0.2, 10.0),
                                            ::testing::Values(0.08, 0.3, 0.6, 0.9, 1.0)));

// The constant the explicit law's automatic step is built on
// (engine/time_step.h, numerics.explicit_impacts): with the
// normal dashpot evaluated at the half-step velocity, the restitution of one
// impact is off by at most kDashpotLagError dt / tau_d, tau_d = m* / eta at
// the Hertz peak overlap, first order in dt. A 2 mm sphere on a wall at
// 1 m/s, E = 4.9 GPa, explicit steps dt = k tau_d (the collision lasts 18
// steps or more at every k and e here, t_c / tau_d = 3.7-35).
class DashpotLag : public ::testing::TestWithParam<double> {};

TEST_P(DashpotLag, RestitutionErrorIsFirstOrderInTheStepOverTheDashpotTime) {
  const double e = GetParam();
  constexpr double d = 0.002, r = 0.001, v = 1.0, youngs = 4.9e9;
  const double mass = 2500 * std::numbers::pi / 6 * d * d * d;
  const double e_star = contact::EffectiveYoungsModulus(youngs, 0.25, youngs, 0.25);
  const double peak = contact::HertzPeakOverlap(mass, e_star, r, v);
  const double omega = std::sqrt(contact::HertzNormalStiffness(e_star, r, peak) / mass);
  const double tau_d = 1.0 / (contact::PrefactorForRestitution(e) * omega);
  for (double k : {0.05, 0.1, 0.2}) {
    SCOPED_TRACE(k);
    v1::Scene scene = TwoMaterialScene(youngs, e, 0.0, 0.0);
    AddFloor(&scene);
    AddParticle(&scene, 0, 0, r + 1e-7, d)->mutable_velocity()->set_z(-v);
    scene.mutable_numerics()->set_time_step(k * tau_d);
    scene.mutable_numerics()->set_explicit_impacts(true);
    Simulation sim(CompileOrDie(scene));
    const testing::ImpactTrace trace = testing::TraceImpact(
        sim, [&] { return r - sim.state.x[0].z(); }, 0, 100000);
    ASSERT_GT(trace.duration, 0.0);
    const double error = sim.state.v[0].z() / v / e - 1.0;  // rebound up
    RecordProperty("error_over_k_" + std::to_string(k), testing::Num(error / k));
    EXPECT_LE(std::abs(error), kDashpotLagError * k) << "e " << e << ", dt " << k * tau_d;
  }
}

INSTANTIATE_TEST_SUITE_P(Restitution, DashpotLag, ::testing::Values(0.01, 0.0799, 0.3));

struct UnequalImpact {
  double peak_overlap = 0, peak_force = 0, duration = 0;
  double v1 = 0, v2 = 0;  // after, m/s, along x
};

// a 20 mm steel-like sphere (7800 kg/m^3) at +u hits a 4 mm sphere of
// 1180 kg/m^3 at rest
constexpr double kBig = 0.02, kSmall = 0.004, kU = 3.0;

UnequalImpact RunUnequal(double restitution, double youngs, double* m_big, double* m_small) {
  v1::Scene scene = TwoMaterialScene(youngs, restitution, 0.0, 0.0);
  scene.mutable_materials(1)->set_density(7800);
  scene.mutable_materials(0)->set_density(1180);
  auto* pair = scene.add_pairs();
  pair->set_material_a("m");
  pair->set_material_b("wall");
  pair->set_restitution(restitution);
  auto* same = scene.add_pairs();
  same->set_material_a("wall");
  same->set_material_b("wall");
  same->set_restitution(restitution);
  auto* big = AddParticle(&scene, -0.5 * kBig - 1e-6, 0, 0, kBig);
  big->set_material("wall");
  big->mutable_velocity()->set_x(kU);
  AddParticle(&scene, 0.5 * kSmall, 0, 0, kSmall);
  *m_big = 7800 * std::numbers::pi / 6 * std::pow(kBig, 3);
  *m_small = 1180 * std::numbers::pi / 6 * std::pow(kSmall, 3);
  const double m_star = *m_big * *m_small / (*m_big + *m_small);
  const double r_star = contact::EffectiveRadius(0.5 * kBig, 0.5 * kSmall);
  const double e_star = contact::EffectiveYoungsModulus(youngs, 0.25, youngs, 0.25);
  scene.mutable_numerics()->set_time_step(
      contact::HertzContactDuration(m_star, e_star, r_star, kU) / 400);
  Simulation sim(CompileOrDie(scene));
  UnequalImpact out;
  const testing::ImpactTrace trace = testing::TraceImpact(
      sim, [&] { return 0.5 * (kBig + kSmall) - (sim.state.x[1] - sim.state.x[0]).norm(); }, 1);
  out.peak_overlap = trace.peak_overlap;
  out.peak_force = trace.peak_force;
  out.duration = trace.duration;
  out.v1 = sim.state.v[0].x();
  out.v2 = sim.state.v[1].x();
  return out;
}

TEST(UnequalSpheres, ElasticImpactMatchesHertzWithEffectiveMassAndRadius) {
  const double youngs = 2e11;
  double m1 = 0, m2 = 0;
  const UnequalImpact m = RunUnequal(1.0, youngs, &m1, &m2);
  const double m_star = m1 * m2 / (m1 + m2);
  const double r_star = contact::EffectiveRadius(0.5 * kBig, 0.5 * kSmall);
  const double e_star = contact::EffectiveYoungsModulus(youngs, 0.25, youngs, 0.25);
  const double peak = contact::HertzPeakOverlap(m_star, e_star, r_star, kU);
  RecordProperty("peak_overlap_ratio", testing::Num(m.peak_overlap / peak));
  RecordProperty("peak_force_ratio",
                 testing::Num(m.peak_force / contact::HertzForce(e_star, r_star, peak)));
  RecordProperty("duration_ratio", testing::Num(m.duration / contact::HertzContactDuration(
                                                                 m_star, e_star, r_star, kU)));
  EXPECT_NEAR(m.peak_overlap, peak, 0.02 * peak);
  const double force = contact::HertzForce(e_star, r_star, peak);
  EXPECT_NEAR(m.peak_force, force, 0.02 * force);
  const double t_c = contact::HertzContactDuration(m_star, e_star, r_star, kU);
  EXPECT_NEAR(m.duration, t_c, 0.02 * t_c);
  // elastic: v1' = (m1 - m2) u / (m1 + m2), v2' = 2 m1 u / (m1 + m2)
  EXPECT_NEAR(m.v1, (m1 - m2) * kU / (m1 + m2), 0.01 * kU);
  EXPECT_NEAR(m.v2, 2 * m1 * kU / (m1 + m2), 0.01 * kU);
}

TEST(UnequalSpheres, DampedImpactConservesMomentumAtTheInputRestitution) {
  for (double e : {0.0799, 0.5}) {
    double m1 = 0, m2 = 0;
    const UnequalImpact m = RunUnequal(e, 4.9e9, &m1, &m2);
    EXPECT_NEAR(m1 * m.v1 + m2 * m.v2, m1 * kU, 1e-9 * m1 * kU) << "e = " << e;
    EXPECT_NEAR((m.v2 - m.v1) / kU, e, 0.02 * e) << "e = " << e;
    RecordProperty("restitution_" + std::to_string(e), testing::Num((m.v2 - m.v1) / kU));
  }
}

}  // namespace
}  // namespace segfill
