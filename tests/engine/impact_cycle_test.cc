// The sub-cycle of an impact's normal law (engine/impact_cycle.h): its
// integrator against the Hertz energy, its threshold against the closed form
// v = 10 |g| t_c(v), and the life of a contact's cycle state.
#include "impact_cycle.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "contact_laws.h"

namespace segfill::impact {
namespace {

// Two 2 mm glass-like spheres at E = 4.9e7 Pa (m* = m/2, R* = r/2).
constexpr double kRadius = 0.001, kYoungs = 4.9e7;
const double kMass = 2500 * 4.0 / 3.0 * std::numbers::pi * kRadius * kRadius * kRadius;
const double kEStar = contact::EffectiveYoungsModulus(kYoungs, 0.25, kYoungs, 0.25);
const double kRStar = 0.5 * kRadius, kMStar = 0.5 * kMass;

NormalLaw Law(double prefactor) {
  const double stiffness = 2.0 * kEStar * std::sqrt(kRStar);
  return {stiffness * 2.0 / 3.0, prefactor * std::sqrt(stiffness * kMStar), kMStar, 0.0};
}

// Undamped, the pair keeps 1/2 m* v^2 + (2/5) K d^(5/2) through the whole
// impact (to RK4's error at 80 sub-steps per duration, 1.6e-6 from the kink
// at the touch) and leaves at its speed.
TEST(ImpactCycle, AnUndampedCycleKeepsTheHertzEnergy) {
  const NormalLaw law = Law(0.0);
  const double v0 = 4.0;
  const double t_c = contact::HertzContactDuration(kMStar, kEStar, kRStar, v0);
  double d = 0.0, v = v0;
  const double energy = 0.5 * kMStar * v0 * v0;
  for (int step = 0; step < 10; ++step) {
    Cycle(law, t_c / 10, 8, &d, &v);
    const double now = 0.5 * kMStar * v * v + 0.4 * law.k * std::pow(std::max(d, 0.0), 2.5);
    if (d > 0.0) {
      EXPECT_NEAR(now, energy, 1e-5 * energy) << "step " << step;  // 1.6e-6 measured
    }
  }
  Cycle(law, t_c / 10, 8, &d, &v);  // past the end
  EXPECT_LT(d, 0.0);
  EXPECT_NEAR(v, -v0, 1e-4 * v0);
}

// Sub-cycled from v = 10 |g| t_c(v) on: t_c = 2.8683 (m*^2 / (R* E*^2 v))^(1/5).
TEST(ImpactCycle, ImpactsFasterThanGravityStopsInTenDurationsAreSubCycled) {
  const double g = 9.81;
  const double slowest =
      std::pow(std::pow(28.683 * g, 5) * kMStar * kMStar / (kRStar * kEStar * kEStar), 1.0 / 6.0);
  const double t_c = contact::HertzContactDuration(kMStar, kEStar, kRStar, slowest);
  EXPECT_NEAR(slowest, 10 * g * t_c, 1e-3 * slowest);  // the closed form's own check
  EXPECT_TRUE(IsSubCycled(1.001 * slowest, g, kEStar, kRStar, kMStar));
  EXPECT_FALSE(IsSubCycled(0.999 * slowest, g, kEStar, kRStar, kMStar));
  EXPECT_TRUE(IsSubCycled(1e-9, 0.0, kEStar, kRStar, kMStar));  // no gravity: every approach
  EXPECT_FALSE(IsSubCycled(0.0, 0.0, kEStar, kRStar, kMStar));
  EXPECT_FALSE(IsSubCycled(-1.0, 0.0, kEStar, kRStar, kMStar));  // opening
}

// The state: a fresh contact (0) is sub-cycled for ceil(2 t_c / dt) + 1 steps
// in ceil(80 dt / t_c) sub-steps (4-64), then left to the explicit law (-1);
// one too slow to be an impact goes to the explicit law at once.
TEST(ImpactCycle, AContactIsSubCycledForTwoDurationsThenLeftToTheExplicitLaw) {
  const NormalLaw law = Law(2.64);
  const double v0 = 4.0;
  const double t_c = contact::HertzContactDuration(kMStar, kEStar, kRStar, v0);
  const double dt = t_c / 10;
  double state[3] = {0.0, 0.0, 0.0};
  const double first = SubCycledForce(law, dt, 0.5 * v0 * dt, v0, 9.81, kEStar, kRStar, state);
  EXPECT_GT(first, 0.0);
  EXPECT_EQ(state[2], 8.0);  // ceil(80 / 10)
  const double steps = std::ceil(2.0 * t_c / dt) + 1.0;
  EXPECT_EQ(state[1], steps - 1.0);
  for (int i = 1; i < static_cast<int>(steps); ++i) {
    EXPECT_GE(SubCycledForce(law, dt, 1e-7, 0.0, 9.81, kEStar, kRStar, state), 0.0) << i;
  }
  // past the impact the state is kExplicitCycle's, whatever the cycle left
  EXPECT_EQ(state[0], kExplicitCycle.offset);
  EXPECT_EQ(state[1], kExplicitCycle.steps_left);
  EXPECT_EQ(state[2], kExplicitCycle.substeps);
  EXPECT_LT(SubCycledForce(law, dt, 1e-7, 0.0, 9.81, kEStar, kRStar, state), 0.0);

  double slow[3] = {0.0, 0.0, 0.0};
  EXPECT_LT(SubCycledForce(law, dt, 1e-9, 1e-4, 9.81, kEStar, kRStar, slow), 0.0);
  EXPECT_EQ(slow[0], kExplicitCycle.offset);
  EXPECT_EQ(slow[1], kExplicitCycle.steps_left);
  EXPECT_EQ(slow[2], kExplicitCycle.substeps);
  double coarse[3] = {0.0, 0.0, 0.0};  // dt = t_c: sub-steps capped at 64
  SubCycledForce(law, t_c, 0.5 * v0 * t_c, v0, 0.0, kEStar, kRStar, coarse);
  EXPECT_EQ(coarse[2], 64.0);
}

// The first sub-cycle starts at the touch, t - d/v: a contact first seen
// with overlap d gets the impulse of the whole impact so far, m* (v - v_end)
// from d = 0, over a span of dt/2 + d/v (at most 1.5 dt).
TEST(ImpactCycle, TheFirstCycleStartsAtTheTouch) {
  const NormalLaw law = Law(2.64);
  const double v0 = 4.0;
  const double dt = contact::HertzContactDuration(kMStar, kEStar, kRStar, v0) / 10;
  const double d = 0.3 * v0 * dt;  // touched 0.3 dt ago
  double state[3] = {0.0, 0.0, 0.0};
  const double force = SubCycledForce(law, dt, d, v0, 0.0, kEStar, kRStar, state);
  const double span = 0.5 * dt + d / v0;  // 0.8 dt
  EXPECT_NEAR(span, 0.8 * dt, 1e-12 * dt);
  double x = d - v0 * (span - 0.5 * dt), u = v0;  // 0, to rounding
  EXPECT_NEAR(x, 0.0, 1e-15 * d);
  Cycle(law, span, static_cast<int>(state[2]), &x, &u);
  EXPECT_NEAR(force, kMStar * (v0 - u) / dt, 1e-12 * force);
  // the offset: the cycle's overlap at t + dt/2 less the positions' d + u dt/2
  EXPECT_NEAR(state[0], x - (d + 0.5 * dt * u), 1e-12 * d);
}

}  // namespace
}  // namespace segfill::impact
