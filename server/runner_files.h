// What a `segfilld run --status F --out DIR` child leaves for the daemon:
// its status file (RunnerStatus, replaced atomically) and its output dir
// (bed.csv, scene.json, summary.json). Read the same way for a local child
// process (process_executor.h) and a Slurm job (slurm_executor.h).
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "server/executor.h"
#include "server/runner_status.pb.h"

namespace segfill::server {

// The status file's contents; nullopt when it is missing or not a status.
std::optional<RunnerStatus> ReadRunnerStatus(const std::filesystem::path& path);

// The outcome of a run whose status says COMPLETED, checked against the job:
// the same scene and engine, out/bed.csv the bed the status names, a whole
// summary.json. A failed Execution names what did not check out.
Execution CollectRunnerOutput(const ClaimedJob& job, const RunnerStatus& status,
                              const std::filesystem::path& out_dir, const std::string& code);

// The progress a status reports, as the core's on_progress takes it.
Progress ProgressFromStatus(const v1::JobProgress& progress);

// An Execution cancelled (by control.cancel) or stopped for shutdown.
Execution CancelledExecution();

// An Execution that failed with code and message.
Execution FailedExecution(const std::string& code, const std::string& message);

// The text of a file, "" when it cannot be read.
std::string ReadTextFile(const std::filesystem::path& path);

// The last bytes of a log, "(its log is empty)" when there are none.
std::string LogTail(const std::filesystem::path& log, size_t bytes = 400);

}  // namespace segfill::server
