// The core with a scripted engine: queue order, cancellation, shutdown,
// failures as job data, validation paths and limits.
#include "server/job_manager.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <thread>

namespace segfill::server {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// Runs "forever" (until cancel or a checkpoint request) when the scene's
// description is "hold", fails when it is "fail", else completes at once.
class FakeEngine : public EnginePort {
 public:
  std::vector<FieldError> Validate(const v1::Scene& scene) override {
    if (scene.name() == "bad") return {{"materials[0].density", "must be > 0"}};
    return {};
  }
  std::string CanonicalJson(const v1::Scene& scene) override { return scene.SerializeAsString(); }
  std::string Version() override { return "fake-1"; }
  RunOutcome Run(const v1::Scene& scene, const RunControl& control) override {
    {
      std::lock_guard lock(mu);
      order.push_back(scene.name());
    }
    RunOutcome out;
    if (scene.description() == "fail") {
      out.status = RunStatus::kFailed;
      out.error.set_code("diverged");
      out.error.set_message("particle velocity is not finite");
      out.error.set_step(42);
      out.error.set_particle(7);
      return out;
    }
    while (scene.description() == "hold" || (gate && !gate->load())) {
      Progress p;
      p.fraction = 0.5;
      if (control.on_progress) control.on_progress(p);
      if (control.cancel && control.cancel->load()) {
        out.status = RunStatus::kCancelled;
        return out;
      }
      if (control.checkpoint_request && control.checkpoint_request->load()) {
        std::ofstream(control.checkpoint_path) << "ckpt";
        control.checkpoint_request->store(false);
        out.status = RunStatus::kCancelled;
        return out;
      }
      std::this_thread::sleep_for(10ms);
    }
    out.status = RunStatus::kCompleted;
    out.summary.set_particles(1);
    out.segregation.set_x_sections(1);
    return out;
  }
  void WriteOutputs(const fs::path& dir, const RunOutcome&) override {
    std::ofstream(dir / "bed.csv") << "id,x,y,z,d\n0,0,0,0,0.001\n";
  }

  std::mutex mu;
  std::vector<std::string> order;
  std::atomic<bool>* gate = nullptr;
};

class JobManagerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("segfill-core-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ASSERT_TRUE(Store::Open(dir_ / "db", &store_).ok());
  }
  void Start(CoreOptions options = {}) {
    options.data_dir = dir_ / "data";
    core_ = std::make_unique<JobManager>(store_.get(), &engine_, options);
    ASSERT_TRUE(core_->Start().ok());
  }
  int64_t Submit(const std::string& name, int priority = 0, const std::string& description = "",
                 const Caller& caller = {"ann", false}) {
    v1::SubmitJobRequest r;
    r.mutable_scene()->set_name(name);
    r.mutable_scene()->set_description(description);
    r.set_priority(priority);
    std::vector<v1::SubmitJobResponse> out;
    const Status s = core_->Submit({r}, false, caller, &out);
    EXPECT_TRUE(s.ok()) << s.message();
    return out.empty() ? 0 : out[0].job().id();
  }
  v1::Job WaitFor(int64_t id, v1::JobState state) {
    v1::Job job;
    for (int k = 0; k < 500; ++k) {
      EXPECT_TRUE(core_->GetJob(id, &job).ok());
      if (job.state() == state) break;
      std::this_thread::sleep_for(10ms);
    }
    return job;
  }

  fs::path dir_;
  std::unique_ptr<Store> store_;
  FakeEngine engine_;
  std::unique_ptr<JobManager> core_;
};

TEST_F(JobManagerTest, RunsByPriorityThenAge) {
  std::atomic<bool> gate{false};
  engine_.gate = &gate;
  Start();
  const int64_t first = Submit("first");
  WaitFor(first, v1::JOB_STATE_RUNNING);
  Submit("low-old", 0);
  Submit("high", 3);
  const int64_t last = Submit("low-new", 0);
  gate = true;
  EXPECT_EQ(WaitFor(last, v1::JOB_STATE_COMPLETED).state(), v1::JOB_STATE_COMPLETED);
  std::lock_guard lock(engine_.mu);
  EXPECT_EQ(engine_.order, (std::vector<std::string>{"first", "high", "low-old", "low-new"}));
}

TEST_F(JobManagerTest, CancelReachesARunningJobWithinASecond) {
  Start();
  const int64_t id = Submit("long", 0, "hold");
  WaitFor(id, v1::JOB_STATE_RUNNING);
  const auto t0 = std::chrono::steady_clock::now();
  v1::Job job;
  ASSERT_TRUE(core_->Cancel(id, {"ann", false}, &job).ok());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s);
  EXPECT_EQ(job.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_FALSE(fs::exists(dir_ / "data" / "checkpoints" / ("job-" + std::to_string(id) + ".ckpt")));
  // cancelling again: it already ended
  EXPECT_EQ(core_->Cancel(id, {"ann", false}, &job).code(), ErrorCode::kFailedPrecondition);
}

TEST_F(JobManagerTest, CancelQueuedAndPermissions) {
  std::atomic<bool> gate{false};
  engine_.gate = &gate;
  Start();
  const int64_t running = Submit("blocker");
  WaitFor(running, v1::JOB_STATE_RUNNING);
  const int64_t queued = Submit("waiting");
  v1::Job job;
  EXPECT_EQ(core_->Cancel(queued, {"bob", false}, &job).code(), ErrorCode::kPermissionDenied);
  ASSERT_TRUE(core_->Cancel(queued, {"boss", true}, &job).ok());
  EXPECT_EQ(job.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(core_->Cancel(9999, {"ann", false}, &job).code(), ErrorCode::kNotFound);
  gate = true;
}

TEST_F(JobManagerTest, ShutdownCheckpointsAndRequeues) {
  Start();
  const int64_t id = Submit("long", 0, "hold");
  WaitFor(id, v1::JOB_STATE_RUNNING);
  core_->Shutdown();
  v1::Job job;
  ASSERT_TRUE(store_->GetJob(id, &job).ok());
  EXPECT_EQ(job.state(), v1::JOB_STATE_QUEUED);
  EXPECT_TRUE(fs::exists(dir_ / "data" / "checkpoints" / ("job-" + std::to_string(id) + ".ckpt")));
}

TEST_F(JobManagerTest, AFailedRunIsJobData) {
  Start();
  const int64_t id = Submit("boom", 0, "fail");
  const v1::Job job = WaitFor(id, v1::JOB_STATE_FAILED);
  ASSERT_EQ(job.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(job.error().code(), "diverged");
  EXPECT_EQ(job.error().step(), 42);
  EXPECT_EQ(job.error().particle(), 7);
  v1::Result result;
  EXPECT_EQ(core_->GetResult(id, &result).code(), ErrorCode::kFailedPrecondition);
  // a failed run is no cache: the same scene runs again
  v1::SubmitJobRequest r;
  r.mutable_scene()->set_name("boom");
  r.mutable_scene()->set_description("fail");
  std::vector<v1::SubmitJobResponse> out;
  ASSERT_TRUE(core_->Submit({r}, false, {"ann", false}, &out).ok());
  EXPECT_FALSE(out[0].cached());
}

TEST_F(JobManagerTest, CompletedRunsAreCachedUnlessForced) {
  Start();
  const int64_t id = Submit("cached");
  WaitFor(id, v1::JOB_STATE_COMPLETED);
  v1::SubmitJobRequest r;
  r.mutable_scene()->set_name("cached");
  std::vector<v1::SubmitJobResponse> out;
  ASSERT_TRUE(core_->Submit({r}, false, {"bob", false}, &out).ok());
  EXPECT_TRUE(out[0].cached());
  EXPECT_EQ(out[0].job().result_job_id(), id);
  EXPECT_EQ(out[0].job().owner(), "bob") << "the submission is bob's";
  EXPECT_EQ(out[0].job().state(), v1::JOB_STATE_COMPLETED);
  r.set_force(true);
  ASSERT_TRUE(core_->Submit({r}, false, {"bob", false}, &out).ok());
  EXPECT_FALSE(out[0].cached());
  v1::Result result;
  WaitFor(id, v1::JOB_STATE_COMPLETED);
  ASSERT_TRUE(core_->GetResult(id, &result).ok());
  EXPECT_TRUE(fs::exists(dir_ / "data" / result.bed_file()));
}

TEST_F(JobManagerTest, ValidationPathsAndLimits) {
  CoreOptions options;
  options.limits.run.max_particles = 10;
  options.limits.run.max_simulated_time = 5.0;
  options.limits.max_batch_jobs = 2;
  Start(options);
  v1::SubmitJobRequest bad;
  bad.mutable_scene()->set_name("bad");
  bad.mutable_scene()->mutable_numerics()->mutable_end()->set_max_time(60.0);
  bad.mutable_scene()->set_particles_csv("bed.csv");
  for (int k = 0; k < 11; ++k) bad.mutable_scene()->add_particles();
  v1::SubmitJobRequest good;
  good.mutable_scene()->set_name("good");
  std::vector<v1::SubmitJobResponse> out;
  Status s = core_->Submit({bad}, false, {"ann", false}, &out);
  ASSERT_EQ(s.code(), ErrorCode::kInvalidArgument);
  std::vector<std::string> fields;
  for (const auto& f : s.fields()) fields.push_back(f.field);
  EXPECT_EQ(fields, (std::vector<std::string>{"scene.particles_csv", "scene.materials[0].density",
                                              "scene.numerics.end.max_time", "scene.particles"}));
  s = core_->Submit({good, bad}, true, {"ann", false}, &out);
  ASSERT_EQ(s.code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(s.fields().front().field, "jobs[1].scene.particles_csv");
  s = core_->Submit({good, good, good}, true, {"ann", false}, &out);
  EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument);
  s = core_->Submit({v1::SubmitJobRequest()}, false, {"ann", false}, &out);
  ASSERT_EQ(s.code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(s.fields().front().field, "scene");
  // nothing of the refused batches reached the database
  std::map<v1::JobState, int64_t> counts;
  ASSERT_TRUE(store_->CountByState(&counts).ok());
  EXPECT_TRUE(counts.empty());
}

}  // namespace
}  // namespace segfill::server
