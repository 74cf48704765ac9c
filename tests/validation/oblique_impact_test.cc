// Oblique impacts on a wall against the limits of Hertz-Mindlin theory with
// Coulomb friction (Maw, Barber and Fawcett 1976; Thornton 2013), spinning
// spheres hitting a wall, and the energy never rising in any of them.
//
// Incidence angle theta from the wall normal, v_n = v cos(theta),
// v_t = v sin(theta); a sphere of radius R, I = 0.4 m R^2. The friction
// impulse is at most mu (1 + e) m v_n. In gross sliding it equals that bound:
//   e_t = v_t'/v_t = 1 - mu (1 + e) cot(theta),  w' = -2.5 mu (1 + e) v_n / R,
// which holds while the contact point still slips at the end:
// tan(theta) > 3.5 mu (1 + e). Below that the contact sticks and the rigid
// rolling limit is e_t = 5/7, w' R = v_t' (the Mindlin spring's recoil moves
// it by a fraction of the slip that friction bounds in both directions).
// Here the sphere moves along +x, so rolling forward is a positive spin
// about y (the issue writes w' with the opposite sign convention).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "energy_helpers.h"
#include "test_scenes.h"

namespace segfill {
namespace {

constexpr double kDiameter = 0.01;  // m
constexpr double kRadius = 0.5 * kDiameter;
constexpr double kFriction = 0.3;
constexpr double kRestitution = 0.5;
constexpr double kSpeed = 2.0;  // m/s

struct Rebound {
  double v_n = 0, v_t = 0, w = 0;              // after, m/s, m/s, rad/s (w about y)
  double energy_before = 0, energy_after = 0;  // J
  double max_energy_rise = 0;                  // J, largest kinetic+elastic rise over a step
};

double Mass() { return 2500 * std::numbers::pi / 6 * std::pow(kDiameter, 3); }

// a sphere approaching the floor z = 0 at velocity (vx, 0, -vz) with spin wy
Rebound Impact(double vx, double vz, double wy, double youngs = 7e10) {
  v1::Scene scene = TwoMaterialScene(youngs, kRestitution, kFriction, 0.0);
  scene.mutable_rolling()->set_model(v1::ROLLING_NONE);
  AddFloor(&scene);
  auto* p = AddParticle(&scene, 0, 0, kRadius + 1e-6, kDiameter);
  p->mutable_velocity()->set_x(vx);
  p->mutable_velocity()->set_z(-vz);
  p->mutable_angular_velocity()->set_y(wy);
  Simulation sim(CompileOrDie(scene));
  Rebound r;
  const double inertia = 0.4 * Mass() * kRadius * kRadius;
  auto energy = [&]() {
    const EnergySnapshot e = MeasureEnergy(sim.model, sim.state);
    return e.kinetic + e.elastic;
  };
  r.energy_before = 0.5 * Mass() * (vx * vx + vz * vz) + 0.5 * inertia * wy * wy;
  bool touched = false;
  double previous = energy();
  for (int i = 0; i < 200000; ++i) {
    sim.Run(1);
    const double now = energy();
    r.max_energy_rise = std::max(r.max_energy_rise, now - previous);
    previous = now;
    const bool in_contact = sim.state.x[0].z() < kRadius;
    touched |= in_contact;
    if (touched && !in_contact) break;
  }
  EXPECT_TRUE(touched);
  r.v_n = sim.state.v[0].z();
  r.v_t = sim.state.v[0].x();
  r.w = sim.state.w[0].y();
  r.energy_after = energy();
  return r;
}

class ObliqueImpact : public ::testing::TestWithParam<double> {};

TEST_P(ObliqueImpact, MatchesTheStickingOrSlidingLimitAndNeverGainsEnergy) {
  const double theta = GetParam() * std::numbers::pi / 180;
  const double v_n = kSpeed * std::cos(theta), v_t = kSpeed * std::sin(theta);
  const Rebound r = Impact(v_t, v_n, 0.0);
  const double impulse = kFriction * (1 + kRestitution) * v_n;  // per unit mass, bound
  const double e_t = r.v_t / v_t;
  const double rebound_angle = std::atan2(r.v_t, r.v_n) * 180 / std::numbers::pi;
  SCOPED_TRACE(::testing::Message() << "theta " << GetParam() << " deg: e_t " << e_t << ", w' "
                                    << r.w << " rad/s, rebound angle " << rebound_angle << " deg");
  RecordProperty("e_t", testing::Num(e_t));
  RecordProperty("w_after", testing::Num(r.w));
  RecordProperty("rebound_angle_deg", testing::Num(rebound_angle));
  RecordProperty("e_t_sliding_theory", testing::Num(1 - impulse / v_t));
  RecordProperty("w_sliding_theory", testing::Num(2.5 * impulse / kRadius));
  RecordProperty("energy_ratio", testing::Num(r.energy_after / r.energy_before));
  EXPECT_NEAR(r.v_n, kRestitution * v_n, 0.02 * kRestitution * v_n);
  // Coulomb bounds hold at every angle
  EXPECT_GE(e_t, 1 - impulse / v_t - 0.01);
  EXPECT_LE(std::abs(r.w), 2.5 * impulse / kRadius * 1.01);
  if (std::tan(theta) > 1.2 * 3.5 * kFriction * (1 + kRestitution)) {
    // gross sliding throughout
    EXPECT_NEAR(e_t, 1 - impulse / v_t, 0.01);
    EXPECT_NEAR(r.w, 2.5 * impulse / kRadius, 0.01 * 2.5 * impulse / kRadius);
    const double angle = std::atan(e_t * std::tan(theta) / kRestitution) * 180 / std::numbers::pi;
    EXPECT_NEAR(rebound_angle, angle, 0.5);
  } else if (std::tan(theta) < 0.8 * 3.5 * kFriction * (1 + kRestitution)) {
    // sticking: near the rolling limit, the contact point's slip reduced
    // (rigid limit 5/7) and possibly reversed by the recoil of the spring
    EXPECT_LT(e_t, 5.0 / 7.0 + 0.1);
    EXPECT_GT(e_t, 5.0 / 7.0 - 0.25);
    const double slip_after = r.v_t - r.w * kRadius;  // contact-point velocity
    EXPECT_LT(std::abs(slip_after), 0.5 * v_t);
  }
  EXPECT_LE(r.energy_after, r.energy_before * (1 + 1e-9));
  // within the impact the measured kinetic + elastic energy may fluctuate by
  // the integrator's error (0.12 % at 60 deg, the stick-slip transition),
  // never by a gain that grows
  EXPECT_LE(r.max_energy_rise, 5e-3 * r.energy_before);
}

INSTANTIATE_TEST_SUITE_P(IncidenceAngles, ObliqueImpact,
                         ::testing::Values(5.0, 10.0, 20.0, 30.0, 40.0, 45.0, 50.0, 60.0, 70.0,
                                           80.0, 85.0, 89.0));

// a sphere falling straight down with backspin w0: the contact point slides
// at w0 R; gross sliding while w0 R > 3.5 mu (1 + e) v_n, then
// v_x' = mu (1 + e) v_n and w' = w0 - 2.5 mu (1 + e) v_n / R
TEST(SpinningImpact, BackspinIsConvertedByTheSlidingImpulse) {
  const double v_n = 1.0, w0 = 1000.0;
  const Rebound r = Impact(0.0, v_n, w0);
  const double impulse = kFriction * (1 + kRestitution) * v_n;
  ASSERT_GT(w0 * kRadius, 3.5 * impulse);
  RecordProperty("v_t", testing::Num(r.v_t));
  RecordProperty("w_after", testing::Num(r.w));
  EXPECT_NEAR(r.v_t, impulse, 0.01 * impulse);
  EXPECT_NEAR(r.w, w0 - 2.5 * impulse / kRadius, 0.01 * 2.5 * impulse / kRadius);
  EXPECT_NEAR(r.v_n, kRestitution * v_n, 0.02 * kRestitution * v_n);
  EXPECT_LE(r.energy_after, r.energy_before);
}

// a slow spin stops slipping during the impact: the contact point ends near
// rest (rolling limit: v_x' = w' R with v_x' = (2/7) w0 R)
TEST(SpinningImpact, SlowSpinEndsNearTheRollingLimit) {
  const double v_n = 1.0, w0 = 40.0;
  const Rebound r = Impact(0.0, v_n, w0);
  ASSERT_LT(w0 * kRadius, 3.5 * kFriction * (1 + kRestitution) * v_n);
  RecordProperty("v_t", testing::Num(r.v_t));
  RecordProperty("v_t_rolling_limit", testing::Num(2.0 / 7.0 * w0 * kRadius));
  EXPECT_NEAR(r.v_t, 2.0 / 7.0 * w0 * kRadius, 0.3 * 2.0 / 7.0 * w0 * kRadius);
  EXPECT_LE(std::abs(r.v_t), kFriction * (1 + kRestitution) * v_n);
  EXPECT_LE(r.energy_after, r.energy_before);
}

}  // namespace
}  // namespace segfill
