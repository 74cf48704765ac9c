// Where a claimed job runs. The core's workers hand each job to the
// executor and store what comes back: by default the engine, here, in the
// worker thread; with `--executor slurm` a Slurm job on a cluster node
// (slurm_executor.h). Knows nothing of gRPC.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/runner.h"
#include "segfill/v1/service.pb.h"
#include "server/status.h"
#include "server/store.h"

namespace segfill::server {

// What an executor hands back for one job.
struct Execution {
  // kCompleted (summary, segregation), kFailed (error), or kCancelled: by
  // control.cancel, else stopped for shutdown (the job goes back to the queue).
  RunOutcome run;
  // kCompleted: the bed file the run already wrote (moved into the data dir);
  // empty = run.bed, written by the engine port.
  std::filesystem::path bed_csv;
  int64_t bed_particles = 0;  // with bed_csv
  // kCompleted: the folder of every file the run wrote (bed_csv among them),
  // kept as the job's artifacts; empty = the engine port writes them.
  std::filesystem::path output_dir;
  std::string run_host;  // the host whose process ran it; empty = this one
  // kFailed runs only: the job goes back to the queue and resumes from its
  // checkpoint (the run was killed from outside, not by its own fault)
  bool retry = false;
};

class Executor {
 public:
  virtual ~Executor() = default;
  virtual std::string Name() const = 0;
  // Checks of a request that only this executor makes (field paths prefixed).
  virtual std::vector<FieldError> CheckRequest(const v1::SubmitJobRequest& request,
                                               const std::string& prefix) {
    (void)request;
    (void)prefix;
    return {};
  }
  // Runs the job until it completes, fails, is cancelled (control.cancel) or
  // is asked to stop (control.checkpoint_request, set at shutdown). Progress
  // through control.on_progress; control.checkpoint_path is the job's.
  virtual Execution Run(const ClaimedJob& job, const RunControl& control) = 0;
  // After the job's final state is stored: remove what its run left behind.
  virtual void Cleanup(int64_t job_id) { (void)job_id; }
  // At start, before interrupted jobs go back to the queue: stop the runs a
  // previous daemon left behind, so that no job runs twice.
  virtual void Recover() {}
};

}  // namespace segfill::server
