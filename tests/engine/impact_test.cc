// Normal impacts against Hertz theory: peak overlap, peak force and contact
// duration (undamped), and the rebound restitution against the input e.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "contact_laws.h"
#include "test_scenes.h"

namespace segfill {
namespace {

struct ImpactCase {
  bool wall;      // sphere on a floor, else two equal spheres head on
  double youngs;  // Pa
  double speed;   // m/s, approach speed
  double restitution;
};

struct Measured {
  double peak_overlap = 0, peak_force = 0, duration = 0, restitution = 0;
  double m_star = 0, r_star = 0, e_star = 0;
};

constexpr double kDiameter = 0.01;  // m

Measured RunImpact(const ImpactCase& c) {
  v1::Scene scene = TwoMaterialScene(c.youngs, c.restitution, 0.0, 0.0);
  const double r = 0.5 * kDiameter, gap = 1e-6;
  if (c.wall) {
    AddFloor(&scene);
    AddParticle(&scene, 0, 0, r + gap, kDiameter)->mutable_velocity()->set_z(-c.speed);
  } else {
    AddParticle(&scene, -r - gap, 0, 0, kDiameter)->mutable_velocity()->set_x(0.5 * c.speed);
    AddParticle(&scene, r + gap, 0, 0, kDiameter)->mutable_velocity()->set_x(-0.5 * c.speed);
  }
  const double mass = 2500 * std::numbers::pi / 6 * std::pow(kDiameter, 3);
  Measured m;
  m.m_star = c.wall ? mass : 0.5 * mass;
  m.r_star = c.wall ? r : 0.5 * r;
  m.e_star = contact::EffectiveYoungsModulus(c.youngs, 0.25, c.youngs, 0.25);
  const double t_c = contact::HertzContactDuration(m.m_star, m.e_star, m.r_star, c.speed);
  scene.mutable_numerics()->set_time_step(t_c / 400);
  Simulation sim(CompileOrDie(scene));
  auto overlap = [&]() {
    const State& s = sim.state;
    return c.wall ? r - s.x[0].z() : 2 * r - (s.x[1] - s.x[0]).norm();
  };
  auto approach = [&]() {
    const State& s = sim.state;
    return c.wall ? -s.v[0].z() : s.v[0].x() - s.v[1].x();
  };
  const testing::ImpactTrace trace = testing::TraceImpact(sim, overlap, 0);
  m.peak_overlap = trace.peak_overlap;
  m.peak_force = trace.peak_force;
  m.duration = trace.duration;
  m.restitution = -approach() / c.speed;
  return m;
}

class ElasticImpact : public ::testing::TestWithParam<ImpactCase> {};

TEST_P(ElasticImpact, MatchesHertzTheory) {
  const ImpactCase c = GetParam();
  const Measured m = RunImpact(c);
  const double peak = contact::HertzPeakOverlap(m.m_star, m.e_star, m.r_star, c.speed);
  EXPECT_NEAR(m.peak_overlap, peak, 0.02 * peak);
  const double force = contact::HertzForce(m.e_star, m.r_star, peak);
  EXPECT_NEAR(m.peak_force, force, 0.02 * force);
  const double t_c = contact::HertzContactDuration(m.m_star, m.e_star, m.r_star, c.speed);
  EXPECT_NEAR(m.duration, t_c, 0.02 * t_c);
  EXPECT_NEAR(m.restitution, 1.0, 0.02);
}

INSTANTIATE_TEST_SUITE_P(Hertz, ElasticImpact,
                         ::testing::Values(ImpactCase{false, 7e10, 0.2, 1.0},
                                           ImpactCase{false, 7e10, 10.0, 1.0},
                                           ImpactCase{true, 7e10, 1.0, 1.0},
                                           ImpactCase{true, 2e11, 5.0, 1.0},
                                           ImpactCase{false, 4.9e6, 1.0, 1.0}));

class DampedImpact : public ::testing::TestWithParam<ImpactCase> {};

TEST_P(DampedImpact, ReboundsAtTheInputRestitution) {
  const ImpactCase c = GetParam();
  const Measured m = RunImpact(c);
  EXPECT_NEAR(m.restitution, c.restitution, 0.02 * c.restitution) << (c.wall ? "wall" : "pair");
}

INSTANTIATE_TEST_SUITE_P(
    Restitution, DampedImpact,
    ::testing::Values(ImpactCase{false, 4.9e9, 1.0, 0.08}, ImpactCase{true, 4.9e9, 1.0, 0.08},
                      ImpactCase{false, 4.9e9, 3.0, 0.0799}, ImpactCase{true, 2.94e9, 0.5, 0.182},
                      ImpactCase{false, 7e10, 2.0, 0.3}, ImpactCase{true, 7e10, 0.2, 0.5},
                      ImpactCase{false, 4.9e7, 1.0, 0.7}, ImpactCase{true, 4.9e9, 10.0, 0.9}));

}  // namespace
}  // namespace segfill
