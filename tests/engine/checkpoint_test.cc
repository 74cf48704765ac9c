#include "checkpoint.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "runner.h"
#include "step.h"
#include "test_scenes.h"

namespace segfill {
namespace {

v1::Scene Bouncing() {
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 1e-5);
  scene.mutable_gravity()->set_z(-9.81);
  AddFloor(&scene);
  for (int i = 0; i < 10; ++i) {
    auto* p = AddParticle(&scene, 0.011 * i, 0.0, 0.02 + 0.003 * i, 0.01);
    p->mutable_velocity()->set_x(0.1 * i);
    p->mutable_angular_velocity()->set_y(3.0 * i);
  }
  return scene;
}

class CheckpointRoundTrip : public ::testing::TestWithParam<size_t> {};

// With and without the particles reordered at rebuilds (parameter: the
// particle count from which they are).
TEST_P(CheckpointRoundTrip, RoundTripContinuesBitwiseIdentically) {
  const auto path =
      std::filesystem::temp_directory_path() / ("segfill_state_" + std::to_string(::getpid()));
  Simulation a(CompileOrDie(Bouncing()), 1, false, GetParam());
  a.Run(4500);
  // the spheres have come to rest on the floor: their contacts' dissipation
  // is half booked, the other half pending in the energy ledger's records,
  // which the checkpoint keeps
  ASSERT_NE(ClosedEnergyAccounts(a.model, a.state, a.ws).dissipated_damping,
            a.state.energy.dissipated_damping);
  std::string error;
  ASSERT_TRUE(WriteCheckpoint(path, a.model, a.state, &error)) << error;
  a.Run(3000);

  Simulation b(CompileOrDie(Bouncing()), 1, false, GetParam());
  ASSERT_TRUE(ReadCheckpoint(path, b.model, &b.state, &error)) << error;
  EXPECT_EQ(b.state.step, 4500);
  b.Run(3000);
  ASSERT_EQ(a.state.size(), b.state.size());
  for (size_t i = 0; i < a.state.size(); ++i) {
    EXPECT_EQ(a.state.x[i], b.state.x[i]);
    EXPECT_EQ(a.state.w[i], b.state.w[i]);
  }
  EXPECT_EQ(a.state.energy.dissipated_friction, b.state.energy.dissipated_friction);
  EXPECT_EQ(a.state.energy.dissipated_damping, b.state.energy.dissipated_damping);
  EXPECT_EQ(a.state.energy.dissipated_rolling, b.state.energy.dissipated_rolling);
  std::filesystem::remove(path);
}

INSTANTIATE_TEST_SUITE_P(Reordering, CheckpointRoundTrip,
                         ::testing::Values(kSpatialSortMinParticles, size_t{0}));

// A checkpoint of Bouncing at t = 0, written to a temporary file named after tag.
std::filesystem::path FreshCheckpoint(const std::string& tag, const Model& model) {
  const auto path =
      std::filesystem::temp_directory_path() / ("segfill_" + tag + std::to_string(::getpid()));
  Simulation a(model);
  std::string error;
  EXPECT_TRUE(WriteCheckpoint(path, a.model, a.state, &error)) << error;
  return path;
}

TEST(Checkpoint, TruncatedFileIsRefused) {
  const Model model = CompileOrDie(Bouncing());
  const auto path = FreshCheckpoint("trunc_", model);
  std::string error;
  std::filesystem::resize_file(path, std::filesystem::file_size(path) / 2);
  State s;
  EXPECT_FALSE(ReadCheckpoint(path, model, &s, &error));
  EXPECT_NE(error.find("truncated"), std::string::npos) << error;
  std::ofstream(path) << "garbage";
  EXPECT_FALSE(ReadCheckpoint(path, model, &s, &error));
  EXPECT_NE(error.find("not a segfill checkpoint"), std::string::npos) << error;
  std::filesystem::remove(path);
}

// A checkpoint of an older format (04 named no engine version of its own)
// is refused by its format, as another engine's, not as garbage.
TEST(Checkpoint, AnOlderFormatIsRefusedByName) {
  const Model model = CompileOrDie(Bouncing());
  const auto path = FreshCheckpoint("old_", model);
  {
    std::fstream file(path, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(6);
    file.write("04", 2);
  }
  State s;
  std::string error;
  CheckpointRefusal refusal = CheckpointRefusal::kNone;
  EXPECT_FALSE(ReadCheckpoint(path, model, &s, &error, &refusal));
  EXPECT_EQ(refusal, CheckpointRefusal::kOtherEngine);
  EXPECT_NE(error.find("checkpoint format 04, this engine reads format 10"), std::string::npos)
      << error;
  std::filesystem::remove(path);
}

// Another engine version's checkpoint, and this engine's of another scene,
// are refused each with its own reason; the same file read back is not.
TEST(Checkpoint, AnotherEngineAndAnotherSceneAreToldApart) {
  const Model model = CompileOrDie(Bouncing());
  State s;
  std::string error;
  CheckpointRefusal refusal = CheckpointRefusal::kUnreadable;
  const auto path = FreshCheckpoint("which_", model);
  EXPECT_TRUE(ReadCheckpoint(path, model, &s, &error, &refusal)) << error;
  EXPECT_EQ(refusal, CheckpointRefusal::kNone);

  v1::Scene other_scene = Bouncing();
  other_scene.mutable_numerics()->set_seed(other_scene.numerics().seed() + 1);
  EXPECT_FALSE(ReadCheckpoint(path, CompileOrDie(other_scene), &s, &error, &refusal));
  EXPECT_EQ(refusal, CheckpointRefusal::kOtherScene);
  EXPECT_NE(error.find("another scene"), std::string::npos) << error;

  testing::PretendWrittenByAnotherEngine(path);
  EXPECT_FALSE(ReadCheckpoint(path, model, &s, &error, &refusal));
  EXPECT_EQ(refusal, CheckpointRefusal::kOtherEngine);
  EXPECT_NE(error.find("checkpoint of engine"), std::string::npos) << error;
  EXPECT_NE(error.find("this is engine " + EngineVersion()), std::string::npos) << error;
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace segfill
