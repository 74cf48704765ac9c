#include "server/slurm_executor.h"

#include <google/protobuf/util/json_util.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include "server/log.h"
#include "server/runner_files.h"
#include "server/sha256.h"

namespace segfill::server {
namespace {

namespace fs = std::filesystem;
using SystemClock = std::chrono::system_clock;

constexpr int kMissesToVanish = 2;  // squeue answers without the job before it counts as gone
constexpr auto kResultGrace = std::chrono::seconds(5);  // a shared FS may show files late
constexpr auto kPollSlice = std::chrono::milliseconds(100);
constexpr int kSubmitTries = 30;  // 5 poll intervals apart, while sbatch cannot reach Slurm

bool Interrupted(const RunControl& control) {
  return (control.cancel && control.cancel->load()) ||
         (control.checkpoint_request && control.checkpoint_request->load());
}

// Sleeps for `wait` unless cancelled or stopped first (then false).
bool SleepUnlessInterrupted(std::chrono::system_clock::duration wait, const RunControl& control) {
  for (auto until = std::chrono::system_clock::now() + wait;
       std::chrono::system_clock::now() < until;) {
    if (Interrupted(control)) return false;
    std::this_thread::sleep_for(kPollSlice);
  }
  return !Interrupted(control);
}

Status WriteAtomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out.flush()) return Internal("cannot write " + tmp.string());
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) return Internal("cannot rename " + tmp.string() + ": " + ec.message());
  return OkStatus();
}

// '...' for sh, with embedded quotes escaped
std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string Percent(double fraction) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f %%", 100.0 * fraction);
  return buf;
}

}  // namespace

// The Slurm job of one job as this worker follows it.
struct SlurmExecutor::Followed {
  SlurmRecord record;
  int submissions = 0;  // Slurm jobs this job has had, the followed one included
  SystemClock::time_point submitted_at;
  int misses = 0;
  SystemClock::time_point last_miss{};
  std::optional<RunnerStatus> status;
  std::string end_state;  // set when the Slurm job ended
};

SlurmExecutor::SlurmExecutor(Store* store, SlurmClient* slurm, SlurmOptions options,
                             double checkpoint_interval_s)
    : store_(store),
      slurm_(slurm),
      options_(std::move(options)),
      checkpoint_interval_s_(checkpoint_interval_s) {}

fs::path SlurmExecutor::JobDir(int64_t job_id) const {
  return options_.shared_dir / "jobs" / ("job-" + std::to_string(job_id));
}

std::vector<FieldError> SlurmExecutor::CheckRequest(const v1::SubmitJobRequest& request,
                                                    const std::string& prefix) {
  const std::map<std::string, std::string> labels(request.labels().begin(), request.labels().end());
  return CheckSlurmLabels(labels, prefix);
}

std::optional<RunnerStatus> SlurmExecutor::ReadStatus(int64_t job_id) const {
  return ReadRunnerStatus(JobDir(job_id) / "status.json");
}

std::string SlurmExecutor::LogTail(int64_t job_id, int64_t slurm_job_id) const {
  return server::LogTail(JobDir(job_id) / ("slurm-" + std::to_string(slurm_job_id) + ".log"));
}

Status SlurmExecutor::Submit(const ClaimedJob& job, const RunControl& control,
                             SlurmRecord* record) {
  const int64_t id = job.job.id();
  const fs::path dir = JobDir(id);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Internal("cannot create " + dir.string() + ": " + ec.message());
  google::protobuf::util::JsonPrintOptions json;
  json.preserve_proto_field_names = true;
  std::string scene;
  (void)google::protobuf::util::MessageToJsonString(job.scene, &scene, json);
  if (Status s = WriteAtomically(dir / "scene.json", scene); !s.ok()) return s;
  char interval[32];
  std::snprintf(interval, sizeof interval, "%g", options_.poll_interval_s);
  char checkpoint[32];
  std::snprintf(checkpoint, sizeof checkpoint, "%g", checkpoint_interval_s_);
  // exec: the batch shell becomes the runner, so --signal=B:TERM reaches it
  const std::string script =
      "#!/bin/sh\n# segfill job " + std::to_string(id) +
      ", written by segfilld (deploy/slurm/README.md). Resumes from checkpoint.ckpt.\n"
      "exec " +
      ShellQuote(options_.runner) +
      " run scene.json --out out --checkpoint checkpoint.ckpt --checkpoint-interval " + checkpoint +
      " --status status.json --status-interval " + interval +
      " --threads \"${SLURM_CPUS_PER_TASK:-1}\"\n";
  if (Status s = WriteAtomically(dir / "job.sh", script); !s.ok()) return s;
  fs::permissions(dir / "job.sh", fs::perms::owner_all | fs::perms::group_read, ec);

  const std::map<std::string, std::string> labels(job.job.labels().begin(), job.job.labels().end());
  SlurmSubmit q;
  q.job_name = "segfill-" + std::to_string(id);
  q.work_dir = dir;
  q.script = dir / "job.sh";
  q.log = dir / "slurm-%j.log";
  q.resources = ResourcesFor(options_.resources, labels);
  q.signal_seconds = options_.signal_seconds;
  int64_t slurm_id = 0;
  for (int attempt = 1;; ++attempt) {
    Status s = slurm_->Submit(q, &slurm_id);
    if (s.ok()) break;
    if (s.code() != ErrorCode::kUnavailable || attempt == kSubmitTries) return s;
    LogWarning(id, s.message() + " (trying again)");
    const auto retry = std::chrono::duration_cast<SystemClock::duration>(
        std::chrono::duration<double>(5 * options_.poll_interval_s));
    if (!SleepUnlessInterrupted(retry, control)) return {ErrorCode::kUnavailable, "interrupted"};
  }
  *record = SlurmRecord();
  record->job_id = id;
  record->slurm_job_id = slurm_id;
  record->state = "PENDING";
  record->partition = q.resources.partition;
  record->account = q.resources.account;
  record->time_limit = q.resources.time_limit;
  record->cpus_per_task = q.resources.cpus_per_task;
  record->mem = q.resources.mem;
  return store_->AddSlurmJob(record);
}

Execution SlurmExecutor::Collect(const ClaimedJob& job, const RunnerStatus& status) {
  return CollectRunnerOutput(job, status, JobDir(job.job.id()) / "out", "slurm");
}

std::optional<Execution> SlurmExecutor::AfterEnd(const ClaimedJob& job, const RunControl& control,
                                                 Followed* f) {
  const int64_t id = job.job.id();
  SlurmRecord& r = f->record;
  // the job's last word may reach a shared filesystem after Slurm's
  for (auto until = SystemClock::now() + kResultGrace; SystemClock::now() < until;) {
    f->status = ReadStatus(id);
    if (f->status && (f->status->state() == RunnerStatus::COMPLETED ||
                      f->status->state() == RunnerStatus::FAILED)) {
      return std::nullopt;  // the main loop takes it
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  // a job Slurm requeues shows an end state (FAILED) for a moment, then PENDING
  SlurmJobInfo info;
  bool found = false;
  SystemClock::time_point as_of;
  if (f->end_state != "VANISHED" && slurm_->Query(r.slurm_job_id, &info, &found, &as_of).ok() &&
      found && !IsSlurmEndState(info.state)) {
    LogInfo(id, "Slurm job " + std::to_string(r.slurm_job_id) + " is back (" + info.state +
                    "), following it on");
    r.state = info.state;
    store_->UpdateSlurmState(r.id, info.state, info.node);
    f->end_state.clear();
    return std::nullopt;
  }
  std::string reason = "Slurm job " + std::to_string(r.slurm_job_id) + " ended " + f->end_state;
  if (f->end_state == "VANISHED") {
    reason = "Slurm job " + std::to_string(r.slurm_job_id) + " vanished from Slurm (last seen " +
             r.state + ")";
  }
  if (!r.node.empty()) reason += " on " + r.node;
  if (!f->status) {
    reason +=
        "; the job wrote no status (it never started segfilld run); " + LogTail(id, r.slurm_job_id);
  } else if (f->status->state() == RunnerStatus::STOPPED) {
    reason += "; it stopped after a checkpoint at " + Percent(f->status->progress().fraction());
  } else {
    reason += "; it was killed at " + Percent(f->status->progress().fraction()) +
              " (resumes from its last periodic checkpoint)";
  }
  if (f->end_state == "CANCELLED") {
    store_->EndSlurmJob(r.id, f->end_state, "failed", reason);
    return FailedExecution("slurm", reason + "; cancelled in Slurm, not through segfill");
  }
  if (f->submissions > options_.max_resubmits) {
    reason += "; gave up after " + std::to_string(f->submissions) + " Slurm jobs";
    store_->EndSlurmJob(r.id, f->end_state, "failed", reason);
    return FailedExecution("slurm", reason);
  }
  store_->EndSlurmJob(r.id, f->end_state, "resubmitted", reason);
  LogWarning(id, reason + "; submitting it again");
  // never two runs in one job dir: the old id must not come back (a no-op when it is gone)
  (void)slurm_->Cancel(r.slurm_job_id);
  if (Status s = Submit(job, control, &r); !s.ok()) {
    return Interrupted(control) ? CancelledExecution()
                                : FailedExecution("slurm", reason + "; then " + s.message());
  }
  ++f->submissions;
  f->submitted_at = SystemClock::now();
  f->misses = 0;
  f->end_state.clear();
  return std::nullopt;
}

Execution SlurmExecutor::Run(const ClaimedJob& job, const RunControl& control) {
  const int64_t id = job.job.id();
  const std::map<std::string, std::string> labels(job.job.labels().begin(), job.job.labels().end());
  if (auto issues = CheckSlurmLabels(labels, ""); !issues.empty()) {
    return FailedExecution("invalid_scene", issues[0].field + ": " + issues[0].reason);
  }
  std::vector<SlurmRecord> records;
  if (Status s = store_->SlurmJobsOf(id, &records); !s.ok())
    return FailedExecution("io", s.message());
  Followed f;
  f.submissions = static_cast<int>(records.size());
  f.submitted_at = SystemClock::now();
  if (!records.empty() && records.back().active) {
    f.record = records.back();  // a restarted daemon: the job is still Slurm's
    LogInfo(id, "following Slurm job " + std::to_string(f.record.slurm_job_id) + " again (" +
                    f.record.state + ")");
  } else {
    std::error_code ec;
    if (records.empty()) fs::remove_all(JobDir(id), ec);  // nothing of another run survives
    if (Status s = Submit(job, control, &f.record); !s.ok()) {
      return Interrupted(control) ? CancelledExecution() : FailedExecution("slurm", s.message());
    }
    ++f.submissions;
  }
  const auto poll = std::chrono::duration_cast<SystemClock::duration>(
      std::chrono::duration<double>(options_.poll_interval_s));
  int64_t progress_at = -1;
  SystemClock::time_point last_error_log{};
  while (true) {
    f.status = ReadStatus(id);
    if (f.status && f.status->state() == RunnerStatus::COMPLETED) {
      Execution e = Collect(job, *f.status);
      store_->EndSlurmJob(
          f.record.id, f.record.state,
          e.run.status == RunStatus::kCompleted ? "completed" : "failed",
          e.run.status == RunStatus::kCompleted ? "result checked" : e.run.error.message());
      return e;
    }
    if (f.status && f.status->state() == RunnerStatus::FAILED) {
      Execution e;
      e.run.status = RunStatus::kFailed;
      e.run.error = f.status->error();
      store_->EndSlurmJob(f.record.id, f.record.state, "failed", f.status->error().message());
      return e;
    }
    if (f.status && f.status->state() == RunnerStatus::RUNNING &&
        f.status->updated_at_ms() != progress_at && control.on_progress) {
      progress_at = f.status->updated_at_ms();
      control.on_progress(ProgressFromStatus(f.status->progress()));
    }
    if (!f.end_state.empty()) {
      if (auto done = AfterEnd(job, control, &f)) return *done;
      continue;
    }
    SlurmJobInfo info;
    bool found = false;
    SystemClock::time_point as_of;
    if (Status s = slurm_->Query(f.record.slurm_job_id, &info, &found, &as_of); !s.ok()) {
      if (SystemClock::now() - last_error_log > std::chrono::minutes(1)) {
        LogWarning(id, s.message() + " (still waiting)");
        last_error_log = SystemClock::now();
      }
    } else if (found) {
      f.misses = 0;
      if (info.state != f.record.state || (!info.node.empty() && info.node != f.record.node)) {
        f.record.state = info.state;
        if (!info.node.empty()) f.record.node = info.node;
        store_->UpdateSlurmState(f.record.id, info.state, info.node);
      }
      if (IsSlurmEndState(info.state)) f.end_state = info.state;
    } else if (as_of > f.submitted_at && as_of != f.last_miss) {
      f.last_miss = as_of;
      if (++f.misses >= kMissesToVanish) f.end_state = "VANISHED";
    }
    if (!f.end_state.empty()) continue;
    if (SleepUnlessInterrupted(poll, control)) continue;
    if (control.cancel && control.cancel->load()) {
      if (Status s = slurm_->Cancel(f.record.slurm_job_id); !s.ok()) LogWarning(s.message());
      store_->EndSlurmJob(f.record.id, "CANCELLED", "cancelled", "cancelled through segfill");
    }
    return CancelledExecution();  // or shutdown: the Slurm job runs on; the next start follows it
  }
}

void SlurmExecutor::Cleanup(int64_t job_id) {
  // status.json, job.sh and the logs stay for the record; the bed is in beds/
  std::error_code ec;
  fs::remove(JobDir(job_id) / "checkpoint.ckpt", ec);
  fs::remove_all(JobDir(job_id) / "out", ec);
}

}  // namespace segfill::server
