#include "server/job_manager.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "server/artifacts.h"
#include "server/job_figures.h"
#include "server/log.h"
#include "server/sha256.h"

namespace segfill::server {
namespace {

namespace fs = std::filesystem;

constexpr int kMaxPageSize = 1000;
constexpr int kDefaultPageSize = 100;
constexpr auto kCancelWait = std::chrono::seconds(10);

// An upper estimate of the particles a scene creates: explicit ones plus
// the chute's count (or, when 0, its volume filled with median spheres).
double EstimateParticles(const v1::Scene& scene) {
  double n = scene.particles_size();
  if (!scene.has_chute()) return n;
  const v1::Chute& c = scene.chute();
  if (c.particle_count() > 0) return n + static_cast<double>(c.particle_count());
  const double d = c.size_distribution().geometric_mean();
  const double depth = c.depth() > 0 ? c.depth() : scene.container().depth();
  if (d <= 0) return n;
  return n + c.width() * depth * c.height() * c.packing_fraction() /
                 (std::numbers::pi / 6.0 * d * d * d);
}

std::string HostName() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "";
  return name;
}

}  // namespace

int64_t RunJobId(const v1::Job& job) {
  return job.result_job_id() && job.state() != v1::JOB_STATE_CANCELLED ? job.result_job_id()
                                                                       : job.id();
}

std::string PhaseOf(v1::JobState state) {
  switch (state) {
    case v1::JOB_STATE_QUEUED:
      return "queued";
    case v1::JOB_STATE_RUNNING:
      return "running";
    default:
      return IsFinal(state) ? "finished" : "";
  }
}

JobManager::JobManager(Store* store, EnginePort* engine, CoreOptions options, Executor* executor)
    : store_(store),
      engine_(engine),
      executor_(executor),
      options_(std::move(options)),
      engine_version_(engine->Version()) {}

JobManager::~JobManager() { Shutdown(); }

Status JobManager::Start() {
  std::error_code ec;
  for (const char* sub : {"beds", "checkpoints", "tmp"}) {
    fs::create_directories(options_.data_dir / sub, ec);
    if (ec) return Internal("cannot create " + (options_.data_dir / sub).string());
  }
  if (executor_) executor_->Recover();
  int64_t requeued = 0;
  if (Status s = store_->RequeueRunning(&requeued); !s.ok()) return s;
  if (requeued > 0) LogInfo(std::to_string(requeued) + " interrupted job(s) back in the queue");
  if (options_.calibrate) calibration_ = std::thread([this] { Calibrate(); });
  for (int k = 0; k < options_.workers; ++k) {
    workers_.emplace_back([this] { WorkerLoop(); });
  }
  return OkStatus();
}

int JobManager::JobThreads() const {
  // workers x threads stays within the cores: oversubscribed OpenMP teams crawl
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return options_.threads_per_job > 0 ? options_.threads_per_job
                                      : std::max(1, cores / std::max(1, options_.workers));
}

void JobManager::BeginShutdown() {
  std::lock_guard lock(mu_);
  stopping_ = true;
  for (auto& [id, live] : live_) live->checkpoint_request = true;
  Bump();
  work_.notify_all();
}

void JobManager::Shutdown() {
  BeginShutdown();
  for (auto& t : workers_) {
    if (t.joinable()) t.join();
  }
  workers_.clear();
  if (calibration_.joinable()) calibration_.join();
}

void JobManager::Bump() {
  ++version_;
  changed_.notify_all();
}

fs::path JobManager::RunDir(int64_t id) const {
  return options_.data_dir / "jobs" / ("job-" + std::to_string(id)) / "out";
}

fs::path JobManager::CheckpointPath(int64_t id) const {
  return options_.data_dir / "checkpoints" / ("job-" + std::to_string(id) + ".ckpt");
}

std::vector<FieldError> JobManager::CheckRequest(const v1::SubmitJobRequest& request,
                                                 const std::string& prefix, ResourceNeeds* needs) {
  *needs = ResourceNeeds();
  std::vector<FieldError> issues;
  auto add = [&](const std::string& field, const std::string& reason) {
    issues.push_back({prefix + field, reason});
  };
  if (!request.has_scene()) {
    add("scene", "required");
    return issues;
  }
  const v1::Scene& scene = request.scene();
  if (!scene.particles_csv().empty()) {
    add("scene.particles_csv",
        "files are not read by the service; send the particles inline (segfill submit does)");
  }
  // the limits a scene shows before any compiling; past them the engine only
  // validates (compiling a huge chute would itself exhaust the daemon)
  const AdmissionLimits& lim = options_.limits.run;
  std::vector<FieldError> over;
  if (scene.numerics().end().max_time() > lim.max_simulated_time) {
    over.push_back({"scene.numerics.end.max_time",
                    std::to_string(scene.numerics().end().max_time()) +
                        " s exceeds the server's limit of " +
                        std::to_string(lim.max_simulated_time) + " s of simulated time per job"});
  }
  if (const double n = EstimateParticles(scene); !(n <= static_cast<double>(lim.max_particles))) {
    over.push_back({"scene.particles", "about " +
                                           std::to_string(static_cast<int64_t>(std::min(n, 1e18))) +
                                           " particles exceed the server's limit of " +
                                           std::to_string(lim.max_particles)});
  }
  std::vector<FieldError> engine_issues;
  try {
    engine_issues = over.empty() ? engine_->Admit(scene, lim, needs) : engine_->Validate(scene);
  } catch (const std::exception& e) {
    // a refusal, not an RPC error: nothing is written, the daemon serves on
    engine_issues = {{"", std::string("admission failed: ") + e.what()}};
  }
  for (const FieldError& e : engine_issues)
    add(e.field.empty() ? "scene" : "scene." + e.field, e.reason);
  for (const FieldError& e : over) add(e.field, e.reason);
  if (!issues.empty()) *needs = ResourceNeeds();
  for (const auto& [key, value] : request.labels()) {
    if (key.empty()) add("labels", "a label key must not be empty");
  }
  if (request.name().size() > 256) add("name", "longer than 256 characters");
  if (executor_) {
    for (FieldError& e : executor_->CheckRequest(request, prefix)) issues.push_back(std::move(e));
  }
  return issues;
}

Status JobManager::Submit(const std::vector<v1::SubmitJobRequest>& requests, bool batch,
                          const Caller& caller, std::vector<v1::SubmitJobResponse>* out) {
  if (stopping_) return {ErrorCode::kUnavailable, "segfilld is shutting down"};
  if (requests.empty()) return InvalidArgument("jobs: no jobs given", {{"jobs", "empty"}});
  if (static_cast<int64_t>(requests.size()) > options_.limits.max_batch_jobs) {
    return InvalidArgument("too many jobs in one call",
                           {{"jobs", std::to_string(requests.size()) + " exceed the limit of " +
                                         std::to_string(options_.limits.max_batch_jobs)}});
  }
  std::vector<FieldError> issues;
  std::vector<ResourceNeeds> needs(requests.size());
  for (size_t k = 0; k < requests.size(); ++k) {
    auto more =
        CheckRequest(requests[k], batch ? "jobs[" + std::to_string(k) + "]." : "", &needs[k]);
    issues.insert(issues.end(), more.begin(), more.end());
  }
  if (!issues.empty()) {
    return InvalidArgument(batch ? "invalid jobs" : "invalid scene", std::move(issues));
  }
  std::vector<NewJob> jobs;
  for (const auto& r : requests) {
    NewJob& j = jobs.emplace_back();
    j.scene = r.scene();
    j.canonical_scene_json = engine_->CanonicalJson(r.scene());
    j.scene_sha256 = Sha256Hex(j.canonical_scene_json);
    j.engine_version = engine_version_;
    j.cache_key = Sha256Hex(j.canonical_scene_json + "\n" + engine_version_);
    j.name = !r.name().empty() ? r.name() : !r.scene().name().empty() ? r.scene().name() : "job";
    j.owner = caller.user;
    j.labels.insert(r.labels().begin(), r.labels().end());
    j.priority = r.priority();
    j.client_request_id = r.client_request_id();
    j.force = r.force();
    j.client = r.client();
    j.particles_sha256 = r.particles_sha256();
  }
  std::vector<SubmitOutcome> outcomes;
  if (Status s = store_->Submit(jobs, &outcomes); !s.ok()) return s;
  {
    std::lock_guard lock(mu_);
    ++submitted_;
    Bump();
  }
  work_.notify_all();
  out->clear();
  for (size_t k = 0; k < outcomes.size(); ++k) {
    SubmitOutcome& o = outcomes[k];
    v1::SubmitJobResponse& r = out->emplace_back();
    if (!o.cached && !o.duplicate_request && needs[k].estimate.steps > 0) {
      // what the new job should cost (admission's estimate: the chute not
      // packed), kept to compare with what it takes
      v1::JobEstimate estimate;
      EstimateFrom(needs[k].estimate, requests[k].scene(), &estimate);
      if (Status s = store_->PutEstimate(o.job.id(), estimate); !s.ok())
        LogWarning("estimate: " + s.message());
      *r.mutable_estimate() = std::move(estimate);
    }
    *r.mutable_job() = std::move(o.job);
    r.set_cached(o.cached);
    r.set_duplicate_request(o.duplicate_request);
  }
  return OkStatus();
}

Status JobManager::GetJob(int64_t id, v1::Job* job) {
  if (Status s = store_->GetJob(id, job); !s.ok()) return s;
  // a submission the cache answered shows its job's live progress
  const int64_t run_id = RunJobId(*job);
  std::lock_guard lock(mu_);
  if (auto it = live_.find(run_id); it != live_.end()) {
    *job->mutable_progress() = it->second->progress;
    job->mutable_progress()->set_job_id(id);
    job->mutable_progress()->set_state(job->state());
  }
  return OkStatus();
}

Status JobManager::ListJobs(const v1::ListJobsRequest& request, v1::ListJobsResponse* out) {
  ListFilter f;
  for (int s : request.states()) f.states.push_back(static_cast<v1::JobState>(s));
  f.labels.insert(request.labels().begin(), request.labels().end());
  f.name = request.name();
  f.owner = request.owner();
  if (request.page_size() < 0) {
    return InvalidArgument("bad page size", {{"page_size", "must be >= 0"}});
  }
  f.page_size =
      request.page_size() == 0 ? kDefaultPageSize : std::min(request.page_size(), kMaxPageSize);
  if (!request.page_token().empty()) {
    char* end = nullptr;
    f.before_id = std::strtoll(request.page_token().c_str(), &end, 10);
    if (*end != '\0' || f.before_id <= 0) {
      return InvalidArgument("bad page token", {{"page_token", "not from ListJobs"}});
    }
  }
  std::vector<v1::Job> jobs;
  int64_t next = 0;
  if (Status s = store_->ListJobs(f, &jobs, &next); !s.ok()) return s;
  out->Clear();
  std::lock_guard lock(mu_);
  for (auto& j : jobs) {
    if (auto it = live_.find(j.id()); it != live_.end()) {
      *j.mutable_progress() = it->second->progress;
      j.mutable_progress()->set_state(j.state());
    }
    *out->add_jobs() = std::move(j);
  }
  if (next > 0) out->set_next_page_token(std::to_string(next));
  return OkStatus();
}

Status JobManager::Cancel(int64_t id, const Caller& caller, v1::Job* job) {
  if (Status s = store_->GetJob(id, job); !s.ok()) return s;
  if (!MayModify(caller, job->owner())) {
    return {ErrorCode::kPermissionDenied, "job " + std::to_string(id) + " belongs to " +
                                              job->owner() +
                                              "; only they or an admin may cancel it"};
  }
  auto finished = [&] {
    return FailedPrecondition("job " + std::to_string(id) + " already " + StateName(job->state()) +
                              "; only queued or running jobs cancel");
  };
  if (IsFinal(job->state())) return finished();
  {
    std::unique_lock lock(mu_);
    bool cancelled = false;
    if (Status s = store_->CancelIfQueued(id, &cancelled); !s.ok()) return s;
    if (cancelled) {
      Bump();
    } else if (auto it = live_.find(id); it != live_.end()) {
      it->second->cancel = true;
      // the runner polls at least every 0.5 s; the worker then records it
      changed_.wait_for(lock, kCancelWait, [&] { return live_.count(id) == 0; });
    }
  }
  if (Status s = GetJob(id, job); !s.ok()) return s;
  if (job->state() == v1::JOB_STATE_COMPLETED || job->state() == v1::JOB_STATE_FAILED) {
    return finished();
  }
  return OkStatus();
}

Status JobManager::GetResult(int64_t id, v1::Result* result) {
  if (Status s = store_->GetResult(id, result); !s.ok()) return s;
  bool found = false;
  v1::JobEstimate estimate;
  if (Status s = store_->GetEstimate(result->run_job_id(), &estimate, &found); !s.ok()) return s;
  if (found) *result->mutable_estimate() = std::move(estimate);
  return OkStatus();
}

Status JobManager::Info(const Caller& caller, v1::ServerInfo* info) {
  std::map<v1::JobState, int64_t> counts;
  if (Status s = store_->CountByState(&counts); !s.ok()) return s;
  info->Clear();
  info->set_version(SEGFILL_VERSION);
  info->set_engine_version(engine_version_);
  info->set_workers(options_.workers);
  info->set_threads_per_job(options_.threads_per_job);
  info->set_queued(counts[v1::JOB_STATE_QUEUED]);
  info->set_running(counts[v1::JOB_STATE_RUNNING]);
  info->set_completed(counts[v1::JOB_STATE_COMPLETED]);
  info->set_failed(counts[v1::JOB_STATE_FAILED]);
  info->set_cancelled(counts[v1::JOB_STATE_CANCELLED]);
  auto* lim = info->mutable_limits();
  lim->set_max_particles(options_.limits.run.max_particles);
  lim->set_max_simulated_time(options_.limits.run.max_simulated_time);
  lim->set_max_steps(options_.limits.run.max_steps);
  lim->set_max_particle_steps(options_.limits.run.max_particle_steps);
  lim->set_max_memory_bytes(options_.limits.run.max_memory_bytes);
  lim->set_max_output_files(options_.limits.run.max_output_files);
  lim->set_max_output_bytes(options_.limits.run.max_output_bytes);
  lim->set_max_message_bytes(options_.limits.max_message_bytes);
  lim->set_max_batch_jobs(options_.limits.max_batch_jobs);
  info->set_user(caller.user);
  info->set_role(caller.admin ? "admin" : "user");
  return OkStatus();
}

Status JobManager::WaitProgress(int64_t id, uint64_t* version, std::chrono::milliseconds timeout,
                                v1::JobProgress* progress) {
  {
    std::unique_lock lock(mu_);
    changed_.wait_for(lock, timeout, [&] { return version_ != *version || stopping_; });
    *version = version_;
    if (auto it = live_.find(id); it != live_.end()) {
      *progress = it->second->progress;
      progress->set_job_id(id);
      progress->set_state(v1::JOB_STATE_RUNNING);
      return OkStatus();
    }
  }
  v1::Job job;
  if (Status s = GetJob(id, &job); !s.ok()) return s;
  *progress = job.progress();
  if (progress->phase().empty()) progress->set_phase(PhaseOf(job.state()));
  return OkStatus();
}

void JobManager::WorkerLoop() {
  while (true) {
    std::optional<ClaimedJob> claimed;
    std::shared_ptr<Live> live;
    uint64_t seen = 0;
    {
      // claim and register under mu_, so Cancel sees the job either queued or live
      std::lock_guard lock(mu_);
      if (stopping_) return;
      seen = submitted_;
      if (Status s = store_->ClaimNext(&claimed); !s.ok()) LogError("claim: " + s.message());
      if (claimed) {
        live = std::make_shared<Live>();
        live->progress = claimed->job.progress();
        live->progress.set_state(v1::JOB_STATE_RUNNING);
        live_[claimed->job.id()] = live;
        Bump();
      }
    }
    if (!claimed) {
      std::unique_lock lock(mu_);
      work_.wait_for(lock, std::chrono::seconds(1),
                     [&] { return stopping_ || submitted_ != seen; });
      continue;
    }
    RunJob(*claimed, live);
  }
}

void JobManager::RunJob(const ClaimedJob& claimed, const std::shared_ptr<Live>& live) {
  const int64_t id = claimed.job.id();
  RunControl control;
  control.threads = JobThreads();
  control.progress_interval_s = options_.progress_interval_s;
  control.cancel = &live->cancel;
  control.checkpoint_path = CheckpointPath(id);
  control.checkpoint_interval_s = options_.checkpoint_interval_s;
  control.checkpoint_request = &live->checkpoint_request;
  control.stop_after_checkpoint_request = true;  // only shutdown requests one
  control.on_progress = [&](const Progress& p) {
    std::lock_guard lock(mu_);
    v1::JobProgress& out = live->progress;
    out.set_job_id(id);
    out.set_state(v1::JOB_STATE_RUNNING);
    out.set_fraction(p.fraction);
    out.set_simulated_time(p.simulated_time);
    out.set_step(p.step);
    out.set_particles_released(p.particles_released);
    out.set_particles_total(p.particles_total);
    out.set_steps_per_second(p.steps_per_second);
    out.set_eta_seconds(p.eta_seconds);
    out.set_phase(p.phase);
    Bump();
  };
  if (!executor_) {
    // the engine in this thread writes its snapshots where a child process would
    control.snapshot_dir = RunDir(id) / "snapshots";
    control.trace_path = RunDir(id) / "traces.csv";
    std::error_code ec;
    if (!fs::exists(control.checkpoint_path, ec)) fs::remove_all(RunDir(id), ec);
  }
  if (stopping_) live->checkpoint_request = true;

  Execution done;
  RunOutcome& outcome = done.run;
  try {
    if (executor_) {
      done = executor_->Run(claimed, control);
    } else {
      outcome = engine_->Run(claimed.scene, control);
    }
  } catch (const std::exception& e) {
    outcome = RunOutcome();
    outcome.status = RunStatus::kFailed;
    outcome.error.set_code("internal");
    outcome.error.set_message(e.what());
    outcome.error.set_particle(-1);
  }
  if (!outcome.discarded_checkpoint.empty()) LogWarning(id, outcome.discarded_checkpoint);
  // what the run did that costs accuracy (an explicit step past a limit)
  for (const std::string& warning : outcome.summary.warnings()) LogWarning(id, warning);
  double fraction = 0;
  {
    std::lock_guard lock(mu_);
    fraction = live->progress.fraction();
  }
  Status s;
  bool final = true;
  switch (outcome.status) {
    case RunStatus::kCompleted:
      s = StoreCompleted(id, done);
      if (!s.ok()) {
        v1::RunError error;
        error.set_code("io");
        error.set_message(s.message());
        error.set_particle(-1);
        s = store_->FinishFailed(id, error, fraction);
      }
      break;
    case RunStatus::kCancelled:
      if (live->cancel) {
        s = store_->FinishCancelled(id, fraction);
      } else {
        final = false;  // stopped for shutdown: resumes from its checkpoint
        s = store_->Requeue(id, fraction);
      }
      break;
    case RunStatus::kFailed:
      if (done.retry) {
        final = false;
        LogWarning(id,
                   outcome.error.message() + "; back in the queue, resumes from its checkpoint");
        s = store_->Requeue(id, fraction);
      } else {
        s = store_->FinishFailed(id, outcome.error, fraction);
      }
      break;
  }
  if (!s.ok()) LogError(id, s.message());
  if (final && s.ok()) {
    std::error_code ec;
    fs::remove(CheckpointPath(id), ec);
    if (executor_) executor_->Cleanup(id);
  }
  std::lock_guard lock(mu_);
  live_.erase(id);
  Bump();
}

Status JobManager::StoreCompleted(int64_t id, const Execution& done) {
  const RunOutcome& outcome = done.run;
  const fs::path tmp = options_.data_dir / "tmp" / ("job-" + std::to_string(id));
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp, ec);
  if (ec) return Internal("cannot create " + tmp.string() + ": " + ec.message());
  CompletedRun run;
  run.bed_particles = static_cast<int64_t>(outcome.bed.size());
  fs::path files = done.output_dir;  // written by a runner process (a child, a Slurm job)
  if (files.empty()) {
    files = RunDir(id);
    fs::create_directories(files, ec);
    try {
      engine_->WriteOutputs(files, outcome);
    } catch (const std::exception& e) {
      return Internal(std::string("writing the run's files: ") + e.what());
    }
  } else {
    run.bed_particles = done.bed_particles;
  }
  // the paper's figures of this job, beside what the run wrote
  {
    v1::Job job;
    const std::string label =
        store_->GetJob(id, &job).ok() ? job.name() : "job " + std::to_string(id);
    if (Status s = WriteJobFigures(files / "figures", label, outcome.segregation); !s.ok())
      LogWarning(id, "figures: " + s.message());
  }
  // every file the run wrote is kept (the scene's VTK and snapshots among them)
  const fs::path kept = ArtifactDir(options_.data_dir, id);
  fs::create_directories(kept.parent_path(), ec);
  if (Status s = KeepRunFiles(files, kept, &run.artifacts); !s.ok()) return s;
  const auto hash = Sha256FileHex(kept / "bed.csv");
  if (!hash) return Internal("no bed.csv in " + files.string());
  run.summary = outcome.summary;
  run.segregation = outcome.segregation;
  run.bed_sha256 = *hash;
  run.bed_file = "beds/" + *hash + ".csv";
  run.run_host = done.run_host.empty() ? HostName() : done.run_host;
  const fs::path dest = options_.data_dir / run.bed_file;
  if (!fs::exists(dest)) {
    // the content-addressed bed shares the kept file's bytes
    fs::create_hard_link(kept / "bed.csv", dest, ec);
    if (ec) {
      ec.clear();
      fs::copy_file(kept / "bed.csv", dest, ec);
    }
    if (ec) return Internal("cannot keep the bed as " + dest.string() + ": " + ec.message());
  }
  fs::remove_all(tmp, ec);
  if (!done.output_dir.empty() || !executor_) fs::remove_all(files, ec);
  return store_->FinishCompleted(id, run);
}

}  // namespace segfill::server
