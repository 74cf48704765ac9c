// The real segfill binary against the real segfilld: every service command,
// its output formats and exit codes (0 ok, 1 server error, 2 usage, 3 failed job).
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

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

google::protobuf::Struct ParseJson(const std::string& text) {
  google::protobuf::Struct s;
  const auto status = google::protobuf::util::JsonStringToMessage(text, &s);
  EXPECT_TRUE(status.ok()) << status.message() << ": " << text;
  return s;
}

// JSON Lines: every line one whole object
std::vector<google::protobuf::Struct> JsonLines(const std::string& text) {
  std::vector<google::protobuf::Struct> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) rows.push_back(ParseJson(line));
  return rows;
}

bool ReadsBackAs(const std::string& text, double expected) {
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  return ec == std::errc() && end == text.data() + text.size() && v == expected;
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
  for (const std::string cmd : {"submit", "watch", "status", "list", "result", "cancel", "sweep",
                                "fetch", "label", "resubmit", "table"}) {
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

  // the same scene again: a submission of its own, answered by the first job's run
  r = Run({"submit", scene.string()});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_GT(JobIdOf(r.out), id);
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
  const google::protobuf::Struct json = ParseJson(r.out);
  EXPECT_EQ(json.fields().at("job_id").number_value(), static_cast<double>(id));
  EXPECT_EQ(json.fields()
                .at("segregation")
                .struct_value()
                .fields()
                .at("classes")
                .list_value()
                .values_size(),
            5);
  v1::Result result;
  {
    auto stub = daemon_->Stub();
    v1::GetResultRequest req;
    req.set_job_id(id);
    ASSERT_TRUE(stub->GetResult(Context().get(), req, &result).ok());
  }
  r = Run({"result", std::to_string(id), "--csv"});
  EXPECT_EQ(r.out.substr(0, r.out.find('\n')),
            "key,quantity,i,j,first,last,d_low,d_high,count,low_count,value");
  r = Run({"result", std::to_string(id)});
  EXPECT_NE(r.out.find("Dp1"), std::string::npos) << r.out;
  // the largest overlap the job's summary holds, and no warning within the Hertz range
  char overlap[64];
  std::snprintf(overlap, sizeof overlap, "largest overlap %.2f %%",
                100.0 * result.summary().max_overlap_ratio());
  EXPECT_NE(r.out.find(overlap), std::string::npos) << r.out;
  EXPECT_LT(result.summary().max_overlap_ratio(), 0.25);
  EXPECT_EQ(r.out.find("an overlap reached"), std::string::npos) << r.out;
  // the summary's own warnings, each on a line (this bed ends on max_time unsettled)
  for (const std::string& warning : result.summary().warnings())
    EXPECT_NE(r.out.find("warning: " + warning + "\n"), std::string::npos) << r.out;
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
  EXPECT_NE(r.err.find("cannot reach segfilld at 127.0.0.1:1"), std::string::npos) << r.err;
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
  const std::vector<google::protobuf::Struct> rows = JsonLines(r.out);
  ASSERT_EQ(rows.size(), 4u) << r.out;
  for (const auto& row : rows) {
    const auto& f = row.fields();
    EXPECT_EQ(f.at("state").string_value(), "completed");
    EXPECT_EQ(f.at("job_id").kind_case(), google::protobuf::Value::kNumberValue);
    const auto& seg = f.at("segregation").struct_value().fields();
    ASSERT_EQ(seg.at("classes").list_value().values_size(), 5);
    EXPECT_EQ(
        seg.at("classes").list_value().values(1).struct_value().fields().at("key").string_value(),
        "I_seg_2");
    EXPECT_TRUE(f.at("values").struct_value().fields().contains("numerics.seed"));
  }
  r = Run({"sweep", sweep.string()});  // cached now: the table at once
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("I_seg_2"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("I_seg_1 "), std::string::npos) << "an empty class is left out: " << r.out;
  // two seeds per diameter: their mean ± sd per diameter
  EXPECT_NE(r.out.find("over seeds:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("particles[0].diameter  jobs"), std::string::npos) << r.out;
  r = Run({"list", "--label", "sweep=seeds", "--json"});
  EXPECT_GE(JsonLines(r.out).size(), 4u) << r.out;  // one object per line
  // a bad path in the sweep file is a usage error
  const fs::path broken = WriteText(*dir_ / "broken.json", R"({"scene": "base.json",
    "grid": {"materials[9].density": [1]}})");
  EXPECT_EQ(Run({"sweep", broken.string()}).exit_code, 2);
}

TEST_F(CliTest, JsonHasNumbersAndWords) {
  const fs::path scene = WriteText(*dir_ / "json.json", SmallSceneJson(0.05, false, 60));
  CommandResult r = Run({"submit", scene.string(), "--wait", "--quiet", "--label", "study=json"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const int64_t id = JobIdOf(r.out);
  r = Run({"status", std::to_string(id), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  const auto job = ParseJson(r.out);
  EXPECT_EQ(job.fields().at("id").kind_case(), google::protobuf::Value::kNumberValue) << r.out;
  EXPECT_EQ(job.fields().at("id").number_value(), static_cast<double>(id));
  EXPECT_EQ(job.fields().at("state").string_value(), "completed") << r.out;
  EXPECT_EQ(job.fields().at("submitted_at_ms").kind_case(), google::protobuf::Value::kNumberValue);
  EXPECT_EQ(job.fields().at("labels").struct_value().fields().at("study").string_value(), "json");

  r = Run({"result", std::to_string(id), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto result = ParseJson(r.out);
  const auto& summary = result.fields().at("summary").struct_value().fields();
  EXPECT_EQ(summary.at("particles").kind_case(), google::protobuf::Value::kNumberValue) << r.out;
  EXPECT_EQ(summary.at("particles").number_value(), 24);
  // the one segregation layout, as analyze --json prints it
  const auto& seg = result.fields().at("segregation").struct_value().fields();
  const auto& c2 = seg.at("classes").list_value().values(1).struct_value().fields();
  EXPECT_EQ(c2.at("class").number_value(), 2);
  EXPECT_EQ(c2.at("key").string_value(), "I_seg_2");
  EXPECT_EQ(c2.at("count").kind_case(), google::protobuf::Value::kNumberValue);
  EXPECT_TRUE(c2.at("low_count").has_bool_value());
  const auto& p = seg.at("percolation").list_value().values(0).struct_value().fields();
  EXPECT_EQ(p.at("key").string_value(),
            "a_" + std::to_string(static_cast<int>(p.at("i").number_value())) + "_" +
                std::to_string(static_cast<int>(p.at("j").number_value())) + "[" +
                std::to_string(static_cast<int>(p.at("first").number_value())) + "-" +
                std::to_string(static_cast<int>(p.at("last").number_value())) + "]");
  EXPECT_EQ(seg.at("normalization").string_value(), "row");

  // a class of 12 particles is below the minimum: flagged in the table
  r = Run({"result", std::to_string(id)});
  EXPECT_NE(r.out.find("I_seg"), std::string::npos) << r.out;
  if (c2.at("low_count").bool_value()) {
    EXPECT_NE(r.out.find("particles: low count)"), std::string::npos) << r.out;
  }
}

TEST_F(CliTest, CsvValuesReadBackExactly) {
  const fs::path scene = WriteText(*dir_ / "csv.json", SmallSceneJson(0.05, false, 61));
  CommandResult r = Run({"submit", scene.string(), "--wait", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const int64_t id = JobIdOf(r.out);
  v1::Result result;
  auto stub = daemon_->Stub();
  v1::GetResultRequest req;
  req.set_job_id(id);
  ASSERT_TRUE(stub->GetResult(Context().get(), req, &result).ok());
  r = Run({"result", std::to_string(id), "--csv"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out);
  std::string line;
  std::getline(in, line);  // header
  int classes = 0, indices = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::string cell;
    for (std::istringstream row(line); std::getline(row, cell, ',');) cells.push_back(cell);
    if (line.back() == ',') cells.emplace_back();
    ASSERT_EQ(cells.size(), 11u) << line;
    if (cells[1] == "I_seg") {
      const v1::SizeClass& c = result.segregation().classes(classes);
      EXPECT_EQ(cells[0], "I_seg_" + std::to_string(++classes));
      EXPECT_TRUE(ReadsBackAs(cells[6], c.d_low())) << line;
      EXPECT_TRUE(ReadsBackAs(cells[7], c.d_high())) << line;
      if (c.has_segregation_index()) {
        EXPECT_TRUE(ReadsBackAs(cells[10], c.segregation_index())) << line;
        EXPECT_LE(cells[10].size(), 24u) << "shortest form: " << line;
      }
    } else {
      const v1::PercolationIndex& p = result.segregation().percolation(indices++);
      EXPECT_EQ(cells[0], "\"a_" + std::to_string(p.i()) + "_" + std::to_string(p.j()) + "[" +
                              std::to_string(p.first()) + "-" + std::to_string(p.last()) + "]\"");
      if (p.has_a()) {
        EXPECT_TRUE(ReadsBackAs(cells[10], p.a())) << line;
      }
    }
  }
  EXPECT_EQ(classes, result.segregation().classes_size());
  EXPECT_EQ(indices, result.segregation().percolation_size());
  // d_low of class 2 is 0.004 m: printed as such, not 0.0040000000000000001
  EXPECT_NE(r.out.find(",0.004,"), std::string::npos) << r.out;
}

TEST_F(CliTest, ProgressOnStderrResultsOnStdout) {
  const fs::path scene = WriteText(*dir_ / "progress.json", SmallSceneJson(1.0, true, 62));
  const CommandResult r = Run({"submit", scene.string(), "--wait"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::string id = std::to_string(JobIdOf(r.out));
  EXPECT_NE(r.out.find("job " + id + " completed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("I_seg"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find(" %  "), std::string::npos) << "no progress in the results: " << r.out;
  EXPECT_EQ(r.out.find("particle-steps"), std::string::npos) << "the estimate on stderr: " << r.out;
  EXPECT_NE(r.err.find("job " + id + " running"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("particle-steps"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(" 0 s left"), std::string::npos) << r.err;
}

TEST_F(CliTest, UnreachableServerIsOneLine) {
  const std::string address = "127.0.0.1:1";  // nobody listens there
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"status"}, {"list"}, {"result", "1"}, {"watch", "1"}}) {
    const CommandResult r = Run(args, {{"SEGFILL_SERVER", address}});
    EXPECT_EQ(r.exit_code, 1) << args[0];
    EXPECT_EQ(r.out, "") << args[0] << ": nothing on stdout";
    EXPECT_EQ(r.err, "segfill: cannot reach segfilld at " + address +
                         " (connection refused); is it running? (--server, SEGFILL_SERVER)\n")
        << args[0];
  }
}

TEST_F(CliTest, ServerAddressIsHostAndPort) {
  for (const std::string bad : {"127.0.0.1", "127.0.0.1:0", "127.0.0.1:70000", ":50051",
                                "host name:1", "[::1:50051", "[nope]:50051", "h:50051x"}) {
    const CommandResult r = Run({"status", "--server", bad});
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("--server wants HOST:PORT"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("\"" + bad + "\""), std::string::npos) << r.err;
  }
  CommandResult r = Run({"list"}, {{"SEGFILL_SERVER", "localhost"}});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("SEGFILL_SERVER wants HOST:PORT"), std::string::npos) << r.err;
  // the accepted forms: the daemon's own address, a name, an IPv6 literal
  EXPECT_EQ(Run({"status", "--server", daemon_->address()}).exit_code, 0);
  EXPECT_EQ(Run({"status", "--server", "localhost:" + std::to_string(daemon_->port())}).exit_code,
            0);
  r = Run({"status", "--server", "[::1]:1"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("cannot reach segfilld at [::1]:1"), std::string::npos) << r.err;
}

TEST_F(CliTest, FileErrorsNameTheReason) {
  CommandResult r = Run({"submit", (*dir_ / "missing.json").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot open scene file"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("No such file or directory"), std::string::npos) << r.err;
  std::string json = SmallSceneJson(0.05, false, 63);
  const auto begin = json.find("\"particles\"");
  json.replace(begin, json.find("],", begin) + 2 - begin, "\"particles_csv\": \"nowhere.csv\",");
  r = Run({"submit", WriteText(*dir_ / "no-csv.json", json).string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("particles_csv"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nowhere.csv: cannot open particle file: No such file or directory"),
            std::string::npos)
      << r.err;
  r = Run({"status", "--ca", (*dir_ / "missing.pem").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing.pem: No such file or directory"), std::string::npos) << r.err;
  r = Run({"sweep", (*dir_ / "missing-sweep.json").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("No such file or directory"), std::string::npos) << r.err;
}

TEST_F(CliTest, SceneErrorsSuggestAndLocate) {
  std::string json = SmallSceneJson(0.05, false, 64);
  json.replace(json.find("\"seed\""), 6, "\"sed\"");
  CommandResult r = Run({"submit", WriteText(*dir_ / "typo.json", json).string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("numerics.sed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("did you mean 'seed'?"), std::string::npos) << r.err;
  r = Run({"estimate", WriteText(*dir_ / "typo2.json", json).string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("did you mean 'seed'?"), std::string::npos) << r.err;
  r = Run({"submit",
           WriteText(*dir_ / "syntax.json", "{\"name\": \"x\",\n  \"materials\": [}\n").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("line 2, column"), std::string::npos) << r.err;
}

TEST_F(CliTest, FlagErrorsSuggest) {
  CommandResult r = Run({"list", "--stat", "queued"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("segfill list: unknown option --stat; did you mean --state?"),
            std::string::npos)
      << r.err;
  r = Run({"list", "--name", "a", "--name", "b"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--name given more than once"), std::string::npos) << r.err;
  r = Run({"result", "1", "--server"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--server needs a value (HOST:PORT)"), std::string::npos) << r.err;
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
