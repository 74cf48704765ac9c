// The slurm executor's decisions against a scripted cluster (no Slurm): the
// test plays the node, writing what a job would write, and the cluster,
// answering squeue as it pleases. What a real cluster cannot be made to do
// on demand: a result that does not check out, a node with another engine,
// a scancel from outside, slurmctld not answering, a daemon shutdown.
#include "server/slurm_executor.h"

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <mutex>
#include <thread>

#include "server/sha256.h"

namespace segfill::server {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

class FakeSlurm : public SlurmClient {
 public:
  Status Submit(const SlurmSubmit& request, int64_t* slurm_job_id) override {
    std::lock_guard lock(mu_);
    if (refusals_ > 0) {
      --refusals_;
      return {refusal_code_, "sbatch failed: " + refusal_};
    }
    *slurm_job_id = next_id_++;
    jobs_[*slurm_job_id] = {"PENDING", "", ""};
    submitted_.push_back(request);
    return OkStatus();
  }
  Status Cancel(int64_t slurm_job_id) override {
    std::lock_guard lock(mu_);
    jobs_[slurm_job_id].state = "CANCELLED";
    ++cancels_;
    return OkStatus();
  }
  Status Query(int64_t slurm_job_id, SlurmJobInfo* info, bool* found,
               std::chrono::system_clock::time_point* as_of) override {
    std::lock_guard lock(mu_);
    ++queries_;
    if (down_) return {ErrorCode::kUnavailable, "squeue failed: slurmctld not responding"};
    *as_of = std::chrono::system_clock::now();
    const auto it = jobs_.find(slurm_job_id);
    *found = it != jobs_.end();
    if (*found) *info = it->second;
    return OkStatus();
  }

  void Set(int64_t id, const std::string& state) {
    std::lock_guard lock(mu_);
    jobs_[id] = {state, "node7", ""};
  }
  void RefuseSubmissions(int n, ErrorCode code, const std::string& why) {
    std::lock_guard lock(mu_);
    refusals_ = n;
    refusal_code_ = code;
    refusal_ = why;
  }
  void SetDown(bool down) {
    std::lock_guard lock(mu_);
    down_ = down;
  }
  int submissions() {
    std::lock_guard lock(mu_);
    return static_cast<int>(submitted_.size());
  }
  int64_t last_id() {
    std::lock_guard lock(mu_);
    return next_id_ - 1;
  }
  int cancels() {
    std::lock_guard lock(mu_);
    return cancels_;
  }
  int queries() {
    std::lock_guard lock(mu_);
    return queries_;
  }

 private:
  std::mutex mu_;
  int64_t next_id_ = 100;
  std::map<int64_t, SlurmJobInfo> jobs_;
  std::vector<SlurmSubmit> submitted_;
  bool down_ = false;
  int refusals_ = 0;
  ErrorCode refusal_code_ = ErrorCode::kUnavailable;
  std::string refusal_;
  int cancels_ = 0;
  int queries_ = 0;
};

class SlurmExecutorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("segfill-executor-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ASSERT_TRUE(Store::Open(dir_ / "segfill.db", &store_).ok());
    NewJob job;
    job.scene.set_name("scripted");
    job.canonical_scene_json = "{}";
    job.scene_sha256 = "scene-sha";
    job.cache_key = "key";
    job.engine_version = "engine-1";
    job.name = "scripted";
    job.owner = "test";
    std::vector<SubmitOutcome> out;
    ASSERT_TRUE(store_->Submit({job}, &out).ok());
    std::optional<ClaimedJob> claimed;
    ASSERT_TRUE(store_->ClaimNext(&claimed).ok());
    ASSERT_TRUE(claimed);
    claimed_ = *claimed;
    SlurmOptions options;
    options.shared_dir = dir_ / "shared";
    options.runner = "/usr/local/bin/segfilld";
    options.poll_interval_s = 0.05;
    options.max_resubmits = 2;
    executor_ = std::make_unique<SlurmExecutor>(store_.get(), &slurm_, options, 30.0);
    control_.cancel = &cancel_;
    control_.checkpoint_request = &stop_;
  }
  void TearDown() override {
    if (runner_.joinable()) runner_.join();
    fs::remove_all(dir_);
  }

  void Start() {
    runner_ = std::thread([this] { done_ = executor_->Run(claimed_, control_); });
  }
  Execution Finish() {
    runner_.join();
    return done_;
  }
  void WaitForSubmissions(int n) {
    for (int k = 0; k < 1000 && slurm_.submissions() < n; ++k) std::this_thread::sleep_for(10ms);
    ASSERT_EQ(slurm_.submissions(), n);
  }
  fs::path JobDir() const { return executor_->JobDir(claimed_.job.id()); }

  // what `segfilld run --status` writes on the node
  void WriteStatus(RunnerStatus::State state, const std::string& bed = "",
                   const std::string& engine = "engine-1") {
    RunnerStatus s;
    s.set_state(state);
    s.set_scene_sha256("scene-sha");
    s.set_engine_version(engine);
    s.mutable_progress()->set_fraction(state == RunnerStatus::COMPLETED ? 1.0 : 0.4);
    s.set_updated_at_ms(++clock_ms_);
    if (state == RunnerStatus::COMPLETED) {
      fs::create_directories(JobDir() / "out");
      std::ofstream(JobDir() / "out" / "bed.csv") << bed;
      std::ofstream(JobDir() / "out" / "summary.json")
          << R"({"summary": {"particles": 2, "engine_version": "engine-1"},
                 "segregation": {"x_sections": 9}})";
      s.set_bed_sha256(Sha256Hex("id,x\n1,0\n2,0\n"));
      s.set_bed_particles(2);
    }
    std::string json;
    ASSERT_TRUE(google::protobuf::util::MessageToJsonString(s, &json).ok());
    std::ofstream(JobDir() / "status.json.tmp") << json;
    fs::rename(JobDir() / "status.json.tmp", JobDir() / "status.json");
  }

  std::vector<SlurmRecord> Records() {
    std::vector<SlurmRecord> records;
    EXPECT_TRUE(store_->SlurmJobsOf(claimed_.job.id(), &records).ok());
    return records;
  }

  fs::path dir_;
  std::unique_ptr<Store> store_;
  FakeSlurm slurm_;
  std::unique_ptr<SlurmExecutor> executor_;
  ClaimedJob claimed_;
  std::atomic<bool> cancel_{false};
  std::atomic<bool> stop_{false};
  RunControl control_;
  std::thread runner_;
  Execution done_;
  int64_t clock_ms_ = 0;
};

TEST_F(SlurmExecutorTest, CheckedResultCompletesTheJob) {
  Start();
  WaitForSubmissions(1);
  slurm_.Set(slurm_.last_id(), "RUNNING");
  WriteStatus(RunnerStatus::COMPLETED, "id,x\n1,0\n2,0\n");
  const Execution e = Finish();
  ASSERT_EQ(e.run.status, RunStatus::kCompleted) << e.run.error.message();
  EXPECT_EQ(e.bed_csv, JobDir() / "out" / "bed.csv");
  EXPECT_EQ(e.bed_particles, 2);
  EXPECT_EQ(e.run.summary.particles(), 2);
  EXPECT_EQ(e.run.segregation.x_sections(), 9);
  const auto records = Records();
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].outcome, "completed");
  EXPECT_FALSE(records[0].active);
}

TEST_F(SlurmExecutorTest, BedThatIsNotTheReportedOneIsRefused) {
  Start();
  WaitForSubmissions(1);
  WriteStatus(RunnerStatus::COMPLETED, "id,x\n1,0\n");  // cut short
  const Execution e = Finish();
  ASSERT_EQ(e.run.status, RunStatus::kFailed);
  EXPECT_EQ(e.run.error.code(), "io");
  EXPECT_NE(e.run.error.message().find("not the bed it reported"), std::string::npos)
      << e.run.error.message();
  EXPECT_EQ(Records().at(0).outcome, "failed");
}

TEST_F(SlurmExecutorTest, ResultOfAnotherEngineIsRefused) {
  Start();
  WaitForSubmissions(1);
  WriteStatus(RunnerStatus::COMPLETED, "id,x\n1,0\n2,0\n", "engine-0");
  const Execution e = Finish();
  ASSERT_EQ(e.run.status, RunStatus::kFailed);
  EXPECT_NE(e.run.error.message().find("engine engine-0 but the job is for engine "
                                       "engine-1"),
            std::string::npos)
      << e.run.error.message();
}

TEST_F(SlurmExecutorTest, EngineFailureOnTheNodeIsTheJobsFailure) {
  Start();
  WaitForSubmissions(1);
  RunnerStatus s;
  s.set_state(RunnerStatus::FAILED);
  s.mutable_error()->set_code("diverged");
  s.mutable_error()->set_message("velocity of particle 3 is not finite");
  s.mutable_error()->set_step(1234);
  std::string json;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(s, &json).ok());
  std::ofstream(JobDir() / "status.json") << json;
  const Execution e = Finish();
  ASSERT_EQ(e.run.status, RunStatus::kFailed);
  EXPECT_EQ(e.run.error.code(), "diverged");
  EXPECT_EQ(e.run.error.step(), 1234);
  EXPECT_EQ(slurm_.submissions(), 1) << "an engine failure is not retried";
}

TEST_F(SlurmExecutorTest, ScancelOutsideSegfillFailsTheJob) {
  Start();
  WaitForSubmissions(1);
  WriteStatus(RunnerStatus::RUNNING);
  slurm_.Set(slurm_.last_id(), "CANCELLED");
  const Execution e = Finish();
  ASSERT_EQ(e.run.status, RunStatus::kFailed);
  EXPECT_EQ(e.run.error.code(), "slurm");
  EXPECT_NE(e.run.error.message().find("ended CANCELLED on node7"), std::string::npos)
      << e.run.error.message();
  EXPECT_NE(e.run.error.message().find("cancelled in Slurm, not through segfill"),
            std::string::npos);
  EXPECT_EQ(slurm_.submissions(), 1);
}

TEST_F(SlurmExecutorTest, SlurmNotAnsweringIsWaitedOutNotTakenForAVanishedJob) {
  slurm_.SetDown(true);
  Start();
  WaitForSubmissions(1);
  const int before = slurm_.queries();
  while (slurm_.queries() < before + 10) std::this_thread::sleep_for(10ms);
  slurm_.SetDown(false);
  WriteStatus(RunnerStatus::COMPLETED, "id,x\n1,0\n2,0\n");
  const Execution e = Finish();
  EXPECT_EQ(e.run.status, RunStatus::kCompleted) << e.run.error.message();
  EXPECT_EQ(slurm_.submissions(), 1) << "no resubmission while squeue failed";
}

TEST_F(SlurmExecutorTest, ShutdownLeavesTheSlurmJobRunningAndFollowed) {
  Start();
  WaitForSubmissions(1);
  slurm_.Set(slurm_.last_id(), "RUNNING");
  stop_ = true;
  const Execution e = Finish();
  EXPECT_EQ(e.run.status, RunStatus::kCancelled);
  EXPECT_EQ(slurm_.cancels(), 0);
  const auto records = Records();
  ASSERT_EQ(records.size(), 1u);
  EXPECT_TRUE(records[0].active) << "the next start attaches to it";

  // the next Run (a restarted daemon) follows the same Slurm job
  stop_ = false;
  Start();
  std::this_thread::sleep_for(200ms);
  WriteStatus(RunnerStatus::COMPLETED, "id,x\n1,0\n2,0\n");
  EXPECT_EQ(Finish().run.status, RunStatus::kCompleted);
  EXPECT_EQ(slurm_.submissions(), 1);
}

TEST_F(SlurmExecutorTest, TimeLimitResubmitsAndTheOldIdCannotComeBack) {
  Start();
  WaitForSubmissions(1);
  const int64_t first = slurm_.last_id();
  WriteStatus(RunnerStatus::STOPPED);  // SIGTERM from --signal, checkpoint written
  slurm_.Set(first, "TIMEOUT");
  WaitForSubmissions(2);
  EXPECT_EQ(slurm_.cancels(), 1) << "the ended id is cancelled before the new one starts";
  WriteStatus(RunnerStatus::COMPLETED, "id,x\n1,0\n2,0\n");
  EXPECT_EQ(Finish().run.status, RunStatus::kCompleted);
  const auto records = Records();
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0].state, "TIMEOUT");
  EXPECT_EQ(records[0].outcome, "resubmitted");
  EXPECT_NE(records[0].reason.find("ended TIMEOUT on node7; it stopped after a checkpoint at 40 %"),
            std::string::npos)
      << records[0].reason;
  EXPECT_EQ(records[1].outcome, "completed");
}

TEST_F(SlurmExecutorTest, EndStateThatSlurmTakesBackIsFollowedOn) {
  // a requeue can show FAILED for a moment before PENDING
  Start();
  WaitForSubmissions(1);
  slurm_.Set(slurm_.last_id(), "FAILED");
  std::this_thread::sleep_for(1s);  // within the executor's wait for the job's files
  slurm_.Set(slurm_.last_id(), "PENDING");
  std::this_thread::sleep_for(5s);
  EXPECT_EQ(slurm_.submissions(), 1);
  WriteStatus(RunnerStatus::COMPLETED, "id,x\n1,0\n2,0\n");
  EXPECT_EQ(Finish().run.status, RunStatus::kCompleted);
  EXPECT_EQ(slurm_.submissions(), 1);
  EXPECT_EQ(Records().at(0).outcome, "completed");
}

TEST_F(SlurmExecutorTest, SbatchThatCannotReachSlurmIsTriedAgain) {
  slurm_.RefuseSubmissions(3, ErrorCode::kUnavailable, "Unable to contact slurm controller");
  Start();
  WaitForSubmissions(1);
  WriteStatus(RunnerStatus::COMPLETED, "id,x\n1,0\n2,0\n");
  EXPECT_EQ(Finish().run.status, RunStatus::kCompleted);
}

TEST_F(SlurmExecutorTest, SbatchRefusalFailsTheJobWithSlurmsWords) {
  slurm_.RefuseSubmissions(1, ErrorCode::kFailedPrecondition, "Invalid partition name specified");
  Start();
  const Execution e = Finish();
  ASSERT_EQ(e.run.status, RunStatus::kFailed);
  EXPECT_EQ(e.run.error.code(), "slurm");
  EXPECT_EQ(e.run.error.message(), "sbatch failed: Invalid partition name specified");
  EXPECT_TRUE(Records().empty());
}

TEST_F(SlurmExecutorTest, CancelScancelsAndRecordsIt) {
  Start();
  WaitForSubmissions(1);
  cancel_ = true;
  EXPECT_EQ(Finish().run.status, RunStatus::kCancelled);
  EXPECT_EQ(slurm_.cancels(), 1);
  EXPECT_EQ(Records().at(0).outcome, "cancelled");
}

TEST_F(SlurmExecutorTest, LabelsOverrideTheResourcesAndAreChecked) {
  v1::SubmitJobRequest request;
  (*request.mutable_labels())["slurm.time"] = "90";
  (*request.mutable_labels())["slurm.partition"] = "long; rm -rf /";
  const auto issues = executor_->CheckRequest(request, "jobs[3].");
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].field, "jobs[3].labels[slurm.partition]");
  SlurmResources base;
  base.time_limit = "1:00:00";
  base.cpus_per_task = 2;
  const SlurmResources r = ResourcesFor(base, {{"slurm.time", "90"}, {"slurm.mem", "2G"}});
  EXPECT_EQ(r.time_limit, "90");
  EXPECT_EQ(r.mem, "2G");
  EXPECT_EQ(r.cpus_per_task, 2);
  for (const char* good : {"30", "30:00", "1:30:00", "2-0", "2-12:00", "2-12:00:00"}) {
    EXPECT_EQ(CheckTimeLimit(good), "") << good;
  }
  for (const char* bad : {"", "1:60", "1-24:00", "a", "1:2:3:4", "-1"}) {
    EXPECT_NE(CheckTimeLimit(bad), "") << bad;
  }
}

}  // namespace
}  // namespace segfill::server
