// Jobs in their own processes (server/process_executor.h), through the real
// daemon: a runner that crashes, exceeds a limit or is killed from outside
// fails its job by name and leaves the daemon serving; a killed daemon's
// children stop, and the next daemon resumes their jobs.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "daemon_harness.h"

namespace segfill::testing {
namespace {

namespace fs = std::filesystem;

// A stand-in for `segfilld run` (--job-runner): a shell script.
fs::path Runner(const fs::path& dir, const std::string& body) {
  const fs::path path = dir / "runner.sh";
  std::ofstream(path) << "#!/bin/sh\n" << body << "\n";
  fs::permissions(path, fs::perms::owner_all);
  return path;
}

int64_t SubmitSmall(v1::FillingService::Stub* stub, int seed, double max_time = 0.05,
                    bool never_rest = false) {
  v1::SubmitJobRequest req;
  *req.mutable_scene() = SmallScene(max_time, never_rest, seed);
  v1::SubmitJobResponse resp;
  const grpc::Status s = stub->SubmitJob(Context().get(), req, &resp);
  EXPECT_TRUE(s.ok()) << s.error_message();
  return resp.job().id();
}

bool IsFinal(const v1::Job& j) {
  return j.state() == v1::JOB_STATE_COMPLETED || j.state() == v1::JOB_STATE_FAILED ||
         j.state() == v1::JOB_STATE_CANCELLED;
}

bool Alive(pid_t pid) { return kill(pid, 0) == 0 && fs::exists("/proc/" + std::to_string(pid)); }

TEST(ProcessExecutor, ACrashingRunFailsItsJobByNameAndTheDaemonServesOn) {
  Daemon d(FreshDir("crash"));
  const fs::path runner = Runner(d.dir(), "kill -SEGV $$");
  ASSERT_TRUE(d.Start({"--job-runner", runner.string(), "--calibrate", "0"})) << d.log();
  auto stub = d.Stub();
  for (int seed : {1, 2}) {
    const int64_t id = SubmitSmall(stub.get(), seed);
    const v1::Job job = WaitForJob(stub.get(), id, IsFinal, 30);
    ASSERT_EQ(job.state(), v1::JOB_STATE_FAILED) << d.log();
    EXPECT_EQ(job.error().code(), "crash");
    EXPECT_NE(job.error().message().find("SIGSEGV"), std::string::npos) << job.error().message();
    EXPECT_TRUE(d.Running());
  }
}

TEST(ProcessExecutor, AFileSizeLimitFailsTheJobNamingTheLimit) {
  Daemon d(FreshDir("fsize"));
  // the runner itself (exec) writes past its RLIMIT_FSIZE
  const fs::path runner = Runner(d.dir(), "exec head -c 4000000000 /dev/zero > big.bin");
  ASSERT_TRUE(d.Start({"--job-runner", runner.string(), "--calibrate", "0"})) << d.log();
  auto stub = d.Stub();
  const v1::Job job = WaitForJob(stub.get(), SubmitSmall(stub.get(), 3), IsFinal, 60);
  ASSERT_EQ(job.state(), v1::JOB_STATE_FAILED) << d.log();
  EXPECT_EQ(job.error().code(), "limit");
  EXPECT_NE(job.error().message().find("file size limit"), std::string::npos)
      << job.error().message();
  EXPECT_LT(fs::file_size(d.data_dir() / "jobs" / ("job-" + std::to_string(job.id())) / "big.bin"),
            uint64_t{2} << 30);
}

TEST(ProcessExecutor, KilledFromOutsideTwiceIsFailedNotRequeuedAgain) {
  Daemon d(FreshDir("killed-twice"));
  const fs::path runner = Runner(d.dir(), "kill -KILL $$");
  ASSERT_TRUE(d.Start({"--job-runner", runner.string(), "--calibrate", "0"})) << d.log();
  auto stub = d.Stub();
  const v1::Job job = WaitForJob(stub.get(), SubmitSmall(stub.get(), 4), IsFinal, 30);
  ASSERT_EQ(job.state(), v1::JOB_STATE_FAILED) << d.log();
  EXPECT_EQ(job.error().code(), "signal");
  EXPECT_NE(job.error().message().find("SIGKILL"), std::string::npos) << job.error().message();
  EXPECT_NE(job.error().message().find("not queued again"), std::string::npos);
  EXPECT_EQ(job.attempts(), 2);  // one requeue, then failed
  EXPECT_NE(d.log().find("back in the queue"), std::string::npos) << d.log();
}

TEST(ProcessExecutor, AShutdownSigtermIsAStopNotADeath) {
  Daemon d(FreshDir("shutdown-term"));
  // a runner without a SIGTERM handler (as the real one before it installs its own)
  const fs::path runner = Runner(d.dir(), "exec sleep 60");
  ASSERT_TRUE(d.Start({"--job-runner", runner.string(), "--calibrate", "0"})) << d.log();
  auto stub = d.Stub();
  const int64_t id = SubmitSmall(stub.get(), 7);
  const fs::path job_dir = d.data_dir() / "jobs" / ("job-" + std::to_string(id));
  WaitForJob(stub.get(), id, [&](const v1::Job& j) {
    return j.state() == v1::JOB_STATE_RUNNING && fs::exists(job_dir / "pid");
  });
  d.Signal(SIGTERM);
  EXPECT_EQ(d.Wait(), 0) << d.log();
  const CommandResult state =
      RunCommand({"/usr/bin/sqlite3", d.db().string(),
                  "SELECT state FROM jobs WHERE id = " + std::to_string(id) + ";"});
  EXPECT_EQ(state.out, "queued\n") << state.err;
  EXPECT_FALSE(fs::exists(job_dir / "signal_deaths"));
}

TEST(ProcessExecutor, CancelStopsTheChild) {
  Daemon d(FreshDir("cancel-child"));
  ASSERT_TRUE(d.Start({"--calibrate", "0"})) << d.log();
  auto stub = d.Stub();
  const int64_t id = SubmitSmall(stub.get(), 5, 1000.0, true);
  const fs::path pid_file = d.data_dir() / "jobs" / ("job-" + std::to_string(id)) / "pid";
  WaitForJob(stub.get(), id, [&](const v1::Job& j) {
    return j.state() == v1::JOB_STATE_RUNNING && fs::exists(pid_file);
  });
  const pid_t child = static_cast<pid_t>(std::atoll(ReadFile(pid_file).c_str()));
  ASSERT_GT(child, 0);
  ASSERT_TRUE(Alive(child));
  v1::CancelJobRequest req;
  req.set_job_id(id);
  v1::Job job;
  ASSERT_TRUE(stub->CancelJob(Context().get(), req, &job).ok());
  EXPECT_EQ(WaitForJob(stub.get(), id, IsFinal).state(), v1::JOB_STATE_CANCELLED);
  for (int k = 0; k < 50 && Alive(child); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_FALSE(Alive(child));
}

TEST(ProcessExecutor, AKilledDaemonsChildStopsAndTheNextDaemonResumesItsJob) {
  Daemon d(FreshDir("orphan"));
  const std::vector<std::string> args = {"--checkpoint-interval", "0.2", "--calibrate", "0"};
  ASSERT_TRUE(d.Start(args)) << d.log();
  auto stub = d.Stub();
  // 40 s of a bed that never comes to rest: seconds of wall time on any
  // machine, so that the daemon is killed while its child runs
  const int64_t id = SubmitSmall(stub.get(), 6, 40.0, true);
  const fs::path pid_file = d.data_dir() / "jobs" / ("job-" + std::to_string(id)) / "pid";
  const fs::path ckpt = d.data_dir() / "checkpoints" / ("job-" + std::to_string(id) + ".ckpt");
  WaitForJob(stub.get(), id, [&](const v1::Job& j) {
    return j.progress().fraction() > 0.1 && fs::exists(pid_file) && fs::exists(ckpt);
  });
  const pid_t child = static_cast<pid_t>(std::atoll(ReadFile(pid_file).c_str()));
  ASSERT_TRUE(Alive(child));
  d.Signal(SIGKILL);
  EXPECT_EQ(d.Wait(), 128 + SIGKILL);
  // the child got SIGTERM with its parent's death: it checkpoints and stops
  for (int k = 0; k < 100 && Alive(child); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_FALSE(Alive(child));
  const std::string status =
      ReadFile(d.data_dir() / "jobs" / ("job-" + std::to_string(id)) / "status.json");
  EXPECT_NE(status.find("STOPPED"), std::string::npos) << status;

  ASSERT_TRUE(d.Start(args)) << d.log();
  stub = d.Stub();
  const v1::Job done = WaitForJob(stub.get(), id, IsFinal, 120);
  EXPECT_EQ(done.state(), v1::JOB_STATE_COMPLETED) << d.log();
  EXPECT_EQ(done.attempts(), 2);
}

}  // namespace
}  // namespace segfill::testing
