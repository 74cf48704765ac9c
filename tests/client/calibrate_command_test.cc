// `segfill calibrate` against the real daemon on a loopback port: a small
// heap at two values of alpha, one seed each. The runs are labelled jobs, a
// second call reuses them from the daemon's cache and prints the fitted alpha.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "daemon_harness.h"
#include "engine/scene_io.h"

namespace segfill::testing {
namespace {

namespace fs = std::filesystem;
using google::protobuf::Struct;
using google::protobuf::Value;

Struct ParseRecord(const std::string& text) {
  Struct s;
  const auto status = google::protobuf::util::JsonStringToMessage(text, &s);
  EXPECT_TRUE(status.ok()) << status.message() << ": " << text;
  return s;
}

const Value& Field(const Value& v, const std::string& name) {
  return v.struct_value().fields().at(name);
}

// scenes/calibration-heap.json with 300 particles in a box half as wide:
// a few seconds a run
fs::path WriteSmallHeap(const fs::path& dir) {
  v1::Scene scene;
  std::string error;
  EXPECT_TRUE(
      LoadSceneFile(fs::path(SEGFILL_SOURCE_DIR) / "scenes/calibration-heap.json", &scene, &error))
      << error;
  scene.set_name("small-heap");
  scene.mutable_container()->set_width(0.3);
  scene.mutable_chute()->set_x_offset(0.135);
  scene.mutable_chute()->set_particle_count(300);
  scene.mutable_chute()->set_height(0.35);
  const fs::path path = dir / "small-heap.json";
  std::ofstream(path) << SceneToJson(scene);
  return path;
}

TEST(CalibrateCommand, LabelsItsRunsReusesThemAndPrintsAlpha) {
  const fs::path dir = FreshDir("calibrate");
  Daemon daemon(dir / "daemon");
  fs::create_directories(daemon.dir());
  ASSERT_TRUE(daemon.Start({"--workers", "2"})) << daemon.log();
  const fs::path scene = WriteSmallHeap(dir);
  const std::map<std::string, std::string> env = {{"XDG_CACHE_HOME", (dir / "cache").string()}};
  const std::vector<std::string> args = {"calibrate", scene.string(),
                                         "--points",  "2",
                                         "--seeds",   "1",
                                         "--refine",  "0",
                                         "--name",    "small",
                                         "--out",     (dir / "fit").string()};

  // an angle no heap reaches: both values run, nothing is fitted
  std::vector<std::string> first = args;
  first.insert(first.end(), {"--angle", "80", "--json"});
  const CommandResult r1 = Segfill(daemon, first, env);
  ASSERT_EQ(r1.exit_code, 1) << r1.out << r1.err;
  EXPECT_NE(r1.err.find("outside the mean angles"), std::string::npos) << r1.err;
  const Struct record = ParseRecord(r1.out);
  EXPECT_EQ(record.fields().at("fit").struct_value().fields().at("status").string_value(),
            "outside_range");
  const auto& points = record.fields().at("points").list_value();
  ASSERT_EQ(points.values_size(), 2);
  std::vector<double> angles;
  std::vector<int64_t> jobs;
  for (const Value& p : points.values()) {
    const auto& runs = Field(p, "runs").list_value();
    ASSERT_EQ(runs.values_size(), 1);
    EXPECT_FALSE(Field(runs.values(0), "cached").bool_value());
    ASSERT_EQ(Field(runs.values(0), "state").string_value(), "completed");
    angles.push_back(Field(runs.values(0), "angle_deg").number_value());
    jobs.push_back(static_cast<int64_t>(Field(runs.values(0), "job_id").number_value()));
  }
  EXPECT_DOUBLE_EQ(Field(points.values(0), "value").number_value(), 1e-6);
  EXPECT_DOUBLE_EQ(Field(points.values(1), "value").number_value(), 1e-4);
  EXPECT_TRUE(fs::exists(dir / "fit" / "calibration.json"));
  EXPECT_NE(ReadFile(dir / "fit" / "calibration.svg").find("</svg>"), std::string::npos);

  // every run is a job labelled with the calibration, its value and its seed
  auto stub = daemon.Stub();
  for (size_t k = 0; k < jobs.size(); ++k) {
    v1::GetJobRequest req;
    req.set_job_id(jobs[k]);
    v1::Job job;
    ASSERT_TRUE(stub->GetJob(Context().get(), req, &job).ok());
    EXPECT_EQ(job.labels().at("calibrate"), "small");
    EXPECT_EQ(job.labels().at("alpha"), k == 0 ? "1e-06" : "0.0001");
    EXPECT_EQ(job.labels().at("seed"), "1");
  }

  // the angle between the two: the same runs, from the cache, and alpha fitted between them
  ASSERT_NE(angles[0], angles[1]);
  std::vector<std::string> second = args;
  second.insert(second.end(), {"--angle", std::to_string((angles[0] + angles[1]) / 2)});
  const CommandResult r2 = Segfill(daemon, second, env);
  ASSERT_EQ(r2.exit_code, 0) << r2.out << r2.err;
  EXPECT_NE(r2.out.find("alpha = 1e-05"), std::string::npos) << r2.out;  // the log midpoint
  EXPECT_NE(r2.out.find("2 runs (2 from the cache)"), std::string::npos) << r2.out;
  v1::ListJobsRequest list;
  (*list.mutable_labels())["calibrate"] = "small";
  v1::ListJobsResponse listed;
  ASSERT_TRUE(stub->ListJobs(Context().get(), list, &listed).ok());
  int ran = 0;
  for (const v1::Job& job : listed.jobs()) ran += job.result_job_id() == 0 ? 1 : 0;
  EXPECT_EQ(ran, 2) << "the second call ran nothing new";

  // the sliding friction instead: the chute material's pair with itself, on a linear grid
  const CommandResult friction =
      Segfill(daemon,
              {"calibrate", scene.string(), "--fit", "friction", "--range", "0.1,0.5", "--points",
               "2", "--seeds", "1", "--refine", "0", "--name", "small-friction", "--angle", "80",
               "--out", (dir / "friction").string(), "--json"},
              env);
  ASSERT_EQ(friction.exit_code, 1) << friction.out << friction.err;
  const Struct friction_record = ParseRecord(friction.out);
  EXPECT_EQ(friction_record.fields().at("parameter").string_value(), "sliding_friction");
  EXPECT_EQ(friction_record.fields().at("scale").string_value(), "linear");
  const auto& friction_points = friction_record.fields().at("points").list_value();
  ASSERT_EQ(friction_points.values_size(), 2);
  EXPECT_DOUBLE_EQ(Field(friction_points.values(1), "value").number_value(), 0.5);
  v1::GetJobRequest req;
  req.set_job_id(static_cast<int64_t>(
      Field(Field(friction_points.values(1), "runs").list_value().values(0), "job_id")
          .number_value()));
  v1::Job job;
  ASSERT_TRUE(stub->GetJob(Context().get(), req, &job).ok());
  EXPECT_EQ(job.labels().at("sliding_friction"), "0.5");
}

// usage errors are found before any daemon is asked
TEST(CalibrateCommand, UsageErrorsNameTheOption) {
  const auto run = [](const std::vector<std::string>& args) {
    std::vector<std::string> argv = {SEGFILL_CLI_PATH, "calibrate"};
    argv.insert(argv.end(), args.begin(), args.end());
    return RunCommand(argv, {{"SEGFILL_SERVER", "127.0.0.1:1"}});
  };
  const CommandResult no_angle = run({});
  EXPECT_EQ(no_angle.exit_code, 2);
  EXPECT_NE(no_angle.err.find("--angle DEG"), std::string::npos) << no_angle.err;
  EXPECT_EQ(run({"--angle", "95"}).exit_code, 2);
  const CommandResult fit = run({"--angle", "25", "--fit", "shape"});
  EXPECT_EQ(fit.exit_code, 2);
  EXPECT_NE(fit.err.find("--fit is alpha or friction"), std::string::npos) << fit.err;
  const CommandResult range = run({"--angle", "25", "--range", "0,1e-4"});
  EXPECT_EQ(range.exit_code, 2);
  EXPECT_NE(range.err.find("LOW > 0"), std::string::npos) << range.err;
  EXPECT_EQ(run({"--angle", "25", "--seeds", "0"}).exit_code, 2);
  EXPECT_EQ(run({"--help"}).exit_code, 0);
}

}  // namespace
}  // namespace segfill::testing
