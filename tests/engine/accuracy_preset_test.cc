#include <gtest/gtest.h>

#include "accuracy.h"
#include "model.h"
#include "neighbor_search.h"
#include "scene_io.h"
#include "test_scenes.h"
#include "time_step.h"

namespace segfill {
namespace {

// A small chute filling (the demo glass-bead scene, chute cut to 0.1 m).
v1::Scene SmallFilling() {
  v1::Scene scene;
  std::string error;
  EXPECT_TRUE(LoadSceneFile(std::string(SEGFILL_SOURCE_DIR) + "/scenes/demo-glass-beads.json",
                            &scene, &error))
      << error;
  scene.mutable_chute()->set_height(0.1);
  scene.mutable_numerics()->clear_stiffness_scale();
  scene.mutable_numerics()->clear_restitution_tolerance();
  return scene;
}

Model Compiled(v1::Accuracy accuracy) {
  v1::Scene scene = SmallFilling();
  scene.mutable_numerics()->set_accuracy(accuracy);
  return testing::CompileOrDie(scene);
}

TEST(AccuracyPreset, PresetResolvesToItsValues) {
  for (v1::Accuracy a : {v1::ACCURACY_DRAFT, v1::ACCURACY_STANDARD, v1::ACCURACY_FINE}) {
    const AccuracyPreset p = PresetValues(a);
    const Model model = Compiled(a);
    const auto& num = model.scene.numerics();
    EXPECT_EQ(num.rayleigh_fraction(), p.rayleigh_fraction) << AccuracyName(a);
    EXPECT_EQ(num.stiffness_scale(), p.stiffness_scale) << AccuracyName(a);
    EXPECT_EQ(num.restitution_tolerance(), p.restitution_tolerance) << AccuracyName(a);
    // the resting particles' skin is the preset's fraction of d_min
    EXPECT_DOUBLE_EQ(model.numerics.neighbor_skin, p.skin_fraction * model.d_min)
        << AccuracyName(a);
    EXPECT_DOUBLE_EQ(model.materials[0].youngs_modulus, 4.9e9 * p.stiffness_scale)
        << AccuracyName(a);
  }
  EXPECT_EQ(PresetValues(v1::ACCURACY_DRAFT).stiffness_scale, 1e-3);
  EXPECT_EQ(PresetValues(v1::ACCURACY_STANDARD).stiffness_scale, 1e-2);
  EXPECT_EQ(PresetValues(v1::ACCURACY_FINE).stiffness_scale, 1e-1);
  EXPECT_EQ(PresetValues(v1::ACCURACY_DRAFT).restitution_tolerance, 0.3);
  EXPECT_EQ(PresetValues(v1::ACCURACY_STANDARD).restitution_tolerance, 0.1);
  EXPECT_EQ(PresetValues(v1::ACCURACY_FINE).restitution_tolerance, 0.03);
}

// The explicit law (numerics.explicit_impacts), e = 0.0799 at full stiffness:
// the dashpot term dt = (tolerance / 0.32) m*/eta is the binding limit at 3 %
// and at 10 %, so the step grows with the tolerance in proportion.
TEST(AccuracyPreset, RestitutionToleranceBuysSteps) {
  auto step_at = [](double tolerance) {
    v1::Scene scene = SmallFilling();
    scene.mutable_numerics()->set_restitution_tolerance(tolerance);
    scene.mutable_numerics()->set_explicit_impacts(true);
    return testing::CompileOrDie(scene).numerics.time_step;
  };
  EXPECT_NEAR(step_at(0.1) / step_at(0.03), 0.1 / 0.03, 1e-9);
  EXPECT_GT(step_at(0.3), step_at(0.1));
}

// The study's rows are keyed by the tolerance too: the draft preset's fraction
// and stiffness at another tolerance are a setting the study did not run.
TEST(AccuracyPreset, ExpectedAccuracyIsKeyedByTheTolerance) {
  const AccuracyPreset d = PresetValues(v1::ACCURACY_DRAFT);
  const ExpectedAccuracy at =
      ExpectedAccuracyFor(d.rayleigh_fraction, d.stiffness_scale, d.restitution_tolerance, true);
  EXPECT_TRUE(at.measured);  // the study's seed setting
  EXPECT_EQ(at.iseg_deviation, ExpectedAccuracyOf(v1::ACCURACY_DRAFT, true).iseg_deviation);
  EXPECT_GT(at.iseg_seed_noise, 0.0);
  EXPECT_GT(at.a_seed_noise, 0.0);
  const ExpectedAccuracy off =
      ExpectedAccuracyFor(d.rayleigh_fraction, d.stiffness_scale, 0.5, true);
  EXPECT_FALSE(off.measured);
  EXPECT_NE(off.note.find("restitution_tolerance"), std::string::npos) << off.note;
}

// The presets follow from the study, which ran the explicit law: each one's
// setting is a row of it, and with impacts sub-cycled the row is not passed
// off as a measurement of them.
TEST(AccuracyPreset, EveryPresetWasMeasuredByTheStudyUnderTheExplicitLaw) {
  for (v1::Accuracy a : {v1::ACCURACY_DRAFT, v1::ACCURACY_STANDARD, v1::ACCURACY_FINE}) {
    EXPECT_TRUE(ExpectedAccuracyOf(a, true).measured) << AccuracyName(a);
    const ExpectedAccuracy sub_cycled = ExpectedAccuracyOf(a, false);
    EXPECT_FALSE(sub_cycled.measured) << AccuracyName(a);
    EXPECT_EQ(sub_cycled.iseg_deviation, ExpectedAccuracyOf(a, true).iseg_deviation);
    EXPECT_NE(sub_cycled.note.find("explicit_impacts"), std::string::npos) << sub_cycled.note;
  }
}

TEST(AccuracyPreset, UnspecifiedKeepsTheEngineDefaults) {
  const Model model = Compiled(v1::ACCURACY_UNSPECIFIED);
  EXPECT_EQ(model.scene.numerics().rayleigh_fraction(), 0.2);
  EXPECT_EQ(model.scene.numerics().stiffness_scale(), 1.0);
  EXPECT_EQ(model.scene.numerics().restitution_tolerance(), kRestitutionTolerance);
  EXPECT_DOUBLE_EQ(model.numerics.neighbor_skin, 0.2 * model.d_min);
}

TEST(AccuracyPreset, ExplicitValuesOverrideThePreset) {
  v1::Scene scene = SmallFilling();
  auto* num = scene.mutable_numerics();
  num->set_accuracy(v1::ACCURACY_DRAFT);
  num->set_stiffness_scale(0.05);
  num->set_rayleigh_fraction(0.15);
  num->set_neighbor_skin(0.0007);
  const Model model = testing::CompileOrDie(scene);
  EXPECT_EQ(model.scene.numerics().stiffness_scale(), 0.05);
  EXPECT_EQ(model.scene.numerics().rayleigh_fraction(), 0.15);
  EXPECT_EQ(model.numerics.neighbor_skin, 0.0007);
  EXPECT_DOUBLE_EQ(model.materials[0].youngs_modulus, 4.9e9 * 0.05);
  // one knob explicit, the others from the preset
  v1::Scene partial = SmallFilling();
  partial.mutable_numerics()->set_accuracy(v1::ACCURACY_FINE);
  partial.mutable_numerics()->set_stiffness_scale(0.5);
  const Model p = testing::CompileOrDie(partial);
  EXPECT_EQ(p.scene.numerics().stiffness_scale(), 0.5);
  EXPECT_EQ(p.scene.numerics().rayleigh_fraction(),
            PresetValues(v1::ACCURACY_FINE).rayleigh_fraction);
}

TEST(AccuracyPreset, DraftStepsLargerThanStandardLargerThanFine) {
  const double draft = Compiled(v1::ACCURACY_DRAFT).numerics.time_step;
  const double standard = Compiled(v1::ACCURACY_STANDARD).numerics.time_step;
  const double fine = Compiled(v1::ACCURACY_FINE).numerics.time_step;
  EXPECT_GT(draft, standard);
  EXPECT_GT(standard, fine);
  EXPECT_GT(fine, 0.0);
}

TEST(AccuracyPreset, UnknownPresetIsRefused) {
  v1::Scene scene = SmallFilling();
  scene.mutable_numerics()->set_accuracy(static_cast<v1::Accuracy>(17));
  const std::string issues = FormatIssues(ValidateScene(scene));
  EXPECT_NE(issues.find("numerics.accuracy"), std::string::npos) << issues;
}

TEST(AccuracyPreset, PresetParsesFromJson) {
  const v1::Scene scene =
      testing::SceneFromJson(R"({"numerics": {"accuracy": "ACCURACY_STANDARD"}})");
  EXPECT_EQ(scene.numerics().accuracy(), v1::ACCURACY_STANDARD);
  EXPECT_EQ(NormalizeScene(scene).numerics().stiffness_scale(), 1e-2);
}

}  // namespace
}  // namespace segfill
