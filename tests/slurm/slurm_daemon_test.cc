// segfilld serve --executor slurm against a real single-node Slurm
// (deploy/slurm/single-node-cluster.sh, a ctest fixture): submit, progress,
// the result equal to the local executor's, cancel, a Slurm job stopped by
// `scancel --signal` and resumed, a daemon killed mid-job and restarted, a
// Slurm job that vanished, and a job that Slurm calls COMPLETED but that
// wrote nothing. Scenes of 200 particles: seconds each.
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <thread>

#include "daemon_harness.h"
#include "engine/scene_io.h"
#include "server/sha256.h"

namespace segfill::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// A slurm daemon that looks often: tests wait seconds, not minutes.
const std::vector<std::string> kSlurmFlags = {"--executor",
                                              "slurm",
                                              "--workers",
                                              "2",
                                              "--slurm-poll-interval",
                                              "0.2",
                                              "--checkpoint-interval",
                                              "0.5",
                                              "--calibrate",
                                              "0",
                                              "--slurm-cpus-per-task",
                                              "1"};

std::vector<std::string> SlurmFlags(std::vector<std::string> more = {}) {
  std::vector<std::string> flags = kSlurmFlags;
  flags.insert(flags.end(), more.begin(), more.end());
  return flags;
}

// The glass-beads demo with 200 particles and a fixed 10 us time step
// (100,000 steps per simulated second, whatever the automatic step would
// be), stopped at max_time s. The step sets how long a job runs, and the
// tests need seconds of it, many status and checkpoint intervals: with 25 us
// the 3 s job ran in about 1 s on the Zen 5 host, and a WatchJob saw one
// progress update in it.
v1::Scene SmallDemo(double max_time) {
  v1::Scene scene;
  std::string error;
  if (!LoadSceneFile(SEGFILL_SOURCE_DIR "/scenes/demo-glass-beads.json", &scene, &error)) {
    ADD_FAILURE() << error;
  }
  scene.mutable_chute()->set_particle_count(200);
  scene.mutable_numerics()->mutable_end()->set_max_time(max_time);
  scene.mutable_numerics()->set_time_step(10e-6);
  return scene;
}

bool IsFinal(const v1::Job& j) {
  return j.state() == v1::JOB_STATE_COMPLETED || j.state() == v1::JOB_STATE_FAILED ||
         j.state() == v1::JOB_STATE_CANCELLED;
}

int64_t SubmitOk(const Daemon& d, const v1::Scene& scene,
                 const std::map<std::string, std::string>& labels = {}) {
  v1::SubmitJobRequest req;
  *req.mutable_scene() = scene;
  req.set_force(true);
  req.mutable_labels()->insert(labels.begin(), labels.end());
  v1::SubmitJobResponse resp;
  auto ctx = Context();
  const grpc::Status s = d.Stub()->SubmitJob(ctx.get(), req, &resp);
  EXPECT_TRUE(s.ok()) << s.error_message();
  return resp.job().id();
}

v1::Job WaitFinal(const Daemon& d, int64_t id, double timeout_s = 150.0) {
  auto stub = d.Stub();
  return WaitForJob(stub.get(), id, IsFinal, timeout_s);
}

// Waits until the job reports progress of at least `fraction`.
v1::Job WaitProgress(const Daemon& d, int64_t id, double fraction) {
  auto stub = d.Stub();
  return WaitForJob(
      stub.get(), id,
      [&](const v1::Job& j) { return IsFinal(j) || j.progress().fraction() >= fraction; }, 120.0);
}

// Starts a slurm daemon in d, submits the scene and waits until its Slurm job
// got to `fraction`, well before its end; 0 when that failed.
int64_t StartMidJob(Daemon& d, const v1::Scene& scene, double fraction) {
  if (!d.Start(SlurmFlags())) {
    ADD_FAILURE() << d.log();
    return 0;
  }
  const int64_t id = SubmitOk(d, scene);
  const double reached = WaitProgress(d, id, fraction).progress().fraction();
  if (reached < fraction || reached > 0.9) {
    ADD_FAILURE() << "progress " << reached << ", not between " << fraction << " and 0.9\n"
                  << d.log();
    return 0;
  }
  return id;
}

v1::Result GetResult(const Daemon& d, int64_t id) {
  v1::GetResultRequest req;
  req.set_job_id(id);
  v1::Result result;
  auto ctx = Context();
  const grpc::Status s = d.Stub()->GetResult(ctx.get(), req, &result);
  EXPECT_TRUE(s.ok()) << s.error_message();
  return result;
}

// Rows of a query on the daemon's database, cells joined by '|'.
std::vector<std::string> Query(const fs::path& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  std::vector<std::string> rows;
  EXPECT_EQ(sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr), SQLITE_OK);
  sqlite3_busy_timeout(db, 10000);
  sqlite3_stmt* stmt = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK)
      << sqlite3_errmsg(db);
  while (stmt && sqlite3_step(stmt) == SQLITE_ROW) {
    std::string row;
    for (int c = 0; c < sqlite3_column_count(stmt); ++c) {
      const auto* text = sqlite3_column_text(stmt, c);
      if (c > 0) row.push_back('|');
      if (text) row.append(reinterpret_cast<const char*>(text));
    }
    rows.push_back(row);
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return rows;
}

// slurm_jobs of a job: "slurm_job_id|state|node|active|outcome|reason", oldest first.
std::vector<std::string> SlurmRows(const Daemon& d, int64_t id) {
  return Query(d.db(),
               "SELECT slurm_job_id, state, coalesce(node, ''), active, "
               "coalesce(outcome, ''), coalesce(reason, '') FROM slurm_jobs "
               "WHERE job_id = " +
                   std::to_string(id) + " ORDER BY id;");
}

int64_t SlurmJobId(const std::string& row) { return std::stoll(row.substr(0, row.find('|'))); }

// SIGKILL to the daemon, which leaves the job's Slurm job running; that
// Slurm job's slurm_jobs row.
std::string KillDaemon(Daemon& d, int64_t id) {
  d.Signal(SIGKILL);
  EXPECT_EQ(d.Wait(), 128 + SIGKILL);
  const auto rows = SlurmRows(d, id);
  EXPECT_EQ(rows.size(), 1u);
  return rows.empty() ? "0|" : rows[0];
}

CommandResult Slurm(const std::vector<std::string>& argv) {
  std::vector<std::string> full = argv;
  full[0] = "/usr/bin/" + argv[0];
  return RunCommand(full, {}, 30.0);
}

// squeue's state of a Slurm job ("" when it lists none).
std::string SlurmState(int64_t slurm_id) {
  CommandResult r = Slurm({"squeue", "--noheader", "--states=all",
                           "--jobs=" + std::to_string(slurm_id), "--format=%T"});
  while (!r.out.empty() && r.out.back() == '\n') r.out.pop_back();
  return r.out;
}

// Polls squeue for up to 10 s until done(state); the last state seen.
std::string WaitForSlurm(int64_t slurm_id, const std::function<bool(const std::string&)>& done) {
  std::string state = SlurmState(slurm_id);
  for (int k = 0; k < 100 && !done(state); ++k) {
    std::this_thread::sleep_for(100ms);
    state = SlurmState(slurm_id);
  }
  return state;
}

std::string Hostname() {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  return host;
}

// What `segfilld run` (the local executor's runner) makes of the scene.
struct Reference {
  std::string bed_sha256;
  v1::Segregation segregation;
};

Reference RunLocally(const v1::Scene& scene, const std::string& name) {
  const fs::path dir = FreshDir(name);
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(scene, &json, options);
  std::ofstream(dir / "scene.json") << json;
  const CommandResult r = RunCommand({SEGFILLD_PATH, "run", (dir / "scene.json").string(), "--out",
                                      (dir / "out").string(), "--threads", "1"},
                                     {}, 120.0);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  Reference ref;
  ref.bed_sha256 = server::Sha256FileHex(dir / "out" / "bed.csv").value_or("none");
  v1::RunReport report;
  EXPECT_TRUE(
      google::protobuf::util::JsonStringToMessage(ReadFile(dir / "out" / "summary.json"), &report)
          .ok());
  ref.segregation = report.segregation();
  return ref;
}

void ExpectSameResult(const v1::Result& result, const Reference& ref) {
  EXPECT_EQ(result.bed_sha256(), ref.bed_sha256);
  EXPECT_TRUE(
      google::protobuf::util::MessageDifferencer::Equals(result.segregation(), ref.segregation))
      << result.segregation().ShortDebugString() << "\nvs\n"
      << ref.segregation.ShortDebugString();
}

// The job's last Slurm run started from the checkpoint, and the result is
// the uninterrupted run's, bit for bit.
void ExpectResumedWithTheSameResult(const Daemon& d, int64_t id, const v1::Scene& scene) {
  const std::string status =
      ReadFile(d.data_dir() / ("slurm/jobs/job-" + std::to_string(id)) / "status.json");
  EXPECT_NE(status.find("\"resumed\": true"), std::string::npos) << status;
  ExpectSameResult(GetResult(d, id), RunLocally(scene, "reference-" + std::to_string(id)));
}

class SlurmTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // no skipping: without a cluster these tests fail
    const char* conf = std::getenv("SLURM_CONF");
    ASSERT_TRUE(conf && fs::exists(conf))
        << "SLURM_CONF unset or missing: start deploy/slurm/single-node-cluster.sh (ctest does)";
    const CommandResult ping = Slurm({"scontrol", "ping"});
    ASSERT_NE(ping.out.find("UP"), std::string::npos) << ping.out << ping.err;
  }
};

TEST_F(SlurmTest, JobRunsOnTheNodeWithProgressAndTheLocalExecutorsResult) {
  const v1::Scene scene = SmallDemo(3.0);
  Daemon local(FreshDir("local"));
  ASSERT_TRUE(local.Start({"--calibrate", "0"})) << local.log();
  const int64_t local_id = SubmitOk(local, scene);

  Daemon d(FreshDir("slurm"));
  ASSERT_TRUE(d.Start(SlurmFlags())) << d.log();
  const int64_t id = SubmitOk(d, scene);
  // progress streams from the node's status file through WatchJob
  v1::WatchJobRequest req;
  req.set_job_id(id);
  auto ctx = Context("", 150.0);
  auto stream = d.Stub()->WatchJob(ctx.get(), req);
  v1::JobProgress p;
  int partial = 0;
  v1::JobState last = v1::JOB_STATE_UNSPECIFIED;
  while (stream->Read(&p)) {
    if (p.state() == v1::JOB_STATE_RUNNING && p.fraction() > 0 && p.fraction() < 1) ++partial;
    last = p.state();
  }
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_EQ(last, v1::JOB_STATE_COMPLETED) << d.log();
  EXPECT_GE(partial, 2) << "progress updates from the running Slurm job";

  const v1::Job local_job = WaitFinal(local, local_id);
  ASSERT_EQ(local_job.state(), v1::JOB_STATE_COMPLETED) << local.log();
  const v1::Result from_slurm = GetResult(d, id);
  const v1::Result from_local = GetResult(local, local_id);
  ExpectSameResult(from_slurm, {from_local.bed_sha256(), from_local.segregation()});
  EXPECT_TRUE(fs::exists(d.data_dir() / ("beds/" + from_slurm.bed_sha256() + ".csv")));

  const auto rows = SlurmRows(d, id);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_GT(SlurmJobId(rows[0]), 0);
  EXPECT_NE(rows[0].find("|" + Hostname() + "|0|completed|result checked"), std::string::npos)
      << rows[0];
  // the run left its record, not its bulk
  const fs::path job_dir = d.data_dir() / ("slurm/jobs/job-" + std::to_string(id));
  EXPECT_TRUE(fs::exists(job_dir / "status.json"));
  EXPECT_FALSE(fs::exists(job_dir / "out"));
  EXPECT_FALSE(fs::exists(job_dir / "checkpoint.ckpt"));
}

TEST_F(SlurmTest, CancelScancelsTheSlurmJob) {
  Daemon d(FreshDir("cancel"));
  ASSERT_TRUE(d.Start(SlurmFlags())) << d.log();
  const int64_t id = SubmitOk(d, SmallDemo(60.0));  // far longer than the test waits
  ASSERT_GT(WaitProgress(d, id, 0.001).progress().fraction(), 0.0) << d.log();
  v1::CancelJobRequest req;
  req.set_job_id(id);
  v1::Job job;
  auto ctx = Context();
  ASSERT_TRUE(d.Stub()->CancelJob(ctx.get(), req, &job).ok());
  EXPECT_EQ(job.state(), v1::JOB_STATE_CANCELLED);
  const auto rows = SlurmRows(d, id);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_NE(rows[0].find("|CANCELLED|"), std::string::npos) << rows[0];
  EXPECT_NE(rows[0].find("|0|cancelled|"), std::string::npos) << rows[0];
  EXPECT_EQ(
      WaitForSlurm(SlurmJobId(rows[0]), [](const std::string& s) { return s == "CANCELLED"; }),
      "CANCELLED")
      << "Slurm's own view of the job";
}

TEST_F(SlurmTest, SlurmJobStoppedBySignalResumesFromItsCheckpoint) {
  const v1::Scene scene = SmallDemo(3.0);
  Daemon d(FreshDir("signal"));
  const int64_t id = StartMidJob(d, scene, 0.2);
  ASSERT_GT(id, 0);
  const auto before = SlurmRows(d, id);
  ASSERT_EQ(before.size(), 1u);
  // what Slurm does before a time limit (--signal=B:TERM@N) or a preemption
  const CommandResult sig =
      Slurm({"scancel", "--signal=TERM", "--batch", std::to_string(SlurmJobId(before[0]))});
  ASSERT_EQ(sig.exit_code, 0) << sig.err;

  const v1::Job job = WaitFinal(d, id);
  ASSERT_EQ(job.state(), v1::JOB_STATE_COMPLETED) << d.log();
  const auto rows = SlurmRows(d, id);
  ASSERT_EQ(rows.size(), 2u) << d.log();
  EXPECT_NE(rows[0].find("|0|resubmitted|"), std::string::npos) << rows[0];
  EXPECT_NE(rows[0].find("stopped after a checkpoint"), std::string::npos) << rows[0];
  EXPECT_NE(rows[1].find("|completed|result checked"), std::string::npos) << rows[1];
  ExpectResumedWithTheSameResult(d, id, scene);
}

TEST_F(SlurmTest, SlurmJobRequeuedBySlurmResumesUnderItsOwnId) {
  // what a preemption with PreemptMode=REQUEUE does: the same Slurm job runs again
  const v1::Scene scene = SmallDemo(3.0);
  Daemon d(FreshDir("requeue"));
  const int64_t id = StartMidJob(d, scene, 0.2);
  ASSERT_GT(id, 0);
  const int64_t slurm_id = SlurmJobId(SlurmRows(d, id).at(0));
  ASSERT_EQ(Slurm({"scontrol", "requeue", std::to_string(slurm_id)}).exit_code, 0);
  EXPECT_EQ(WaitForSlurm(slurm_id, [](const std::string& s) { return s == "PENDING"; }), "PENDING");
  // Slurm holds a requeued job back for a while (BeginTime); let it go, but
  // not within the second of the requeue (slurmd then refuses the new start
  // as "Job credential revoked", and the daemon rightly resubmits)
  std::this_thread::sleep_for(2s);
  ASSERT_EQ(
      Slurm({"scontrol", "update", "jobid=" + std::to_string(slurm_id), "StartTime=now"}).exit_code,
      0);
  const v1::Job job = WaitFinal(d, id);
  ASSERT_EQ(job.state(), v1::JOB_STATE_COMPLETED) << d.log();
  const auto rows = SlurmRows(d, id);
  ASSERT_EQ(rows.size(), 1u) << "followed through the requeue, not resubmitted: " << rows[0];
  EXPECT_NE(rows[0].find("|completed|result checked"), std::string::npos) << rows[0];
  ExpectResumedWithTheSameResult(d, id, scene);
}

TEST_F(SlurmTest, RestartedDaemonFollowsTheSlurmJobItLeftRunning) {
  const v1::Scene scene = SmallDemo(3.0);
  Daemon d(FreshDir("restart"));
  const int64_t id = StartMidJob(d, scene, 0.1);
  ASSERT_GT(id, 0);
  const int64_t slurm_id = SlurmJobId(KillDaemon(d, id));
  const std::string state = SlurmState(slurm_id);
  EXPECT_TRUE(state == "RUNNING" || state == "COMPLETED" || state == "COMPLETING") << state;

  ASSERT_TRUE(d.Start(SlurmFlags())) << d.log();
  const v1::Job job = WaitFinal(d, id);
  ASSERT_EQ(job.state(), v1::JOB_STATE_COMPLETED) << d.log();
  EXPECT_NE(d.log().find("following Slurm job " + std::to_string(slurm_id) + " again"),
            std::string::npos)
      << d.log();
  const auto rows = SlurmRows(d, id);
  ASSERT_EQ(rows.size(), 1u) << "one Slurm job, followed by both daemons";
  EXPECT_NE(rows[0].find("|completed|result checked"), std::string::npos) << rows[0];
  ExpectSameResult(GetResult(d, id), RunLocally(scene, "restart-reference"));
}

TEST_F(SlurmTest, VanishedSlurmJobIsDetectedAndSubmittedAgain) {
  const v1::Scene scene = SmallDemo(3.0);
  Daemon d(FreshDir("vanish"));
  const int64_t id = StartMidJob(d, scene, 0.1);
  ASSERT_GT(id, 0);
  // while the daemon is down the job's Slurm job stops and Slurm forgets it:
  // stop it for real, and point the record at an id Slurm never had
  const int64_t slurm_id = SlurmJobId(KillDaemon(d, id));
  ASSERT_EQ(Slurm({"scancel", "--signal=TERM", "--batch", std::to_string(slurm_id)}).exit_code, 0);
  WaitForSlurm(slurm_id, [](const std::string& s) { return s != "RUNNING"; });
  Query(d.db(),
        "UPDATE slurm_jobs SET slurm_job_id = 99999999 WHERE job_id = " + std::to_string(id) + ";");

  ASSERT_TRUE(d.Start(SlurmFlags())) << d.log();
  const v1::Job job = WaitFinal(d, id);
  ASSERT_EQ(job.state(), v1::JOB_STATE_COMPLETED) << d.log();
  const auto rows = SlurmRows(d, id);
  ASSERT_EQ(rows.size(), 2u) << d.log();
  EXPECT_NE(rows[0].find("99999999|VANISHED|"), std::string::npos) << rows[0];
  EXPECT_NE(rows[0].find("|0|resubmitted|Slurm job 99999999 vanished from Slurm"),
            std::string::npos)
      << rows[0];
  ExpectSameResult(GetResult(d, id), RunLocally(scene, "vanish-reference"));
}

TEST_F(SlurmTest, CompletedInSlurmWithoutAResultIsAFailureWithTheReason) {
  // the runner is /bin/true: Slurm reports COMPLETED, exit 0, and nothing was run
  Daemon d(FreshDir("no-result"));
  ASSERT_TRUE(d.Start(SlurmFlags({"--slurm-runner", "/bin/true", "--slurm-max-resubmits", "1"})))
      << d.log();
  const int64_t id = SubmitOk(d, SmallDemo(1.0));
  const v1::Job job = WaitFinal(d, id);
  ASSERT_EQ(job.state(), v1::JOB_STATE_FAILED) << d.log();
  EXPECT_EQ(job.error().code(), "slurm");
  EXPECT_NE(job.error().message().find("ended COMPLETED"), std::string::npos)
      << job.error().message();
  EXPECT_NE(job.error().message().find("wrote no status"), std::string::npos)
      << job.error().message();
  EXPECT_NE(job.error().message().find("gave up after 2 Slurm jobs"), std::string::npos)
      << job.error().message();
  const auto rows = SlurmRows(d, id);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_NE(rows[0].find("|COMPLETED|"), std::string::npos) << rows[0];
  EXPECT_NE(rows[0].find("|resubmitted|"), std::string::npos) << rows[0];
  EXPECT_NE(rows[1].find("|failed|"), std::string::npos) << rows[1];
}

TEST_F(SlurmTest, BadSlurmSettingsAreRefusedNamingTheField) {
  // config: the daemon does not start
  const CommandResult bad =
      RunCommand({SEGFILLD_PATH, "serve", "--executor", "slurm", "--slurm-time", "2:75:00",
                  "--data-dir", FreshDir("bad-config").string()},
                 {}, 30.0);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("bad value for slurm-time: \"2:75:00\""), std::string::npos) << bad.err;
  const CommandResult bad_executor = RunCommand(
      {SEGFILLD_PATH, "serve", "--executor", "pbs", "--data-dir", FreshDir("bad-exec").string()},
      {}, 30.0);
  EXPECT_EQ(bad_executor.exit_code, 2);
  EXPECT_NE(bad_executor.err.find("executor"), std::string::npos) << bad_executor.err;

  // per-job overrides: every bad label named, nothing queued
  Daemon d(FreshDir("bad-labels"));
  ASSERT_TRUE(d.Start(SlurmFlags({"--workers", "0"}))) << d.log();
  v1::SubmitJobRequest req;
  *req.mutable_scene() = SmallDemo(1.0);
  (*req.mutable_labels())["slurm.mem"] = "lots";
  (*req.mutable_labels())["slurm.time"] = "1-25:00";
  (*req.mutable_labels())["slurm.qos"] = "high";
  (*req.mutable_labels())["slurm.cpus-per-task"] = "0";
  v1::SubmitJobResponse resp;
  auto ctx = Context();
  const grpc::Status s = d.Stub()->SubmitJob(ctx.get(), req, &resp);
  ASSERT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  for (const char* field :
       {"labels[slurm.mem]: not a Slurm memory size", "labels[slurm.time]: not a Slurm time limit",
        "labels[slurm.qos]: unknown Slurm option",
        "labels[slurm.cpus-per-task]: a whole number of CPUs"}) {
    EXPECT_NE(s.error_message().find(field), std::string::npos) << s.error_message();
  }
  EXPECT_TRUE(Query(d.db(), "SELECT id FROM jobs;").empty());

  // a good override reaches sbatch and the database
  d.Signal(SIGTERM);
  d.Wait();
  ASSERT_TRUE(d.Start(SlurmFlags())) << d.log();
  const int64_t id =
      SubmitOk(d, SmallDemo(1.0), {{"slurm.time", "0:05:00"}, {"slurm.mem", "300M"}});
  ASSERT_EQ(WaitFinal(d, id).state(), v1::JOB_STATE_COMPLETED) << d.log();
  const auto rows = Query(d.db(),
                          "SELECT time_limit, mem, cpus_per_task FROM slurm_jobs WHERE "
                          "job_id = " +
                              std::to_string(id) + ";");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0], "0:05:00|300M|1");
  const int64_t slurm_id = SlurmJobId(SlurmRows(d, id).at(0));
  const CommandResult asked = Slurm({"squeue", "--noheader", "--states=all",
                                     "--jobs=" + std::to_string(slurm_id), "--format=%l|%m"});
  EXPECT_EQ(asked.out, "5:00|300M\n") << "Slurm's time limit and memory of the job";

  // what only Slurm can refuse fails the job with Slurm's words, at once
  const int64_t refused = SubmitOk(d, SmallDemo(1.0), {{"slurm.partition", "nosuch"}});
  const v1::Job job = WaitFinal(d, refused, 30.0);
  EXPECT_EQ(job.state(), v1::JOB_STATE_FAILED);
  EXPECT_NE(job.error().message().find("sbatch failed: "), std::string::npos)
      << job.error().message();
  EXPECT_NE(job.error().message().find("partition"), std::string::npos) << job.error().message();
}

}  // namespace
}  // namespace segfill::testing
