// The real `segfill trace summarize` on traces.csv files the engine wrote:
// the table, --json, and its usage and file errors.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "command_line.h"
#include "runner.h"
#include "test_scenes.h"

namespace segfill {
namespace {

namespace fs = std::filesystem;

using Result = testing::ShellResult;

class TraceCli : public ::testing::Test {
 protected:
  // A sphere dropped on the floor at 1 m/s with e = 0.5, and another pair of
  // spheres meeting head on, their contacts traced into dir_/traces.csv.
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("segfill_trace_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    v1::Scene scene =
        testing::FloorImpactScene(7e10, 0.5, 0.0, 0.01, Vec3(0.0, 0.0, -1.0), 100).scene;
    AddParticle(&scene, 0.1, 0, 0.05, 0.01)->mutable_velocity()->set_x(0.5);
    AddParticle(&scene, 0.1 + 0.01 + 1e-6, 0, 0.05, 0.01)->mutable_velocity()->set_x(-0.5);
    auto* on_floor = scene.mutable_output()->add_traces();
    on_floor->set_particle(0);
    on_floor->set_wall(0);
    auto* pair = scene.mutable_output()->add_traces();
    pair->set_particle(2);
    pair->set_other_particle(1);
    RunControl control;
    control.trace_path = dir_ / "traces.csv";
    const RunOutcome outcome = RunScene(scene, control);
    ASSERT_EQ(outcome.status, RunStatus::kCompleted) << outcome.error.message();
  }
  void TearDown() override { fs::remove_all(dir_); }

  Result Run(const std::string& args) {
    return testing::RunShellCommand(std::string(SEGFILL_BIN) + " " + args, dir_);
  }

  fs::path dir_;
};

TEST_F(TraceCli, SummarizePrintsATableOfEachContact) {
  const Result r = Run("trace summarize " + (dir_ / "traces.csv").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("2 contacts in "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("peak overlap (m)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n0-walls[0] "), std::string::npos) << r.out;
  // the pair from the side of particle 2, as the scene names it
  EXPECT_NE(r.out.find("\n2-1 "), std::string::npos) << r.out;
}

TEST_F(TraceCli, SummarizeJsonHasTheRestitutionOfEachContact) {
  const Result r = Run("trace summarize --json " + (dir_ / "traces.csv").string());
  ASSERT_EQ(r.code, 0) << r.err;
  google::protobuf::Struct json;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(r.out, &json).ok()) << r.out;
  const auto& contacts = json.fields().at("contacts").list_value();
  ASSERT_EQ(contacts.values_size(), 2);
  const auto& wall = contacts.values(0).struct_value().fields();
  EXPECT_EQ(wall.at("contact").string_value(), "0-walls[0]");
  EXPECT_TRUE(wall.at("j").has_null_value());
  EXPECT_NEAR(wall.at("restitution_normal").number_value(), 0.5, 0.02 * 0.5);
  EXPECT_TRUE(wall.at("restitution_tangential").has_null_value());  // a normal impact
  EXPECT_GT(wall.at("peak_overlap").number_value(), 0.0);
  EXPECT_GT(wall.at("duration").number_value(), 0.0);
  const auto& pair = contacts.values(1).struct_value().fields();
  EXPECT_EQ(pair.at("contact").string_value(), "2-1");
  EXPECT_EQ(pair.at("j").number_value(), 1);
  EXPECT_TRUE(pair.at("wall").has_null_value());
  EXPECT_NEAR(pair.at("restitution_normal").number_value(), 0.5, 0.02 * 0.5);
}

TEST_F(TraceCli, UsageAndFileErrors) {
  EXPECT_EQ(Run("trace").code, 2);
  const Result unknown = Run("trace sumarize x.csv");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.err.find("unknown subcommand 'sumarize'"), std::string::npos) << unknown.err;
  EXPECT_EQ(Run("trace summarize --help").code, 0);
  const Result missing = Run("trace summarize " + (dir_ / "none.csv").string());
  EXPECT_EQ(missing.code, 1);
  std::ofstream(dir_ / "bed.csv") << "id,x,y,z,d\n0,0,0,0,0.01\n";
  const Result wrong = Run("trace summarize " + (dir_ / "bed.csv").string());
  EXPECT_EQ(wrong.code, 1);
  EXPECT_NE(wrong.err.find("the header has no column time"), std::string::npos) << wrong.err;
}

}  // namespace
}  // namespace segfill
