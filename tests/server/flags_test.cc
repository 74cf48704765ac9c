// segfilld's command lines (the shared CLI11 parser) and its log lines.
#include <gtest/gtest.h>

#include <csignal>
#include <fstream>
#include <regex>
#include <sstream>

#include "daemon_harness.h"
#include "server/log.h"

namespace segfill::testing {
namespace {

namespace fs = std::filesystem;

TEST(SegfilldFlags, HelpOfEachCommand) {
  CommandResult r = RunCommand({SEGFILLD_PATH, "serve", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out.rfind("usage: segfilld serve [--config FILE] [options]\n", 0), 0u) << r.out;
  for (const std::string flag : {"--workers N", "--listen ADDR", "--slurm-partition P",
                                 "--max-job-memory BYTES", "--config FILE", "--help"}) {
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag << "\n" << r.out;
  }
  EXPECT_NE(r.out.find("(default 0.5)"), std::string::npos) << r.out;  // --progress-interval
  r = RunCommand({SEGFILLD_PATH, "run", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out.rfind("usage: segfilld run SCENE.json --out DIR", 0), 0u) << r.out;
  EXPECT_NE(r.out.find("--max-particles N"), std::string::npos) << r.out;
}

TEST(SegfilldFlags, UsageErrorsExitTwoWithTheReason) {
  const fs::path dir = FreshDir("flags");
  CommandResult r = RunCommand({SEGFILLD_PATH, "serve", "--wrkers", "2"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown option --wrkers; did you mean --workers?"), std::string::npos)
      << r.err;
  r = RunCommand({SEGFILLD_PATH, "serve", "--workers"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--workers needs a value (N)"), std::string::npos) << r.err;
  r = RunCommand({SEGFILLD_PATH, "serve", "--workers", "-3"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad value for workers"), std::string::npos) << r.err;
  r = RunCommand({SEGFILLD_PATH, "serve", "--config", (dir / "missing.conf").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("No such file or directory"), std::string::npos) << r.err;
  std::ofstream(dir / "bad.conf") << "wrkers = 2\n";
  r = RunCommand({SEGFILLD_PATH, "serve", "--config", (dir / "bad.conf").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.conf:1: unknown option wrkers; did you mean workers?"),
            std::string::npos)
      << r.err;
  r = RunCommand({SEGFILLD_PATH, "run", "scene.json", "--out", "x", "--out", "y"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--out given more than once"), std::string::npos) << r.err;
  r = RunCommand({SEGFILLD_PATH, "run", "scene.json"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--out DIR is required"), std::string::npos) << r.err;
  r = RunCommand(
      {SEGFILLD_PATH, "run", (dir / "missing.json").string(), "--out", (dir / "out").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("No such file or directory"), std::string::npos) << r.err;
}

TEST(SegfilldLog, LinesHaveTimeLevelAndJob) {
  EXPECT_EQ(server::FormatLogLine(server::LogLevel::kWarning, 12, "requeued", 1766544344123),
            "2025-12-24T02:45:44.123Z segfilld warning job 12: requeued");
  EXPECT_EQ(server::FormatLogLine(server::LogLevel::kInfo, 0, "serving", 5),
            "1970-01-01T00:00:00.005Z segfilld info: serving");
  EXPECT_EQ(server::FormatLogLine(server::LogLevel::kError, 3, "x", 0),
            "1970-01-01T00:00:00.000Z segfilld error job 3: x");

  const fs::path dir = FreshDir("log");
  Daemon d(dir);
  ASSERT_TRUE(d.Start({"--workers", "0", "--calibrate", "0"})) << d.log();
  d.Signal(SIGTERM);
  EXPECT_EQ(d.Wait(), 0);
  const std::string log = d.log();
  const std::regex line(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z segfilld (info|warning|error))"
                        R"(( job \d+)?: .*)");
  std::istringstream in(log);
  int lines = 0;
  for (std::string l; std::getline(in, l); ++lines) {
    EXPECT_TRUE(std::regex_match(l, line)) << l;
  }
  EXPECT_GE(lines, 2);
  EXPECT_NE(log.find("segfilld info: serving on 127.0.0.1:0"), std::string::npos) << log;
  EXPECT_NE(log.find("segfilld info: stopped"), std::string::npos) << log;
}

}  // namespace
}  // namespace segfill::testing
