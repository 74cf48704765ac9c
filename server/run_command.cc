#include "server/run_command.h"

#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <string>

#include "engine/admission.h"
#include "engine/runner.h"
#include "engine/scene_io.h"
#include "engine/step.h"
#include "server/runner_status.pb.h"
#include "server/sha256.h"

namespace segfill::server {
namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

const char* const kUsage = R"(usage: segfilld run SCENE.json --out DIR [--threads N]
                    [--checkpoint FILE [--checkpoint-interval S]]
                    [--status FILE [--status-interval S]]
                    [--max-particles N] [--max-simulated-time S] [--max-steps N]
                    [--max-particle-steps N] [--max-memory BYTES] [--max-output-files N]

Runs one scene to a settled bed and writes bed.csv, scene.json and
summary.json into DIR (bed.vtp with output.write_vtk; DIR/snapshots/*.vtp and
snapshots.pvd, ParaView's time series, with output.snapshot_interval). With
--checkpoint, resumes from FILE when it exists and writes it every S wall
seconds (the way a cluster job runs); SIGTERM writes it and stops. With
--status, keeps FILE (JSON, replaced atomically, at most every S wall seconds,
default 2) saying how far the run got and how it ended: RUNNING, COMPLETED
(after DIR is complete, with the bed's SHA-256), FAILED or STOPPED; this is
what a Slurm job tells the daemon (deploy/slurm/README.md).
Before it runs, the scene is admitted as the daemon admits it
(docs/operations.md): every problem is printed with its field path, and a
run above a --max-* limit is refused (defaults: 2e7 particles, 1e5 s
simulated, 2e10 steps, 1e15 particle-steps, 256 GiB, 100000 files).
Exit: 0 completed, 1 the run failed or was refused, 2 usage.
)";

// SIGTERM/SIGINT: checkpoint (when there is a checkpoint file) and stop.
std::atomic<bool> g_stop_request{false};
void OnStopSignal(int) { g_stop_request.store(true); }

// --status FILE: the runner's state for whoever watches the run (the daemon's
// slurm executor); each write replaces FILE atomically.
class StatusFile {
 public:
  StatusFile(std::string path, double interval_s)
      : path_(std::move(path)), interval_s_(interval_s) {
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    status_.set_host(host);
    status_.set_pid(getpid());
    if (const char* id = std::getenv("SLURM_JOB_ID")) status_.set_slurm_job_id(id);
    status_.set_engine_version(EngineVersion());
  }
  bool enabled() const { return !path_.empty(); }
  server::RunnerStatus& status() { return status_; }

  void Progress(const segfill::Progress& p) {
    if (!enabled()) return;
    const auto now = std::chrono::steady_clock::now();
    if (written_ && std::chrono::duration<double>(now - last_).count() < interval_s_) return;
    auto* out = status_.mutable_progress();
    out->set_state(v1::JOB_STATE_RUNNING);
    out->set_fraction(p.fraction);
    out->set_simulated_time(p.simulated_time);
    out->set_step(p.step);
    out->set_particles_released(p.particles_released);
    out->set_particles_total(p.particles_total);
    out->set_steps_per_second(p.steps_per_second);
    out->set_eta_seconds(p.eta_seconds);
    Write(server::RunnerStatus::RUNNING);
    last_ = now;
  }

  void Write(server::RunnerStatus::State state) {
    if (!enabled()) return;
    status_.set_state(state);
    status_.set_updated_at_ms(std::chrono::duration_cast<std::chrono::milliseconds>(
                                  std::chrono::system_clock::now().time_since_epoch())
                                  .count());
    google::protobuf::util::JsonPrintOptions options;
    options.add_whitespace = true;
    options.preserve_proto_field_names = true;
    std::string json;
    (void)google::protobuf::util::MessageToJsonString(status_, &json, options);
    const std::string tmp = path_ + ".tmp";
    std::ofstream(tmp, std::ios::binary | std::ios::trunc) << json;
    if (std::rename(tmp.c_str(), path_.c_str()) != 0) {
      std::fprintf(stderr, "segfilld run: cannot write %s\n", path_.c_str());
    }
    written_ = true;
  }

 private:
  std::string path_;
  double interval_s_;
  server::RunnerStatus status_;
  bool written_ = false;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace

int RunMain(int argc, char** argv) {
  std::string scene_path, out, checkpoint, status_path;
  int threads = 0;
  double interval = 0.0;
  double status_interval = 2.0;
  AdmissionLimits limits = RunCommandLimits();
  // --max-* flags: a number >= 1 into its limit
  const std::map<std::string, std::function<void(double)>> limit_flags = {
      {"--max-particles", [&](double v) { limits.max_particles = static_cast<int64_t>(v); }},
      {"--max-simulated-time", [&](double v) { limits.max_simulated_time = v; }},
      {"--max-steps", [&](double v) { limits.max_steps = static_cast<int64_t>(v); }},
      {"--max-particle-steps", [&](double v) { limits.max_particle_steps = v; }},
      {"--max-memory", [&](double v) { limits.max_memory_bytes = static_cast<int64_t>(v); }},
      {"--max-output-files", [&](double v) { limits.max_output_files = static_cast<int64_t>(v); }},
  };
  for (int k = 0; k < argc; ++k) {
    const std::string arg = argv[k];
    auto value = [&]() -> const char* { return k + 1 < argc ? argv[++k] : nullptr; };
    const char* v = nullptr;
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      return kExitOk;
    } else if (arg == "--out" && (v = value())) {
      out = v;
    } else if (arg == "--threads" && (v = value())) {
      threads = std::atoi(v);
    } else if (arg == "--checkpoint" && (v = value())) {
      checkpoint = v;
    } else if (arg == "--checkpoint-interval" && (v = value())) {
      interval = std::atof(v);
    } else if (arg == "--status" && (v = value())) {
      status_path = v;
    } else if (arg == "--status-interval" && (v = value())) {
      status_interval = std::atof(v);
    } else if (limit_flags.count(arg) && (v = value())) {
      char* end = nullptr;
      const double x = std::strtod(v, &end);
      if (*end != '\0' || !(x >= 1.0) || !(x < 9e18)) {
        std::fprintf(stderr, "segfilld run: %s: expected a number >= 1, got %s\n", arg.c_str(), v);
        return kExitUsage;
      }
      limit_flags.at(arg)(x);
    } else if (!arg.starts_with("--") && scene_path.empty()) {
      scene_path = arg;
    } else {
      std::fprintf(stderr, "segfilld run: unexpected argument %s\n%s", arg.c_str(), kUsage);
      return kExitUsage;
    }
  }
  if (scene_path.empty() || out.empty()) {
    std::fputs(kUsage, stderr);
    return kExitUsage;
  }
  StatusFile status(status_path, status_interval);
  v1::Scene scene;
  std::string error;
  if (!LoadSceneFile(scene_path, &scene, &error)) {
    std::fprintf(stderr, "segfilld run: %s\n", error.c_str());
    status.status().mutable_error()->set_code("invalid_scene");
    status.status().mutable_error()->set_message(error);
    status.status().mutable_error()->set_particle(-1);
    status.Write(server::RunnerStatus::FAILED);
    return kExitFailed;
  }
  {
    ResourceNeeds needs;
    std::vector<SceneIssue> issues;
    if (!AdmitScene(scene, std::filesystem::path(scene_path).parent_path(), limits, &needs,
                    &issues)) {
      std::fprintf(stderr, "segfilld run: %s: refused:\n", scene_path.c_str());
      for (const SceneIssue& issue : issues)
        std::fprintf(stderr, "  %s: %s\n", issue.field.c_str(), issue.reason.c_str());
      status.status().mutable_error()->set_code("invalid_scene");
      status.status().mutable_error()->set_message(FormatIssues(issues));
      status.status().mutable_error()->set_particle(-1);
      status.Write(server::RunnerStatus::FAILED);
      return kExitFailed;
    }
  }
  status.status().set_scene_sha256(server::Sha256Hex(CanonicalSceneJson(scene)));
  status.status().set_threads(threads);
  status.status().set_resumed(!checkpoint.empty() && std::filesystem::exists(checkpoint));
  status.Write(server::RunnerStatus::RUNNING);
  RunControl control;
  control.threads = threads;
  control.scene_dir = std::filesystem::path(scene_path).parent_path();
  control.checkpoint_path = checkpoint;
  control.checkpoint_interval_s = interval;
  control.snapshot_dir = std::filesystem::path(out) / "snapshots";
  std::signal(SIGTERM, OnStopSignal);
  std::signal(SIGINT, OnStopSignal);
  if (!checkpoint.empty()) {
    control.checkpoint_request = &g_stop_request;
    control.stop_after_checkpoint_request = true;
  } else {
    control.cancel = &g_stop_request;
  }
  const bool tty = isatty(STDERR_FILENO);
  control.on_progress = [tty, &status](const Progress& p) {
    status.Progress(p);
    std::fprintf(stderr, "%st = %.4f s  %5.1f %%  %lld/%lld released  %.0f steps/s  ~%.0f s left%s",
                 tty ? "\r" : "", p.simulated_time, 100.0 * p.fraction,
                 static_cast<long long>(p.particles_released),
                 static_cast<long long>(p.particles_total), p.steps_per_second, p.eta_seconds,
                 tty ? "   " : "\n");
  };
  const RunOutcome outcome = RunScene(scene, control);
  if (tty) std::fputs("\n", stderr);
  if (!outcome.discarded_checkpoint.empty()) {
    std::fprintf(stderr, "segfilld run: %s\n", outcome.discarded_checkpoint.c_str());
    status.status().set_resumed(false);
  }
  if (outcome.status == RunStatus::kCancelled) {
    if (checkpoint.empty()) {
      std::fprintf(stderr, "segfilld run: stopped by signal; nothing written\n");
    } else {
      std::fprintf(stderr, "segfilld run: stopped; checkpoint in %s (the same command resumes)\n",
                   checkpoint.c_str());
    }
    status.Write(server::RunnerStatus::STOPPED);
    return kExitFailed;
  }
  if (outcome.status != RunStatus::kCompleted) {
    std::fprintf(stderr, "segfilld run: %s: %s", outcome.error.code().c_str(),
                 outcome.error.message().c_str());
    if (outcome.error.step() > 0) {
      std::fprintf(
          stderr, " (step %lld, particle %lld, %s)", static_cast<long long>(outcome.error.step()),
          static_cast<long long>(outcome.error.particle()), outcome.error.quantity().c_str());
    }
    std::fputs("\n", stderr);
    *status.status().mutable_error() = outcome.error;
    status.Write(server::RunnerStatus::FAILED);
    return kExitFailed;
  }
  WriteRunOutputs(out, outcome);
  if (status.enabled()) {
    // last: COMPLETED promises that DIR is whole
    const auto bed_hash = server::Sha256FileHex(std::filesystem::path(out) / "bed.csv");
    status.status().set_bed_sha256(bed_hash.value_or(""));
    status.status().set_bed_particles(static_cast<int64_t>(outcome.bed.size()));
    status.status().mutable_progress()->set_fraction(1.0);
    status.status().mutable_progress()->set_simulated_time(outcome.summary.simulated_time());
    status.Write(server::RunnerStatus::COMPLETED);
  }
  const auto& sum = outcome.summary;
  std::printf("%lld particles, %lld steps, %.4f s simulated in %.2f s (%s); wrote %s\n",
              static_cast<long long>(sum.particles()), static_cast<long long>(sum.steps()),
              sum.simulated_time(), sum.wall_time(), sum.end_reason().c_str(), out.c_str());
  if (sum.has_energy()) {
    std::printf("energy balance error %.2e, ", sum.energy().relative_error());
  } else {
    std::printf("energy balance not kept (output.energy_balance false), ");
  }
  std::printf("largest overlap %.2f %% of the smaller diameter\n", 100.0 * sum.max_overlap_ratio());
  if (const std::string warning = OverlapWarning(sum.max_overlap_ratio()); !warning.empty())
    std::printf("%s\n", warning.c_str());
  for (int c = 0; c < outcome.segregation.classes_size(); ++c) {
    const auto& cls = outcome.segregation.classes(c);
    if (cls.has_segregation_index()) {
      std::printf("  I_seg Dp%d (%.0f-%.0f mm, %lld particles) = %.3f %%\n", c + 1,
                  1e3 * cls.d_low(), 1e3 * cls.d_high(), static_cast<long long>(cls.count()),
                  cls.segregation_index());
    }
  }
  for (const auto& p : outcome.segregation.percolation()) {
    if (p.has_a())
      std::printf("  a(%d,%d) over %d-%d = %.3f\n", p.i(), p.j(), p.first(), p.last(), p.a());
  }
  return kExitOk;
}

}  // namespace segfill::server
