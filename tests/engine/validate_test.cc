#include "validate.h"

#include <gtest/gtest.h>

#include <fstream>

#include "model.h"
#include "scene_io.h"
#include "test_scenes.h"

namespace segfill {
namespace {

std::string AllIssues(const v1::Scene& scene) { return FormatIssues(ValidateScene(scene)); }

std::string CompileIssues(const v1::Scene& scene) {
  Model model;
  std::vector<SceneIssue> issues;
  EXPECT_FALSE(CompileModel(scene, ".", &model, &issues));
  return FormatIssues(issues);
}

v1::Scene PaperScene() {
  v1::Scene scene;
  std::string error;
  EXPECT_TRUE(LoadSceneFile(std::string(SEGFILL_SOURCE_DIR) + "/scenes/paper-glass-beads.json",
                            &scene, &error))
      << error;
  return scene;
}

TEST(Validate, ShippedScenesAreValid) {
  for (const char* name :
       {"paper-glass-beads", "paper-glass-beads-draft", "paper-ise-sand", "paper-alumina",
        "demo-glass-beads", "demo-ise-sand", "demo-alumina", "calibration-heap"}) {
    v1::Scene scene;
    std::string error;
    ASSERT_TRUE(LoadSceneFile(std::string(SEGFILL_SOURCE_DIR) + "/scenes/" + name + ".json", &scene,
                              &error))
        << error;
    EXPECT_EQ(AllIssues(scene), "") << name;
  }
}

TEST(Validate, ReportsEveryBadValueWithItsFieldPath) {
  v1::Scene scene = PaperScene();
  scene.mutable_materials(1)->set_youngs_modulus(0);
  scene.mutable_materials(0)->set_poisson_ratio(0.7);
  scene.mutable_pairs(0)->set_restitution(1.5);
  scene.mutable_wall_pairs(0)->set_sliding_friction(-0.1);
  scene.mutable_chute()->set_material("unobtainium");
  scene.mutable_numerics()->set_rayleigh_fraction(2);
  scene.mutable_numerics()->set_restitution_tolerance(0);
  const std::string text = AllIssues(scene);
  EXPECT_NE(text.find("materials[1].youngs_modulus: must be > 0 (got 0)"), std::string::npos)
      << text;
  EXPECT_NE(text.find("materials[0].poisson_ratio: must be in (-1, 0.5)"), std::string::npos)
      << text;
  EXPECT_NE(text.find("pairs[0].restitution: must be in [0.001, 1]"), std::string::npos) << text;
  EXPECT_NE(text.find("wall_pairs[0].sliding_friction: must be >= 0"), std::string::npos) << text;
  EXPECT_NE(text.find("chute.material: unknown material 'unobtainium'"), std::string::npos) << text;
  EXPECT_NE(text.find("numerics.rayleigh_fraction: must be in (0, 1]"), std::string::npos) << text;
  EXPECT_NE(text.find("numerics.restitution_tolerance: must be in (0, 1]"), std::string::npos)
      << text;
}

TEST(Validate, ThePapersHundredThousandParticlesDoNotFitItsChute) {
  v1::Scene scene = PaperScene();
  scene.mutable_chute()->set_particle_count(100000);
  const std::string text = AllIssues(scene);
  // 100,000 x 4.758e-7 m^3 = 0.04758 m^3 against 0.38 x 12 x 0.03 x 0.1 = 0.01368 m^3
  EXPECT_NE(text.find("chute.particle_count: 100000 particles"), std::string::npos) << text;
  EXPECT_NE(text.find("0.04758"), std::string::npos) << text;
  EXPECT_NE(text.find("0.01368"), std::string::npos) << text;
  EXPECT_NE(text.find("exceeds what the container holds"), std::string::npos) << text;
}

TEST(Validate, MissingPairsAndGeometryErrors) {
  v1::Scene scene = PaperScene();
  scene.clear_pairs();
  scene.mutable_chute()->set_x_offset(0.74);
  scene.mutable_chute()->mutable_size_distribution()->set_d_max(0.05);
  const std::string text = AllIssues(scene);
  EXPECT_NE(text.find("pairs: no entry for particle materials 'glass_beads' and 'glass_beads'"),
            std::string::npos)
      << text;
  EXPECT_NE(
      text.find("chute.x_offset: chute spans x up to 0.77 m, beyond the container width 0.75 m"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("chute.size_distribution.d_max: a 0.05 m sphere does not fit"),
            std::string::npos)
      << text;
}

TEST(Validate, UnknownJsonFieldIsAParseError) {
  v1::Scene scene;
  std::string error;
  EXPECT_FALSE(
      ParseSceneJson(R"({"materials": [{"name": "a", "youngs_modulos": 1}]})", &scene, &error));
  EXPECT_NE(error.find("youngs_modulos"), std::string::npos) << error;
}

TEST(Validate, ExplicitTimeStepAboveTheStabilityBoundIsRefused) {
  v1::Scene scene = testing::TwoMaterialScene(4.9e9, 0.0799, 0.3, 0.0);
  testing::AddParticle(&scene, 0, 0, 0.01, 0.002);
  scene.mutable_numerics()->set_time_step(1e-3);
  const std::string text = CompileIssues(scene);
  EXPECT_NE(text.find("numerics.time_step: 0.001 s is above the stability bound"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("Rayleigh time"), std::string::npos) << text;
}

TEST(Validate, OverlappingStartIsRefusedWithTheOverlap) {
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  testing::AddParticle(&scene, 0, 0, 0, 0.01);
  testing::AddParticle(&scene, 0.008, 0, 0, 0.01);  // 2 mm = 20 % overlap
  const std::string text = CompileIssues(scene);
  EXPECT_NE(
      text.find("particles[0]: overlaps particles[1] by 0.002 m (20 % of the smaller diameter"),
      std::string::npos)
      << text;
  // a settled bed's small overlaps are accepted
  scene.mutable_particles(1)->mutable_position()->set_x(0.00999);
  Model model;
  std::vector<SceneIssue> issues;
  EXPECT_TRUE(CompileModel(scene, ".", &model, &issues)) << FormatIssues(issues);
}

TEST(Validate, ParticlesCsvErrorsNameTheFileAndLine) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("segfill_bad_" + std::to_string(::getpid()) + ".csv");
  std::ofstream(path) << "x,y,z,d\n0,0,0,0.01\n0,0,abc,0.01\n";
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  scene.set_particles_csv(path.string());
  const std::string text = CompileIssues(scene);
  EXPECT_NE(text.find(":3: column 'z' is not a number"), std::string::npos) << text;
  std::filesystem::remove(path);
}

// output.traces as a user writes it: every bad entry names its field and
// why (an unknown id, a wall out of range, N or the interval not positive,
// no partner at all)
TEST(Validate, TracedContactsNameTheFieldAndTheReason) {
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  testing::AddFloor(&scene);
  testing::AddParticle(&scene, 0, 0, 0.01, 0.01);
  testing::AddParticle(&scene, 0.02, 0, 0.01, 0.01);
  const v1::Scene with_traces = testing::SceneFromJson(R"({"output": {
    "trace_interval": 0,
    "traces": [{"particle": 5, "other_particle": 0},
               {"particle": 0, "wall": 3},
               {"particle": 1, "first_contacts": 0},
               {"particle": 0},
               {"particle": 1, "other_particle": 1},
               {"particle": 0, "any_wall": true}]}})");
  scene.MergeFrom(with_traces);
  const std::string text = AllIssues(scene);
  for (const char* issue :
       {"output.trace_interval: must be > 0 steps (got 0)",
        "output.traces[0].particle: unknown particle id 5: the scene has 2 particles (ids 0 to 1)",
        "output.traces[1].wall: wall index 3 is out of range: the scene has walls[0] to walls[0]",
        "output.traces[2].first_contacts: must be > 0 (got 0)",
        "output.traces[3]: needs a partner: other_particle, wall, any_wall or first_contacts",
        "output.traces[4].other_particle: is the particle itself (1)"}) {
    EXPECT_NE(text.find(issue), std::string::npos) << issue << "\nin\n" << text;
  }
  EXPECT_EQ(text.find("output.traces[5]"), std::string::npos) << text;
}

// A chute's particles have ids once drawn: a traced id beyond them is
// refused by the compile, with the count.
TEST(Validate, TracedIdsOfAChuteAreCheckedOnceItIsDrawn) {
  v1::Scene scene = testing::TinyFilling();
  auto* trace = scene.mutable_output()->add_traces();
  trace->set_particle(100000);
  trace->set_any_wall(true);
  EXPECT_EQ(AllIssues(scene), "");
  const std::string text = CompileIssues(scene);
  EXPECT_NE(text.find("output.traces[0].particle: unknown particle id 100000: the scene has "),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace segfill
