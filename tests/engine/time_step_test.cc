// The time step's limits against their closed forms (engine/time_step.h):
// the design impact they are computed for, which limit binds, and the
// warning of an explicit step past a limit that costs accuracy.
#include "time_step.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "contact_laws.h"
#include "restitution.h"
#include "runner.h"
#include "test_scenes.h"

namespace segfill {
namespace {

using testing::OneThread;

using testing::AddFloor;
using testing::AddParticle;
using testing::CompileOrDie;
using testing::Simulation;
using testing::TwoMaterialScene;

constexpr double kDiameter = 0.002, kRadius = 0.001;  // m
constexpr double kYoungs = 4.9e7;                     // Pa
constexpr double kSpeed = 4.0;                        // m/s, relative

double Mass() { return 2500 * std::numbers::pi / 6 * std::pow(kDiameter, 3); }

// two 2 mm spheres meeting head on at 4 m/s (2 m/s each), zero gravity
v1::Scene HeadOn(double restitution) {
  v1::Scene scene = TwoMaterialScene(kYoungs, restitution, 0.0, 0.0);
  AddParticle(&scene, 0, 0, 0, kDiameter)->mutable_velocity()->set_x(0.5 * kSpeed);
  AddParticle(&scene, kDiameter + 1e-5, 0, 0, kDiameter)->mutable_velocity()->set_x(-0.5 * kSpeed);
  return scene;
}

// Runs a HeadOn scene through its impact: the rebound restitution (-1 if
// the spheres never touched).
double HeadOnRebound(Simulation* sim) {
  bool touched = false;
  for (int i = 0; i < 100000; ++i) {
    sim->Run(1);
    const double gap = (sim->state.x[1] - sim->state.x[0]).norm() - kDiameter;
    touched |= gap < 0.0;
    if (touched && gap > 0.0) break;
  }
  return touched ? (sim->state.v[1].x() - sim->state.v[0].x()) / kSpeed : -1.0;
}

TEST(TimeStep, ALoneSphereIsDesignedForItsSpeedAndItsFallNotTwiceItsSpeed) {
  v1::Scene scene = TwoMaterialScene(kYoungs, 0.5, 0.0, 0.0);
  scene.mutable_gravity()->set_z(-9.81);
  AddFloor(&scene);
  AddParticle(&scene, 0, 0, 0.05, kDiameter)->mutable_velocity()->set_z(-3.9);
  const v1::TimeStepReport r = CompileOrDie(scene).numerics.time_step_report;
  EXPECT_NEAR(r.impact_speed(), std::sqrt(3.9 * 3.9 + 2 * 9.81 * 0.05), 1e-12);
  EXPECT_EQ(r.impact_source(), "explicit particles");
}

TEST(TimeStep, TwoSpheresMeetingAreDesignedForTheirRelativeSpeed) {
  const v1::TimeStepReport r = CompileOrDie(HeadOn(0.5)).numerics.time_step_report;
  EXPECT_NEAR(r.impact_speed(), kSpeed, 1e-12);
  EXPECT_EQ(r.impact_source(), "explicit pairs");
}

// at rest, 0.5 % into each other: the Hertz energy released into the pair
TEST(TimeStep, AStartInContactIsDesignedForTheSpeedItsOverlapReleases) {
  v1::Scene scene = TwoMaterialScene(kYoungs, 0.5, 0.0, 0.0);
  scene.mutable_numerics()->set_max_initial_overlap(0.01);
  const double overlap = 0.005 * kDiameter;
  AddParticle(&scene, 0, 0, 0, kDiameter);
  AddParticle(&scene, kDiameter - overlap, 0, 0, kDiameter);
  const Model model = CompileOrDie(scene);
  const double stored = contact::HertzEnergy(model.Pair(0, 0).youngs_star, 0.5 * kRadius, overlap);
  const v1::TimeStepReport& r = model.numerics.time_step_report;
  EXPECT_NEAR(r.impact_speed(), std::sqrt(2 * stored / (0.5 * Mass())), 1e-12);
  EXPECT_EQ(r.impact_source(), "initial overlaps");
}

TEST(TimeStep, AChuteIsDesignedForItsFeedFallingFromTheExit) {
  const Model model = CompileOrDie(testing::TinyFilling());
  const v1::TimeStepReport& r = model.numerics.time_step_report;
  // the normalised scene's chute (its exit height filled in), over a floor at z = 0
  const double v = model.scene.chute().feed_velocity(), h = model.scene.chute().exit_height();
  ASSERT_GT(h, 0.0);
  EXPECT_NEAR(r.impact_speed(), std::sqrt(v * v + 2 * 9.81 * h), 1e-9);
  EXPECT_EQ(r.impact_source(), "chute");
}

// every limit from its closed form at the design impact (m* = m/2, R* = r/2),
// and the automatic step is the smallest, named; with impacts sub-cycled
// (the default) the dashpot limit is reported and does not bind
TEST(TimeStep, TheAutomaticStepIsTheSmallestLimitAndNamesIt) {
  for (const bool explicit_impacts : {true, false})
    for (double e : {0.05, 0.5, 1.0}) {
      SCOPED_TRACE("e = " + std::to_string(e) + (explicit_impacts ? ", explicit" : ", sub-cycled"));
      v1::Scene scene = HeadOn(e);
      scene.mutable_numerics()->set_explicit_impacts(explicit_impacts);
      const Model model = CompileOrDie(scene);
      const v1::TimeStepReport& r = model.numerics.time_step_report;
      const double e_star = model.Pair(0, 0).youngs_star, m_star = 0.5 * Mass();
      const double r_star = 0.5 * kRadius;
      const double t_c = contact::HertzContactDuration(m_star, e_star, r_star, kSpeed);
      const double t_r = contact::RayleighTime(kRadius, 2500, kYoungs, 0.25);
      const double peak = contact::HertzPeakOverlap(m_star, e_star, r_star, kSpeed);
      const double omega = std::sqrt(contact::HertzNormalStiffness(e_star, r_star, peak) / m_star);
      const double c0 = contact::PrefactorForRestitution(e);
      EXPECT_NEAR(r.collision_limit(), t_c / 10, 1e-12 * t_c);
      EXPECT_NEAR(r.rayleigh_limit(), 0.2 * t_r, 1e-12 * t_r);
      if (e < 1.0) {
        EXPECT_NEAR(r.damping_time(), 1 / (c0 * omega), 1e-9 / (c0 * omega));
        EXPECT_NEAR(r.dashpot_limit(), 0.03 / 0.32 * r.damping_time(), 1e-12 * r.damping_time());
      } else {
        EXPECT_EQ(r.dashpot_limit(), 0.0);  // no dashpot, no limit
      }
      const double zeta = 0.5 * c0;
      const double bound = std::min(2 / omega * (std::sqrt(1 + zeta * zeta) - zeta), t_r);
      EXPECT_NEAR(r.stability_bound(), bound, 1e-12 * bound);
      double smallest = std::min({r.rayleigh_limit(), r.collision_limit(), r.stability_limit()});
      EXPECT_EQ(r.impacts_sub_cycled(), !explicit_impacts);
      if (explicit_impacts && r.dashpot_limit() > 0.0)
        smallest = std::min(smallest, r.dashpot_limit());
      EXPECT_EQ(r.time_step(), smallest);
      EXPECT_EQ(model.numerics.time_step, smallest);
      const double named = r.binding() == "rayleigh"    ? r.rayleigh_limit()
                           : r.binding() == "collision" ? r.collision_limit()
                           : r.binding() == "dashpot"   ? r.dashpot_limit()
                           : r.binding() == "stability" ? r.stability_limit()
                                                        : -1.0;
      EXPECT_EQ(named, smallest) << r.binding();
      EXPECT_NEAR(r.steps_per_collision(), t_c / smallest, 1e-9 * t_c / smallest);
      EXPECT_TRUE(model.numerics.time_step_warnings.empty());
    }
}

// the explicit law (numerics.explicit_impacts): an explicit step between the
// dashpot limit and the stability limit runs, with a warning that names the
// restitution it may cost; the rebound is low by no more than that (and by
// something: the warning is due)
TEST(TimeStep, AnExplicitStepPastTheDashpotLimitWarnsWithTheRestitutionItCosts) {
  constexpr double e = 0.05;
  v1::Scene scene = HeadOn(e);
  scene.mutable_numerics()->set_explicit_impacts(true);
  const v1::TimeStepReport automatic = CompileOrDie(scene).numerics.time_step_report;
  ASSERT_LT(automatic.dashpot_limit(), 0.5 * automatic.stability_limit());
  const double dt = 4.0 * automatic.dashpot_limit();
  ASSERT_LT(dt, automatic.stability_limit());
  scene.mutable_numerics()->set_time_step(dt);
  Simulation sim(CompileOrDie(scene));
  const v1::TimeStepReport& r = sim.model.numerics.time_step_report;
  EXPECT_EQ(r.binding(), "scene");
  EXPECT_NEAR(r.expected_restitution_error(), 0.32 * dt / r.damping_time(), 1e-12);
  ASSERT_EQ(sim.model.numerics.time_step_warnings.size(), 1u);
  const std::string& warning = sim.model.numerics.time_step_warnings[0];
  EXPECT_NE(warning.find("numerics.time_step"), std::string::npos) << warning;
  EXPECT_NE(warning.find("dashpot limit"), std::string::npos) << warning;

  const double rebound = HeadOnRebound(&sim);
  ASSERT_GE(rebound, 0.0);
  const double shortfall = 1.0 - rebound / e;
  RecordProperty("restitution", std::to_string(rebound));
  RecordProperty("expected_error", std::to_string(r.expected_restitution_error()));
  EXPECT_GT(shortfall, 0.03);
  EXPECT_LE(shortfall, r.expected_restitution_error());

  // the summary carries the report and the warning; accepted, no warning
  scene.mutable_numerics()->mutable_end()->set_max_time(5 * r.collision_time());
  const RunOutcome warned = RunScene(scene, OneThread());
  ASSERT_EQ(warned.status, RunStatus::kCompleted) << warned.error.message();
  EXPECT_EQ(warned.summary.time_step_report().binding(), "scene");
  // (the spheres part within max_time, so the run also warns it ended before rest)
  const auto time_step_warnings = [](const v1::RunSummary& s) {
    std::vector<std::string> found;
    for (const std::string& w : s.warnings())
      if (w.find("numerics.time_step") != std::string::npos) found.push_back(w);
    return found;
  };
  EXPECT_EQ(time_step_warnings(warned.summary), std::vector<std::string>{warning});
  scene.mutable_numerics()->set_accept_coarse_time_step(true);
  const RunOutcome accepted = RunScene(scene, OneThread());
  EXPECT_TRUE(time_step_warnings(accepted.summary).empty());
  EXPECT_EQ(accepted.summary.time_step_report().dashpot_limit(), r.dashpot_limit());
}

// sub-cycled impacts (the default): the same step past the dashpot limit
// runs without a warning and rebounds at the input e within 2 %
TEST(TimeStep, SubCycledImpactsNeedNoDashpotLimit) {
  constexpr double e = 0.05;
  v1::Scene scene = HeadOn(e);
  const v1::TimeStepReport automatic = CompileOrDie(scene).numerics.time_step_report;
  EXPECT_NE(automatic.binding(), "dashpot");
  const double dt = 4.0 * automatic.dashpot_limit();
  ASSERT_LT(dt, automatic.stability_limit());
  scene.mutable_numerics()->set_time_step(dt);
  Simulation sim(CompileOrDie(scene));
  EXPECT_TRUE(sim.model.numerics.time_step_warnings.empty());
  EXPECT_NE(FormatTimeStepReport(sim.model.numerics.time_step_report).find("sub-cycled"),
            std::string::npos);
  const double rebound = HeadOnRebound(&sim);
  ASSERT_GE(rebound, 0.0);
  EXPECT_NEAR(rebound, e, 0.02 * e);
}

// past the collision cap: fewer than 10 steps per impact, said so
TEST(TimeStep, AnExplicitStepPastTheCollisionCapWarnsWithTheStepsPerCollision) {
  v1::Scene scene = HeadOn(1.0);
  const v1::TimeStepReport automatic = CompileOrDie(scene).numerics.time_step_report;
  const double dt = 1.5 * automatic.collision_limit();
  ASSERT_LT(dt, automatic.stability_bound());
  scene.mutable_numerics()->set_time_step(dt);
  const Model model = CompileOrDie(scene);
  ASSERT_EQ(model.numerics.time_step_warnings.size(), 1u);
  EXPECT_NE(model.numerics.time_step_warnings[0].find("collision cap"), std::string::npos);
  EXPECT_NEAR(model.numerics.time_step_report.steps_per_collision(), 10 / 1.5, 1e-9);
}

TEST(TimeStep, TheReportPrintsEveryLimitAndWhichBinds) {
  const v1::TimeStepReport r = CompileOrDie(HeadOn(0.05)).numerics.time_step_report;
  const std::string text = FormatTimeStepReport(r);
  for (const char* line :
       {"Rayleigh", "collision", "dashpot", "stability", "limit binds", "4 m/s (explicit pairs)"}) {
    EXPECT_NE(text.find(line), std::string::npos) << line << " in\n" << text;
  }
}

}  // namespace
}  // namespace segfill
