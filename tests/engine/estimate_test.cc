#include "estimate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "accuracy.h"
#include "model.h"
#include "runner.h"
#include "scene_io.h"
#include "test_scenes.h"

namespace segfill {
namespace {

v1::Scene ShortFilling(double chute_height) {
  v1::Scene scene;
  std::string error;
  EXPECT_TRUE(LoadSceneFile(std::string(SEGFILL_SOURCE_DIR) + "/scenes/demo-glass-beads.json",
                            &scene, &error))
      << error;
  scene.mutable_chute()->set_height(chute_height);
  return scene;
}

TEST(Estimate, StepsAndParticleStepsFollowTheReleaseSchedule) {
  const v1::Scene scene = ShortFilling(0.2);
  RunEstimate e;
  std::vector<SceneIssue> issues;
  ASSERT_TRUE(EstimateRun(scene, ".", &e, &issues)) << FormatIssues(issues);
  const Model model = testing::CompileOrDie(scene);
  EXPECT_EQ(e.particles, model.TotalParticles());
  EXPECT_EQ(e.time_step, model.numerics.time_step);
  EXPECT_NEAR(e.feed_time, 0.2 / 0.5, 0.02);  // chute height / feed velocity
  EXPECT_NEAR(e.simulated_time, e.feed_time + ExpectedSettleTime(0.25, 9.81), 1e-12);
  EXPECT_EQ(e.steps, static_cast<int64_t>(std::ceil(e.simulated_time / e.time_step)));
  // every particle free from its release to the end: between half and all of N * steps
  const double upper = static_cast<double>(e.particles) * static_cast<double>(e.steps);
  EXPECT_LT(e.particle_steps, upper);
  EXPECT_GT(e.particle_steps, 0.5 * upper);
  double sum = 0;
  for (double t : model.feeder.release_time) {
    sum +=
        std::max(0.0, static_cast<double>(e.steps) * e.time_step - std::max(0.0, t)) / e.time_step;
  }
  EXPECT_NEAR(e.particle_steps, sum, 1e-6 * sum);
}

TEST(Estimate, ExplicitParticlesAreFreeEveryStepUntilMaxTime) {
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  for (int k = 0; k < 4; ++k) testing::AddParticle(&scene, 0.01 * k, 0, 0.1, 0.005);
  scene.mutable_numerics()->mutable_end()->set_max_time(0.01);
  RunEstimate e;
  std::vector<SceneIssue> issues;
  ASSERT_TRUE(EstimateRun(scene, ".", &e, &issues)) << FormatIssues(issues);
  EXPECT_TRUE(e.ends_at_max_time);
  EXPECT_DOUBLE_EQ(e.simulated_time, 0.01);
  EXPECT_DOUBLE_EQ(e.particle_steps, 4.0 * static_cast<double>(e.steps));
}

// The design impact's overlap in closed form (Johnson 1985): a sphere of
// diameter d, mass m at speed v on a flat wall, E* = 1 / sum (1 - nu^2) / E,
// delta = (15 m v^2 / (16 E* sqrt(d / 2)))^(2/5). Here the wall impact
// (R* = r, m* = m) overlaps more than the pair impact (r / 2, m / 2) by
// 2^(1/5) and sets the ratio.
TEST(Estimate, DesignImpactOverlapIsTheHertzPeakOfTheSmallestSphereOnTheWall) {
  const double youngs = 1e7, nu = 0.25, density = 2500, d = 0.005, v = 2.0;
  v1::Scene scene = testing::TwoMaterialScene(youngs, 0.5, 0.3, 0.0);
  testing::AddParticle(&scene, 0, 0, 0.01, d);
  testing::AddParticle(&scene, 0.02, 0, 0.01, 2 * d);
  testing::AddFloor(&scene);
  scene.mutable_numerics()->set_max_impact_speed(v);
  RunEstimate e;
  std::vector<SceneIssue> issues;
  ASSERT_TRUE(EstimateRun(scene, ".", &e, &issues)) << FormatIssues(issues);
  const double e_star = 1.0 / (2.0 * (1.0 - nu * nu) / youngs);  // both bodies alike
  const double m = density * std::numbers::pi / 6.0 * d * d * d;
  const double overlap = std::pow(15.0 * m * v * v / (16.0 * e_star * std::sqrt(0.5 * d)), 0.4);
  EXPECT_DOUBLE_EQ(e.max_impact_speed, v);
  EXPECT_NEAR(e.impact_overlap_ratio, overlap / d, 1e-12 * overlap / d);
}

TEST(Estimate, AccuracyOfThePresetAndOffIt) {
  v1::Scene scene = ShortFilling(0.1);
  scene.mutable_numerics()->clear_stiffness_scale();
  scene.mutable_numerics()->set_accuracy(v1::ACCURACY_DRAFT);
  RunEstimate e;
  std::vector<SceneIssue> issues;
  ASSERT_TRUE(EstimateRun(scene, ".", &e, &issues));
  EXPECT_TRUE(e.preset_as_is);
  EXPECT_EQ(e.resolved.stiffness_scale, 1e-3);
  EXPECT_FALSE(e.expected.measured);  // the study ran the explicit law only
  scene.mutable_numerics()->set_explicit_impacts(true);
  ASSERT_TRUE(EstimateRun(scene, ".", &e, &issues));
  EXPECT_TRUE(e.expected.measured);  // the study ran the draft setting
  EXPECT_EQ(e.expected.iseg_deviation, ExpectedAccuracyOf(v1::ACCURACY_DRAFT, true).iseg_deviation);
  // the preset's fraction and stiffness at a tolerance the study did not run
  scene.mutable_numerics()->set_restitution_tolerance(0.5);
  ASSERT_TRUE(EstimateRun(scene, ".", &e, &issues));
  EXPECT_FALSE(e.preset_as_is);
  EXPECT_FALSE(e.expected.measured);
  scene.mutable_numerics()->set_restitution_tolerance(0.3);
  scene.mutable_numerics()->set_stiffness_scale(0.5);
  ASSERT_TRUE(EstimateRun(scene, ".", &e, &issues));
  EXPECT_FALSE(e.preset_as_is);
  EXPECT_FALSE(e.expected.measured);
  EXPECT_NE(e.expected.note.find("no row"), std::string::npos) << e.expected.note;
}

// A bed of paper scale has the paper-scale runs' overlaps in its note; the
// demo's bed, of the study's scale, has not.
TEST(Estimate, APaperScaleBedSaysWhatItsStiffnessGaveAtThatScale) {
  v1::Scene paper;
  std::string error;
  ASSERT_TRUE(LoadSceneFile(
      std::string(SEGFILL_SOURCE_DIR) + "/scenes/paper-glass-beads-draft.json", &paper, &error))
      << error;
  RunEstimate e;
  std::vector<SceneIssue> issues;
  ASSERT_TRUE(EstimateRun(paper, ".", &e, &issues)) << FormatIssues(issues);
  ASSERT_GE(e.particles, kPaperScaleParticles);
  EXPECT_NE(e.expected.note.find("at paper scale"), std::string::npos) << e.expected.note;
  EXPECT_NE(e.expected.note.find("not where overlaps matter"), std::string::npos)
      << e.expected.note;
  paper.mutable_numerics()->set_accuracy(v1::ACCURACY_STANDARD);
  ASSERT_TRUE(EstimateRun(paper, ".", &e, &issues)) << FormatIssues(issues);
  EXPECT_NE(e.expected.note.find("at paper scale"), std::string::npos) << e.expected.note;
  // a stiffness the paper-scale runs did not use, and a bed of the study's scale
  EXPECT_EQ(PaperScaleNote(kPaperScaleParticles, 0.5), "");
  EXPECT_EQ(PaperScaleNote(kPaperScaleParticles - 1, 1e-3), "");
  const v1::Scene demo = ShortFilling(0.2);
  ASSERT_TRUE(EstimateRun(demo, ".", &e, &issues)) << FormatIssues(issues);
  EXPECT_LT(e.particles, kPaperScaleParticles);
  EXPECT_EQ(e.expected.note.find("at paper scale"), std::string::npos) << e.expected.note;
}

TEST(Estimate, WallTimeFromThroughput) {
  RunEstimate e;
  e.particle_steps = 3e6;
  EXPECT_DOUBLE_EQ(EstimatedWallSeconds(e, 1.5e6), 2.0);
  EXPECT_EQ(EstimatedWallSeconds(e, 0.0), 0.0);
}

TEST(Estimate, InvalidSceneGivesItsIssues) {
  v1::Scene scene = ShortFilling(0.1);
  scene.mutable_chute()->set_feed_velocity(-1);
  RunEstimate e;
  std::vector<SceneIssue> issues;
  EXPECT_FALSE(EstimateRun(scene, ".", &e, &issues));
  EXPECT_FALSE(issues.empty());
}

// The estimate says whether the run keeps the energy ledger (the daemon
// takes its throughput from past jobs that did the same).
TEST(Estimate, CarriesTheEnergyLedgerSetting) {
  v1::Scene scene = CalibrationScene();
  RunEstimate e;
  std::vector<SceneIssue> issues;
  ASSERT_TRUE(EstimateRun(scene, ".", &e, &issues));
  EXPECT_TRUE(e.energy_ledger);  // unset is on
  scene.mutable_output()->set_energy_balance(false);
  ASSERT_TRUE(EstimateRun(scene, ".", &e, &issues));
  EXPECT_FALSE(e.energy_ledger);
}

TEST(Estimate, CalibrationSceneCompiles) {
  const Model model = testing::CompileOrDie(CalibrationScene());
  EXPECT_GT(model.TotalParticles(), 500);
  EXPECT_EQ(model.numerics.max_time, 0.3);
}

}  // namespace
}  // namespace segfill
