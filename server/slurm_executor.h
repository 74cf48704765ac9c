// The slurm executor: each job runs as a Slurm job (`segfilld run` on a node)
// against a shared data directory, and the daemon stays the queue, the
// progress source and the database.
//
// Per job, SHARED/jobs/job-ID/ holds what the daemon writes (scene.json,
// job.sh) and what the job writes (status.json: RunnerStatus, replaced
// atomically; checkpoint.ckpt; out/bed.csv, scene.json, summary.json;
// slurm-SLURMID.log). The daemon polls status.json and squeue every
// poll interval. A job is completed only when status.json says so and out/
// checks out (bed SHA-256, scene, engine version), never on Slurm's word.
// A Slurm job that ended without a result (time limit, preemption, node
// failure, a signal, vanished from Slurm) is submitted again and resumes from
// its checkpoint, at most max_resubmits times; then the job fails with why.
#pragma once

#include <filesystem>
#include <optional>

#include "server/executor.h"
#include "server/runner_status.pb.h"
#include "server/slurm.h"

namespace segfill::server {

class SlurmExecutor : public Executor {
 public:
  // checkpoint_interval_s: wall s between the runner's checkpoints (serve's
  // --checkpoint-interval).
  SlurmExecutor(Store* store, SlurmClient* slurm, SlurmOptions options,
                double checkpoint_interval_s);

  std::string Name() const override { return "slurm"; }
  std::vector<FieldError> CheckRequest(const v1::SubmitJobRequest& request,
                                       const std::string& prefix) override;
  Execution Run(const ClaimedJob& job, const RunControl& control) override;
  void Cleanup(int64_t job_id) override;

  std::filesystem::path JobDir(int64_t job_id) const;

 private:
  struct Followed;  // the Slurm job being followed and what was seen of it

  // sbatch, waiting out a Slurm that does not answer (until cancel or stop).
  Status Submit(const ClaimedJob& job, const RunControl& control, SlurmRecord* record);
  // The result of a job whose status.json says COMPLETED, checked.
  Execution Collect(const ClaimedJob& job, const RunnerStatus& status);
  // What to do once the followed Slurm job has ended without a result.
  std::optional<Execution> AfterEnd(const ClaimedJob& job, const RunControl& control, Followed* f);
  std::optional<RunnerStatus> ReadStatus(int64_t job_id) const;
  std::string LogTail(int64_t job_id, int64_t slurm_job_id) const;

  Store* store_;
  SlurmClient* slurm_;
  SlurmOptions options_;
  double checkpoint_interval_s_;
};

}  // namespace segfill::server
