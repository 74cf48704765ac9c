// The local executor: each job runs as a child process, `segfilld run` with
// --status and --checkpoint, under resource limits from its admission
// estimate. A crash, an abort or an exceeded limit ends that child only: the
// job fails with the signal or the limit named, and the daemon serves on.
//
// Per job, DATA_DIR/jobs/job-ID/ holds scene.json (written by the daemon),
// pid (while the child runs), status.json (RunnerStatus, replaced
// atomically by the child), out/ (bed.csv, scene.json, summary.json, VTK)
// and run.log (the child's stderr). The checkpoint is the core's
// (DATA_DIR/checkpoints/job-ID.ckpt), so a job resumes bitwise whichever
// daemon ran it before.
//
// Signals: a child killed from outside (SIGKILL from the OOM killer or an
// operator, SIGTERM, SIGHUP) is queued again once and resumes from its
// checkpoint; the second such death fails the job. A crash (SIGSEGV,
// SIGABRT, SIGBUS, SIGILL, SIGFPE) or a limit (SIGXCPU, SIGXFSZ) fails it at
// once. Each child gets PR_SET_PDEATHSIG(SIGTERM): when the daemon dies, its
// runs checkpoint and stop; Recover() at the next start waits for any that
// are still stopping, so that no job runs twice.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <string>

#include "server/engine_port.h"
#include "server/executor.h"

namespace segfill::server {

struct ProcessOptions {
  std::filesystem::path runner;         // the segfilld binary; empty = this process's
  std::filesystem::path jobs_dir;       // DATA_DIR/jobs
  double checkpoint_interval_s = 30.0;  // wall s between the child's checkpoints
  double status_interval_s = 0.25;      // wall s between the child's status writes
  // RLIMIT_AS: base + factor x the admission's memory estimate (bytes); the
  // base covers the binary, the libraries and the threads' arenas and stacks
  int64_t address_space_base = int64_t{1} << 30;
  double address_space_factor = 3.0;
  // RLIMIT_CPU: base + particle-steps / this throughput (particle-steps per
  // CPU second, 1 % of the engine's measured 1e7 on one thread), in s
  double cpu_base_s = 600.0;
  double slowest_throughput = 1e5;
  // RLIMIT_FSIZE: base + factor x the largest file the admission expects
  int64_t file_size_base = int64_t{256} << 20;
  double file_size_factor = 4.0;
  int64_t open_files = 256;  // RLIMIT_NOFILE
};

// The limits one child runs under.
struct ChildLimits {
  int64_t address_space_bytes = 0;
  int64_t cpu_seconds = 0;
  int64_t file_size_bytes = 0;
  int64_t open_files = 0;
};

class ProcessExecutor : public Executor {
 public:
  // engine: admission estimates for the children's limits.
  ProcessExecutor(EnginePort* engine, ProcessOptions options);

  std::string Name() const override { return "local"; }
  Execution Run(const ClaimedJob& job, const RunControl& control) override;
  void Cleanup(int64_t job_id) override;
  void Recover() override;

  std::filesystem::path JobDir(int64_t job_id) const;
  ChildLimits LimitsFor(const v1::Scene& scene, int threads) const;

 private:
  // Starts the child; -1 with *error when it could not.
  pid_t Spawn(int64_t job_id, const std::vector<std::string>& argv, const ChildLimits& limits,
              std::string* error) const;
  // What a child that ended by signal sig means for its job.
  Execution AfterSignal(const ClaimedJob& job, int sig, const ChildLimits& limits);

  EnginePort* engine_;
  ProcessOptions options_;
};

}  // namespace segfill::server
