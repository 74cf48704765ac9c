// The corpus of malformed and hostile scenes (malformed_scenes.json: a JSON
// merge patch over a shipped scene, or raw text, and the field path its
// refusal must name) through the real daemon, by the real CLI, and through
// `segfilld run`. Every refused case names its field and leaves no row; every
// admitted one ends cleanly within its limits; the daemon serves after each,
// and the database passes integrity_check.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "daemon_harness.h"

namespace segfill::testing {
namespace {

namespace fs = std::filesystem;
using google::protobuf::Struct;
using google::protobuf::Value;

// The daemon's default limits, given to `segfilld run` too, so both paths
// refuse the same scenes.
const std::vector<std::string> kLimits = {
    "--max-particles",      "2000000", "--max-simulated-time", "3600", "--max-steps", "1000000000",
    "--max-particle-steps", "1e13",    "--max-output-files",   "10000"};

struct Case {
  std::string name;
  std::string text;   // the scene as the user's file holds it
  std::string field;  // what the refusal names; empty: admitted, runs
};

// RFC 7386: objects merge, null deletes, anything else replaces.
void MergePatch(Struct* target, const Struct& patch) {
  for (const auto& [key, value] : patch.fields()) {
    if (value.kind_case() == Value::kNullValue) {
      target->mutable_fields()->erase(key);
    } else if (value.kind_case() == Value::kStructValue && target->fields().count(key) &&
               target->fields().at(key).kind_case() == Value::kStructValue) {
      MergePatch((*target->mutable_fields())[key].mutable_struct_value(), value.struct_value());
    } else {
      (*target->mutable_fields())[key] = value;
    }
  }
}

std::vector<Case> LoadCorpus() {
  const fs::path source = fs::path(SEGFILL_SOURCE_DIR);
  Struct corpus;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(
                  ReadFile(source / "tests/server/malformed_scenes.json"), &corpus)
                  .ok());
  Struct base;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(
                  ReadFile(source / corpus.fields().at("base").string_value()), &base)
                  .ok());
  std::vector<Case> out;
  for (const Value& v : corpus.fields().at("cases").list_value().values()) {
    const auto& f = v.struct_value().fields();
    Case c;
    c.name = f.at("name").string_value();
    if (f.count("raw")) {
      c.text = f.at("raw").string_value();
    } else {
      Struct scene = base;
      MergePatch(&scene, f.at("patch").struct_value());
      (void)google::protobuf::util::MessageToJsonString(scene, &c.text);
    }
    const bool runs = f.count("expect") && f.at("expect").string_value() == "runs";
    if (!runs) c.field = f.at("field").string_value();
    out.push_back(std::move(c));
  }
  return out;
}

fs::path WriteCase(const fs::path& dir, const Case& c) {
  const fs::path path = dir / (c.name + ".json");
  std::ofstream(path, std::ios::binary) << c.text;
  return path;
}

TEST(AdmissionCorpus, TheCorpusIsLargeAndNamesItsFields) {
  const std::vector<Case> corpus = LoadCorpus();
  EXPECT_GE(corpus.size(), 150u);
  int runs = 0;
  for (const Case& c : corpus) runs += c.field.empty();
  EXPECT_GE(runs, 5);
}

TEST(AdmissionCorpus, TheDaemonRefusesEveryMalformedSceneAndStaysUp) {
  const std::vector<Case> corpus = LoadCorpus();
  Daemon d(FreshDir("corpus-daemon"));
  ASSERT_TRUE(d.Start({"--workers", "1", "--calibrate", "0"})) << d.log();
  const fs::path scenes = FreshDir("corpus-daemon-scenes");
  int admitted = 0;
  std::vector<int64_t> ids;
  for (const Case& c : corpus) {
    SCOPED_TRACE(c.name);
    const CommandResult r = Segfill(d, {"submit", WriteCase(scenes, c).string()});
    if (c.field.empty()) {
      EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
      ++admitted;
      const auto at = r.out.find("job ");
      if (at != std::string::npos) ids.push_back(std::atoll(r.out.c_str() + at + 4));
    } else {
      EXPECT_NE(r.exit_code, 0) << r.out;
      EXPECT_NE(r.err.find(c.field), std::string::npos) << r.err;
    }
    ASSERT_TRUE(d.Running()) << d.log();
  }
  // the admitted ones end, each within a minute, as completed or failed
  auto stub = d.Stub();
  for (int64_t id : ids) {
    const v1::Job job = WaitForJob(
        stub.get(), id,
        [](const v1::Job& j) {
          return j.state() == v1::JOB_STATE_COMPLETED || j.state() == v1::JOB_STATE_FAILED;
        },
        60.0);
    EXPECT_TRUE(job.state() == v1::JOB_STATE_COMPLETED || job.state() == v1::JOB_STATE_FAILED)
        << id;
  }
  // refused submissions left no row; the file is sound
  const CommandResult count =
      RunCommand({"/usr/bin/sqlite3", d.db().string(), "SELECT count(*) FROM jobs;"});
  EXPECT_EQ(std::atoi(count.out.c_str()), admitted) << count.err;
  const CommandResult check =
      RunCommand({"/usr/bin/sqlite3", d.db().string(), "PRAGMA integrity_check;"});
  EXPECT_EQ(check.out, "ok\n") << check.err;
  d.Signal(SIGTERM);
  EXPECT_EQ(d.Wait(), 0) << d.log();
}

TEST(AdmissionCorpus, SegfilldRunRefusesEveryMalformedScene) {
  const std::vector<Case> corpus = LoadCorpus();
  const fs::path dir = FreshDir("corpus-run");
  for (const Case& c : corpus) {
    SCOPED_TRACE(c.name);
    std::vector<std::string> argv = {SEGFILLD_PATH,
                                     "run",
                                     WriteCase(dir, c).string(),
                                     "--out",
                                     (dir / (c.name + "-out")).string(),
                                     "--threads",
                                     "1"};
    argv.insert(argv.end(), kLimits.begin(), kLimits.end());
    const auto t0 = std::chrono::steady_clock::now();
    const CommandResult r = RunCommand(argv, {}, c.field.empty() ? 120.0 : 10.0);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (c.field.empty()) {
      // admitted: completes (0) or fails cleanly (1), never by a signal
      EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.exit_code << r.err;
      EXPECT_EQ(r.err.find("refused"), std::string::npos) << r.err;
    } else {
      EXPECT_EQ(r.exit_code, 1) << r.err;
      EXPECT_NE(r.err.find(c.field), std::string::npos) << r.err;
      EXPECT_LT(seconds, 5.0);  // refused before any step
      EXPECT_FALSE(fs::exists(dir / (c.name + "-out") / "bed.csv"));
    }
  }
}

}  // namespace
}  // namespace segfill::testing
