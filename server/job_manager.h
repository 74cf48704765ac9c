// The core of segfilld: the queue (priority, then age), the worker pool that
// runs jobs through the engine's runner, cancellation, checkpoints and the
// progress every watcher reads. Knows nothing of gRPC.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "segfill/v1/service.pb.h"
#include "server/auth.h"
#include "server/engine_port.h"
#include "server/executor.h"
#include "server/status.h"
#include "server/store.h"

namespace segfill::server {

// Refusals, configurable (segfilld serve --max-...): per job from its
// resolved scene (engine/admission.h), and per call.
struct Limits {
  AdmissionLimits run;
  int64_t max_message_bytes = 64 << 20;
  int32_t max_batch_jobs = 10'000;
};

// The job whose run answers job: its result_job_id (a submission the cache
// answered, unless its owner cancelled it), else job itself.
int64_t RunJobId(const v1::Job& job);
// JobProgress.phase of a job that is not running: "queued", "finished".
std::string PhaseOf(v1::JobState state);

// A file of a job's run, opened for streaming: a kept file, or the stored
// scene of a job that has none (the scene of a queued job).
struct ArtifactSource {
  v1::Artifact artifact;
  std::filesystem::path file;  // empty: the bytes are in content
  std::string content;
};

struct CoreOptions {
  std::filesystem::path data_dir;       // beds/, checkpoints/, tmp/
  int workers = 1;                      // 0 = queue only: accept and store jobs, run none
  int threads_per_job = 0;              // 0 = the scene's numerics.threads, then all cores
  double checkpoint_interval_s = 30.0;  // wall s
  double progress_interval_s = 0.5;     // wall s
  Limits limits;
  // 1: a throughput calibration at Start (engine/estimate.h CalibrationScene,
  // on a job's threads, in the background, a few CPU seconds) for estimates
  // before any job has run; 0: past jobs only.
  int calibrate = 0;
};

class JobManager {
 public:
  // executor: where jobs run; nullptr = the engine, in the worker threads.
  JobManager(Store* store, EnginePort* engine, CoreOptions options, Executor* executor = nullptr);
  ~JobManager();
  JobManager(const JobManager&) = delete;
  JobManager& operator=(const JobManager&) = delete;

  // Requeues jobs a previous process left running, then starts the workers.
  Status Start();
  // Stops taking jobs, asks running ones for a checkpoint, wakes watchers.
  void BeginShutdown();
  // BeginShutdown, then waits for the workers: checkpointed jobs are queued
  // again for the next start.
  void Shutdown();
  bool stopping() const { return stopping_.load(); }

  // All or none; with batch, field paths start with "jobs[k].".
  Status Submit(const std::vector<v1::SubmitJobRequest>& requests, bool batch, const Caller& caller,
                std::vector<v1::SubmitJobResponse>* out);
  Status GetJob(int64_t id, v1::Job* job);
  Status ListJobs(const v1::ListJobsRequest& request, v1::ListJobsResponse* out);
  // A running job stops within about a second; returns the job afterwards.
  Status Cancel(int64_t id, const Caller& caller, v1::Job* job);
  Status GetResult(int64_t id, v1::Result* result);
  // Labels and note of a job (a submission); its owner or an admin.
  Status UpdateJob(const v1::UpdateJobRequest& request, const Caller& caller, v1::Job* job);
  // The files of a job's run (a submission the cache answered: its job's);
  // before a run completed, its scene alone.
  Status ListArtifacts(int64_t id, v1::ListArtifactsResponse* out);
  // One of them by path (NOT_FOUND for any path ListArtifacts does not give).
  Status OpenArtifact(int64_t id, const std::string& path, ArtifactSource* source);
  Status Info(const Caller& caller, v1::ServerInfo* info);
  // Steps, particle-steps and wall time on this daemon's workers (throughput
  // of past jobs on the same threads, else the start calibration), and the
  // accuracy the scene's preset was measured to give.
  Status Estimate(const v1::Scene& scene, v1::JobEstimate* estimate);
  // The same from an estimate already made (admission's).
  void EstimateFrom(const RunEstimate& run, const v1::Scene& scene, v1::JobEstimate* estimate);

  // Waits until anything changed since *version (or timeout, or shutdown),
  // then returns the job's progress and the new version.
  Status WaitProgress(int64_t id, uint64_t* version, std::chrono::milliseconds timeout,
                      v1::JobProgress* progress);

  // Admission of one request (paths prefixed): empty when it may run, with
  // what its run needs in *needs (zero when the engine cannot tell).
  std::vector<FieldError> CheckRequest(const v1::SubmitJobRequest& request,
                                       const std::string& prefix, ResourceNeeds* needs);

 private:
  struct Live {
    std::atomic<bool> cancel{false};
    std::atomic<bool> checkpoint_request{false};
    v1::JobProgress progress;  // under mu_
  };

  void WorkerLoop();
  void RunJob(const ClaimedJob& claimed, const std::shared_ptr<Live>& live);
  Status StoreCompleted(int64_t id, const Execution& done);
  std::filesystem::path CheckpointPath(int64_t id) const;
  // Where a job's run writes its files until they are kept (jobs/job-N/out).
  std::filesystem::path RunDir(int64_t id) const;
  void Bump();             // under mu_: version_ + 1 and wake every waiter
  int JobThreads() const;  // threads a worker gives one job
  void Calibrate();

  double calibrated_pss_ = 0.0;             // under mu_: particle-steps/s of the start calibration
  double calibrated_mean_particles_ = 0.0;  // under mu_: its particles per step, on average
  std::thread calibration_;

  Store* store_;
  EnginePort* engine_;
  Executor* executor_;
  CoreOptions options_;
  std::string engine_version_;

  std::mutex mu_;
  std::condition_variable changed_;  // version_ moved
  std::condition_variable work_;     // submitted_ moved or stopping
  uint64_t version_ = 1;
  uint64_t submitted_ = 0;
  std::map<int64_t, std::shared_ptr<Live>> live_;
  std::atomic<bool> stopping_{false};
  std::vector<std::thread> workers_;
};

}  // namespace segfill::server
