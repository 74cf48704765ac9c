// The health stage (engine/health.cc): an exploding run stopped with the
// quantity and step, an overlap past the Hertz range kept and measured, and
// the warning that names it.
#include "health.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <optional>
#include <string>

#include "contact_laws.h"
#include "test_scenes.h"

namespace segfill {
namespace {

TEST(Health, HealthCheckStopsAnExplodingRun) {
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

TEST(Health, AnImpactPastTheHertzRangeIsKeptAndMeasured) {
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

TEST(Health, TheOverlapWarningNamesAnOverlapPastTheHertzRangeOnly) {
  EXPECT_EQ(OverlapWarning(0.0), "");
  EXPECT_EQ(OverlapWarning(kHertzRangeRatio), "");
  const std::string warning = OverlapWarning(0.326);
  EXPECT_NE(warning.find("32.6 % of the smaller diameter"), std::string::npos) << warning;
  EXPECT_NE(warning.find("stiffness_scale"), std::string::npos) << warning;
}

}  // namespace
}  // namespace segfill
