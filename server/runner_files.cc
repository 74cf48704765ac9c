#include "server/runner_files.h"

#include <google/protobuf/util/json_util.h>

#include <fstream>
#include <sstream>

#include "server/sha256.h"

namespace segfill::server {

namespace fs = std::filesystem;

std::string ReadTextFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string LogTail(const fs::path& log, size_t bytes) {
  std::string text = ReadTextFile(log);
  if (text.size() > bytes) text = "..." + text.substr(text.size() - bytes);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text.empty() ? "(its log is empty)" : "log: " + text;
}

std::optional<RunnerStatus> ReadRunnerStatus(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  RunnerStatus status;
  if (!google::protobuf::util::JsonStringToMessage(ReadTextFile(path), &status).ok()) {
    return std::nullopt;  // replaced atomically, so only a foreign file gets here
  }
  return status;
}

Execution CancelledExecution() {
  Execution e;
  e.run.status = RunStatus::kCancelled;
  return e;
}

Execution FailedExecution(const std::string& code, const std::string& message) {
  Execution e;
  e.run.status = RunStatus::kFailed;
  e.run.error.set_code(code);
  e.run.error.set_message(message);
  e.run.error.set_particle(-1);
  return e;
}

Progress ProgressFromStatus(const v1::JobProgress& p) {
  Progress out;
  out.fraction = p.fraction();
  out.simulated_time = p.simulated_time();
  out.step = p.step();
  out.particles_released = p.particles_released();
  out.particles_total = p.particles_total();
  out.steps_per_second = p.steps_per_second();
  out.eta_seconds = p.eta_seconds();
  return out;
}

Execution CollectRunnerOutput(const ClaimedJob& job, const RunnerStatus& status,
                              const fs::path& out_dir, const std::string& code) {
  if (status.scene_sha256() != job.job.scene_sha256()) {
    return FailedExecution(code, "the run's status is of another scene (" + status.scene_sha256() +
                                     ", expected " + job.job.scene_sha256() + ")");
  }
  if (status.engine_version() != job.job.engine_version()) {
    return FailedExecution(code, "the run used engine " + status.engine_version() +
                                     " but the job is for engine " + job.job.engine_version() +
                                     " (install the same segfilld everywhere)");
  }
  const auto hash = Sha256FileHex(out_dir / "bed.csv");
  if (!hash || *hash != status.bed_sha256()) {
    return FailedExecution("io", "the run's bed.csv is missing or not the bed it reported (" +
                                     (hash ? *hash : std::string("missing")) +
                                     " != " + status.bed_sha256() + ")");
  }
  v1::RunReport report;
  if (!google::protobuf::util::JsonStringToMessage(ReadTextFile(out_dir / "summary.json"), &report)
           .ok() ||
      !report.has_summary() || !report.has_segregation()) {
    return FailedExecution("io", "the run's summary.json is missing or incomplete");
  }
  Execution e;
  e.run.status = RunStatus::kCompleted;
  e.run.summary = report.summary();
  e.run.segregation = report.segregation();
  e.bed_csv = out_dir / "bed.csv";
  e.output_dir = out_dir;
  e.run_host = status.host();
  e.bed_particles = status.bed_particles();
  return e;
}

}  // namespace segfill::server
