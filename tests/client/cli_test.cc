// The real segfill binary against the real segfilld: every service command,
// its output formats and exit codes (0 ok, 1 server error, 2 usage, 3 failed job).
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>

#include "daemon_harness.h"

namespace segfill::testing {
namespace {

namespace fs = std::filesystem;

int64_t JobIdOf(const std::string& out) {
  std::smatch m;
  if (!std::regex_search(out, m, std::regex("job (\\d+)"))) return 0;
  return std::stoll(m[1]);
}

fs::path WriteText(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

// a particle shot into the floor at 100 m/s by a scene whose step resolves
// impacts of 0.1 m/s (numerics.max_impact_speed): admitted, the run fails
std::string FailingSceneJson() {
  return R"({"name": "doomed",
  "materials": [{"name": "glass", "density": 2500, "youngs_modulus": 1e7, "poisson_ratio": 0.25},
                {"name": "steel", "density": 7800, "youngs_modulus": 1e7, "poisson_ratio": 0.3}],
  "pairs": [{"material_a": "glass", "material_b": "glass", "restitution": 0.5, "sliding_friction": 0.3}],
  "wall_pairs": [{"particle_material": "glass", "wall_material": "steel", "restitution": 0.5,
                  "sliding_friction": 0.3}],
  "container": {"width": 0.1, "depth": 0.02, "height": 0.1, "wall_material": "steel"},
  "particles": [{"position": {"x": 0.05, "y": 0.01, "z": 0.01}, "velocity": {"z": -100},
                 "diameter": 0.004, "material": "glass"}],
  "numerics": {"max_impact_speed": 0.1, "end": {"max_time": 0.1}}})";
}

class CliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(FreshDir("cli"));
    daemon_ = new Daemon(*dir_ / "daemon");
    fs::create_directories(daemon_->dir());
    ASSERT_TRUE(daemon_->Start({"--workers", "2"})) << daemon_->log();
  }
  static void TearDownTestSuite() {
    delete daemon_;
    delete dir_;
  }
  CommandResult Run(const std::vector<std::string>& args,
                    const std::map<std::string, std::string>& env = {}) {
    return Segfill(*daemon_, args, env);
  }
  static fs::path* dir_;
  static Daemon* daemon_;
};
fs::path* CliTest::dir_ = nullptr;
Daemon* CliTest::daemon_ = nullptr;

TEST_F(CliTest, HelpOnEveryCommand) {
  for (const std::string cmd : {"submit", "watch", "status", "list", "result", "cancel", "sweep"}) {
    const CommandResult r = Run({cmd, "--help"});
    EXPECT_EQ(r.exit_code, 0) << cmd;
    EXPECT_NE(r.out.find("usage: segfill " + cmd), std::string::npos) << cmd << ": " << r.out;
    EXPECT_NE(r.out.find("--server"), std::string::npos) << cmd;
  }
  const CommandResult top = Run({"--help"});
  EXPECT_NE(top.out.find("submit"), std::string::npos);
  EXPECT_NE(top.out.find("sweep"), std::string::npos);
}

TEST_F(CliTest, SubmitWaitStatusListResult) {
  const fs::path scene = WriteText(*dir_ / "small.json", SmallSceneJson(0.05, false, 1));
  CommandResult r = Run({"submit", scene.string(), "--wait", "--label", "study=cli"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const int64_t id = JobIdOf(r.out);
  ASSERT_GT(id, 0);
  EXPECT_NE(r.out.find("job " + std::to_string(id) + " completed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("I_seg"), std::string::npos) << r.out;

  r = Run({"submit", scene.string()});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(JobIdOf(r.out), id);
  EXPECT_NE(r.out.find("cached"), std::string::npos) << r.out;

  r = Run({"status"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("workers:    2"), std::string::npos) << r.out;
  r = Run({"status", std::to_string(id)});
  EXPECT_NE(r.out.find("completed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("study=cli"), std::string::npos) << r.out;

  r = Run({"list", "--label", "study=cli"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(std::to_string(id) + " "), std::string::npos) << r.out;
  r = Run({"list", "--state", "failed", "--label", "study=cli"});
  EXPECT_EQ(r.out.find("small"), std::string::npos) << r.out;

  r = Run({"result", std::to_string(id), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  v1::Result result;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(r.out, &result).ok()) << r.out;
  EXPECT_EQ(result.job_id(), id);
  EXPECT_EQ(result.segregation().classes_size(), 5);
  r = Run({"result", std::to_string(id), "--csv"});
  EXPECT_EQ(r.out.substr(0, r.out.find('\n')), "quantity,i,j,first,last,d_low,d_high,count,value");
  r = Run({"result", std::to_string(id)});
  EXPECT_NE(r.out.find("Dp1"), std::string::npos) << r.out;
  // the largest overlap the job's summary holds, and no warning within the Hertz range
  char overlap[64];
  std::snprintf(overlap, sizeof overlap, "largest overlap %.2f %%",
                100.0 * result.summary().max_overlap_ratio());
  EXPECT_NE(r.out.find(overlap), std::string::npos) << r.out;
  EXPECT_LT(result.summary().max_overlap_ratio(), 0.25);
  EXPECT_EQ(r.out.find("warning"), std::string::npos) << r.out;
}

TEST_F(CliTest, WatchPrintsPlainLinesOffATerminal) {
  const fs::path scene = WriteText(*dir_ / "watch.json", SmallSceneJson(1.0, true, 2));
  CommandResult r = Run({"submit", scene.string()});
  const int64_t id = JobIdOf(r.out);
  ASSERT_GT(id, 0) << r.err;
  r = Run({"watch", std::to_string(id)});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("job " + std::to_string(id) + " completed"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find('\r'), std::string::npos);  // no progress bar into a file
}

TEST_F(CliTest, ExitCodes) {
  // usage errors: 2
  EXPECT_EQ(Run({"submit"}).exit_code, 2);
  EXPECT_EQ(Run({"list", "--bogus"}).exit_code, 2);
  EXPECT_EQ(Run({"watch", "not-a-number"}).exit_code, 2);
  EXPECT_EQ(Run({"submit", (*dir_ / "missing.json").string()}).exit_code, 2);
  // server errors: 1, with the field path of a bad scene
  const fs::path bad = WriteText(*dir_ / "bad.json", R"({"materials": [{"name": "x"}]})");
  CommandResult r = Run({"submit", bad.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("INVALID_ARGUMENT"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("scene.materials[0].density"), std::string::npos) << r.err;
  EXPECT_EQ(Run({"result", "999999"}).exit_code, 1);
  r = Run({"status"}, {{"SEGFILL_SERVER", "127.0.0.1:1"}});
  EXPECT_EQ(r.exit_code, 1);
  r = Run({"status", "--server", "127.0.0.1:1"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("UNAVAILABLE"), std::string::npos) << r.err;
  // a failed job: 3, with the engine's error
  const fs::path doomed = WriteText(*dir_ / "doomed.json", FailingSceneJson());
  r = Run({"submit", doomed.string(), "--wait"});
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.err.find("failed"), std::string::npos) << r.err;
  const int64_t id = JobIdOf(r.out);
  r = Run({"result", std::to_string(id)});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("FAILED_PRECONDITION"), std::string::npos) << r.err;
}

TEST_F(CliTest, Cancel) {
  const fs::path scene = WriteText(*dir_ / "long.json", SmallSceneJson(1000, true, 3));
  CommandResult r = Run({"submit", scene.string()});
  const int64_t id = JobIdOf(r.out);
  ASSERT_GT(id, 0) << r.err;
  r = Run({"cancel", std::to_string(id)});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("cancelled"), std::string::npos) << r.out;
  r = Run({"cancel", std::to_string(id)});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("FAILED_PRECONDITION"), std::string::npos) << r.err;
  r = Run({"watch", std::to_string(id)});
  EXPECT_EQ(r.exit_code, 3);
}

TEST_F(CliTest, ParticlesCsvIsInlined) {
  std::string json = SmallSceneJson(0.05, false, 4);
  // move the particles to a CSV next to the scene
  const auto begin = json.find("\"particles\"");
  const auto end = json.find("],", begin);
  json.replace(begin, end + 2 - begin, "\"particles_csv\": \"bed.csv\",");
  std::ofstream csv(*dir_ / "bed.csv");
  csv << "x,y,z,d\n";
  for (int k = 0; k < 12; ++k) {
    csv << 0.01 + 0.015 * (k % 6) << ",0.01," << 0.01 + 0.015 * (k / 6) << ","
        << (k % 2 ? 0.012 : 0.004) << "\n";
  }
  csv.close();
  const fs::path scene = WriteText(*dir_ / "csv-scene.json", json);
  const CommandResult r = Run({"submit", scene.string(), "--wait", "--quiet"});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("12 particles"), std::string::npos) << r.out;
}

TEST_F(CliTest, SweepTabulatesAGrid) {
  WriteText(*dir_ / "base.json", SmallSceneJson(0.05, false, 50));
  const fs::path sweep = WriteText(*dir_ / "sweep.json", R"({
    "name": "seeds",
    "scene": "base.json",
    "grid": {"numerics.seed": [51, 52], "particles[0].diameter": [0.004, 0.005]}})");
  CommandResult r = Run({"sweep", sweep.string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  google::protobuf::Value table;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(r.out, &table).ok()) << r.out;
  ASSERT_EQ(table.list_value().values_size(), 4);
  for (const auto& row : table.list_value().values()) {
    const auto& f = row.struct_value().fields();
    EXPECT_EQ(f.at("state").string_value(), "completed");
    EXPECT_EQ(f.at("segregation_index").list_value().values_size(), 5);
    EXPECT_TRUE(f.at("values").struct_value().fields().contains("numerics.seed"));
  }
  r = Run({"sweep", sweep.string()});  // cached now: the table at once
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("I_seg2"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("I_seg1"), std::string::npos) << "an empty class is left out: " << r.out;
  r = Run({"list", "--label", "sweep=seeds", "--json"});
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n') > 0, true);
  // a bad path in the sweep file is a usage error
  const fs::path broken = WriteText(*dir_ / "broken.json", R"({"scene": "base.json",
    "grid": {"materials[9].density": [1]}})");
  EXPECT_EQ(Run({"sweep", broken.string()}).exit_code, 2);
}

TEST(CliAuth, TokenFromFlagEnvironmentOrConfigFile) {
  const fs::path dir = FreshDir("cli-auth");
  std::ofstream(dir / "tokens") << "ann-secret-token-0001 ann\n";
  Daemon d(dir);
  ASSERT_TRUE(d.Start({"--tokens", (dir / "tokens").string()})) << d.log();
  CommandResult r = Segfill(d, {"status"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("UNAUTHENTICATED"), std::string::npos) << r.err;
  r = Segfill(d, {"status", "--token", "wrong-token-wrong-token"});
  EXPECT_EQ(r.exit_code, 1);
  r = Segfill(d, {"status"}, {{"SEGFILL_TOKEN", "ann-secret-token-0001"}});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("you:        ann"), std::string::npos) << r.out;
  const fs::path config = FreshDir("cli-config");
  fs::create_directories(config / "segfill");
  std::ofstream(config / "segfill" / "config") << "# segfill client\n"
                                                  "token = ann-secret-token-0001\n";
  r = Segfill(d, {"status"}, {{"XDG_CONFIG_HOME", config.string()}});
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

}  // namespace
}  // namespace segfill::testing
