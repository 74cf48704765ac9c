// A sphere rolling on a plane with each rolling model, against closed forms.
// Rolling without slip (v = w R) on a floor with enough friction, the
// rolling moment M acts on the inertia about the contact point,
// I + m R^2 = 1.4 m R^2:
//   none:  launched sliding at v0 without spin, it slides until
//          t_s = 2 v0 / (7 mu g) and rolls on at 5/7 v0;
//   paper: M = alpha w^2 R m g, so w(t) = w0 / (1 + k w0 t), k = alpha g / (1.4 R);
//          it slows for ever and never reverses;
//   paper with rolling.spin_floor w_f, below w_f: M = alpha w_f^2 R m g, a
//          constant deceleration k w_f^2, stopping at t = w0 / (k w_f^2);
//   EPSD:  M = mu_r R m g once the spring yields, a constant deceleration
//          g mu_r / 1.4, stopping at t = 1.4 v0 / (mu_r g), then held
//          (damping ratio 0.3: with the default 0 the spring rocks it for ever).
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
constexpr double kG = 9.81;
constexpr double kYoungs = 4.9e8;  // Pa: a tenth of glass, 3x the time step
constexpr double kMass = 2500 * std::numbers::pi / 6 * kDiameter * kDiameter * kDiameter;
constexpr double kEStar = kYoungs / (2 * (1 - 0.0625));  // sphere and wall, nu = 0.25

// static Hertz overlap under the sphere's weight, m
double RestOverlap() {
  return std::pow(kMass * kG / (4.0 / 3.0 * kEStar * std::sqrt(kRadius)), 2.0 / 3.0);
}

Simulation OnFloor(v1::RollingModel model, double alpha, double epsd, double v0, double w0,
                   double spin_floor = 0.0) {
  v1::Scene scene = TwoMaterialScene(kYoungs, 0.5, kFriction, alpha);
  scene.mutable_rolling()->set_spin_floor(spin_floor);
  scene.mutable_gravity()->set_z(-kG);
  scene.mutable_rolling()->set_model(model);
  scene.mutable_materials(0)->set_epsd_rolling_friction(epsd);
  scene.mutable_rolling()->set_epsd_damping_ratio(0.3);  // Ai et al. (2011); 0 oscillates for ever
  AddFloor(&scene);
  auto* p = AddParticle(&scene, 0, 0, kRadius - RestOverlap(), kDiameter);
  p->mutable_velocity()->set_x(v0);
  p->mutable_angular_velocity()->set_y(w0);
  return Simulation(CompileOrDie(scene));
}

int64_t StepsFor(const Simulation& sim, double seconds) {
  return static_cast<int64_t>(std::llround(seconds / sim.model.numerics.time_step));
}

TEST(Rolling, WithoutRollingFrictionRollsOnAtFiveSeventhsOfTheSlidingSpeed) {
  const double v0 = 1.0;
  Simulation sim = OnFloor(v1::ROLLING_NONE, 0.0, 0.0, v0, 0.0);
  const double t_slip = 2.0 * v0 / (7.0 * kFriction * kG);
  double slip_end = -1.0;
  const int64_t steps = StepsFor(sim, 3.0 * t_slip);
  for (int64_t i = 0; i < steps; ++i) {
    sim.Run(1);
    const double slip = sim.state.v[0].x() - sim.state.w[0].y() * kRadius;
    if (slip_end < 0 && slip < 1e-3 * v0) slip_end = sim.state.time;
  }
  RecordProperty("slip_end_over_theory", testing::Num(slip_end / t_slip));
  RecordProperty("v_over_v0", testing::Num(sim.state.v[0].x() / v0));
  EXPECT_NEAR(slip_end, t_slip, 0.03 * t_slip);
  EXPECT_NEAR(sim.state.v[0].x(), 5.0 / 7.0 * v0, 0.005 * v0);
  EXPECT_NEAR(sim.state.w[0].y() * kRadius, 5.0 / 7.0 * v0, 0.005 * v0);
  // and keeps rolling: no rolling friction, no loss
  const double v_rolling = sim.state.v[0].x();
  sim.Run(StepsFor(sim, 0.5));
  EXPECT_NEAR(sim.state.v[0].x(), v_rolling, 1e-3 * v_rolling);
}

TEST(Rolling, PaperModelDeceleratesAsOneOverTimeAndNeverReverses) {
  // alpha w0^2 / 1.4 = 0.14 < mu: friction keeps it rolling without slip
  const double v0 = 0.5, w0 = v0 / kRadius, alpha = 2e-5;
  Simulation sim = OnFloor(v1::ROLLING_PAPER, alpha, 0.0, v0, w0);
  const double k = alpha * kG / (1.4 * kRadius);
  double previous = w0;
  for (double t : {0.25, 0.5, 1.0, 2.0}) {
    while (sim.state.time < t) {
      sim.Run(1);
      ASSERT_GT(sim.state.w[0].y(), 0.0) << "spin reversed at t = " << sim.state.time;
    }
    const double expected = w0 / (1.0 + k * w0 * sim.state.time);
    RecordProperty("w_over_theory_t" + std::to_string(t),
                   testing::Num(sim.state.w[0].y() / expected));
    EXPECT_NEAR(sim.state.w[0].y(), expected, 0.02 * expected) << "t = " << t;
    EXPECT_NEAR(sim.state.v[0].x(), expected * kRadius, 0.02 * expected * kRadius) << "t = " << t;
    EXPECT_LT(sim.state.w[0].y(), previous);
    previous = sim.state.w[0].y();
  }
}

// 5 mm/s, below a spin floor of 10 rad/s: the paper's law alone would keep
// 98.6 % of the spin after 0.5 s; the floor stops it at w0 / (k w_f^2)
TEST(Rolling, BelowTheSpinFloorThePapersLawStopsARollerAtAConstantDeceleration) {
  const double v0 = 0.005, w0 = v0 / kRadius, alpha = 2e-5, floor = 10.0;
  const double k = alpha * kG / (1.4 * kRadius);
  const double t_stop = w0 / (k * floor * floor);
  Simulation sim = OnFloor(v1::ROLLING_PAPER, alpha, 0.0, v0, w0, floor);
  Simulation without = OnFloor(v1::ROLLING_PAPER, alpha, 0.0, v0, w0);
  sim.Run(StepsFor(sim, 0.5 * t_stop));
  without.Run(StepsFor(without, 0.5 * t_stop));
  RecordProperty("w_over_theory_half_stop", testing::Num(sim.state.w[0].y() / (0.5 * w0)));
  EXPECT_NEAR(sim.state.w[0].y(), 0.5 * w0, 0.02 * w0);
  EXPECT_GT(without.state.w[0].y(), 0.99 * w0);
  double stopped_at = -1.0;
  for (int64_t i = 0; i < StepsFor(sim, t_stop); ++i) {
    sim.Run(1);
    // stopped, only the tangential spring's recoil turns it back (2e-6 w0)
    ASSERT_GT(sim.state.w[0].y(), -1e-4 * w0) << "reversed at t = " << sim.state.time;
    if (stopped_at < 0 && sim.state.w[0].y() <= 1e-9 * w0) stopped_at = sim.state.time;
  }
  RecordProperty("stop_over_theory", testing::Num(stopped_at / t_stop));
  EXPECT_NEAR(stopped_at, t_stop, 0.03 * t_stop);
  EXPECT_LT(std::abs(sim.state.v[0].x()), 1e-3 * v0);
}

// above the floor the paper's law is untouched: the same motion, bit for bit
TEST(Rolling, AboveTheSpinFloorThePapersLawIsUnchanged) {
  const double v0 = 0.5, w0 = v0 / kRadius, alpha = 2e-5;
  Simulation with = OnFloor(v1::ROLLING_PAPER, alpha, 0.0, v0, w0, 10.0);
  Simulation without = OnFloor(v1::ROLLING_PAPER, alpha, 0.0, v0, w0);
  with.Run(StepsFor(with, 0.2));
  without.Run(StepsFor(without, 0.2));
  EXPECT_EQ(with.state.w[0].y(), without.state.w[0].y());
  EXPECT_EQ(with.state.v[0].x(), without.state.v[0].x());
}

TEST(Rolling, EpsdModelStopsAtTheConstantDecelerationAndHolds) {
  const double v0 = 0.5, w0 = v0 / kRadius, mu_r = 0.1;
  Simulation sim = OnFloor(v1::ROLLING_EPSD, 0.0, mu_r, v0, w0);
  const double t_stop = 1.4 * v0 / (mu_r * kG);
  sim.Run(StepsFor(sim, 0.5 * t_stop));
  EXPECT_NEAR(sim.state.v[0].x(), 0.5 * v0, 0.02 * v0);
  // after the stop only the rolling spring's recoil may turn it back: at most
  // its energy M^2 / (2 k_r) as spin about the contact point
  const double mass = kMass;
  const double s_n = 2 * kEStar * std::sqrt(kRadius * RestOverlap());
  const double k_r = 2.25 * s_n * mu_r * mu_r * kRadius * kRadius;
  const double m_max = mu_r * kRadius * mass * kG;
  const double recoil = m_max / std::sqrt(k_r * 1.4 * mass * kRadius * kRadius);
  double stopped_at = -1.0;
  const int64_t steps = StepsFor(sim, t_stop);
  for (int64_t i = 0; i < steps; ++i) {
    sim.Run(1);
    ASSERT_GT(sim.state.w[0].y(), -1.05 * recoil) << "reversed at t = " << sim.state.time;
    if (stopped_at < 0 && sim.state.w[0].y() <= 0.0) stopped_at = sim.state.time;
  }
  RecordProperty("stop_over_theory", testing::Num(stopped_at / t_stop));
  RecordProperty("v_final", testing::Num(sim.state.v[0].x()));
  EXPECT_NEAR(stopped_at, t_stop, 0.03 * t_stop);
  EXPECT_LT(std::abs(sim.state.v[0].x()), 1e-3 * v0);
}

}  // namespace
}  // namespace segfill
