#include "server/run_command.h"

#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "engine/admission.h"
#include "engine/runner.h"
#include "engine/scene_io.h"
#include "engine/step.h"
#include "engine/time_step.h"
#include "offline/cli.h"
#include "server/runner_status.pb.h"
#include "server/sha256.h"

namespace segfill::server {
namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

cli::CommandSpec RunSpec() {
  return {"run",
          "SCENE.json --out DIR [options]",
          "Runs one scene to a settled bed and writes bed.csv, scene.json and\n"
          "summary.json into DIR (bed.vtp with output.write_vtk; DIR/snapshots/*.vtp and\n"
          "snapshots.pvd, ParaView's time series, with output.snapshot_interval). With\n"
          "--checkpoint, resumes from FILE when it exists and writes it every S wall\n"
          "seconds (the way a cluster job runs); SIGTERM writes it and stops. With\n"
          "--status, keeps FILE (JSON, replaced atomically, at most every S wall seconds)\n"
          "saying how far the run got and how it ended: RUNNING, COMPLETED (after DIR is\n"
          "complete, with the bed's SHA-256), FAILED or STOPPED; this is what a Slurm job\n"
          "tells the daemon (deploy/slurm/README.md).\n"
          "Before it runs, the scene is admitted as the daemon admits it\n"
          "(docs/operations.md): every problem is printed with its field path, and a\n"
          "run above a --max-* limit is refused.\n"
          "Exit: 0 completed, 1 the run failed or was refused, 2 usage.",
          {{"out", "DIR", "output directory (required)"},
           {"threads", "N", "engine threads (default 0 = all cores)"},
           {"checkpoint", "FILE", "resume from FILE and keep it up to date"},
           {"checkpoint-interval", "S", "wall seconds between checkpoints (default 0 = none)"},
           {"status", "FILE", "the runner's state as JSON"},
           {"status-interval", "S", "wall seconds between status writes (default 2)"},
           {"max-particles", "N", "refuse a scene above this (default 2e7)"},
           {"max-simulated-time", "S", "refuse a scene above this (default 1e5)"},
           {"max-steps", "N", "refuse a scene above this (default 2e10)"},
           {"max-particle-steps", "N", "refuse a scene above this (default 1e15)"},
           {"max-memory", "BYTES", "refuse a scene above this (default 256 GiB)"},
           {"max-output-files", "N", "refuse a scene above this (default 100000)"},
           {"max-output-bytes", "BYTES", "refuse a scene whose files come to more (default 2^40)"}},
          1,
          1};
}

// text as a number >= min into *out; false after printing the usage error
bool NumberFlag(const cli::ParsedArgs& args, const std::string& name, double min, double* out) {
  if (!args.Has(name)) return true;
  const std::string text = args.Get(name);
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !(x >= min) || !(x < 9e18)) {
    std::fprintf(stderr, "segfilld run: --%s: expected a number >= %g, got %s\n", name.c_str(), min,
                 text.c_str());
    return false;
  }
  *out = x;
  return true;
}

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
    out->set_phase(p.phase);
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
  const std::vector<std::string> args(argv, argv + argc);
  const cli::CommandSpec spec = RunSpec();
  cli::ParsedArgs parsed;
  int exit = kExitOk;
  if (!cli::ParseOrExit(args, spec, std::cout, std::cerr, &parsed, &exit, "segfilld")) {
    return exit;
  }
  if (!parsed.Has("out")) {
    std::fprintf(stderr, "segfilld run: --out DIR is required\n\n%s",
                 cli::Usage(spec, "segfilld").c_str());
    return kExitUsage;
  }
  const std::string scene_path = parsed.positional[0];
  const std::string out = parsed.Get("out");
  const std::string checkpoint = parsed.Get("checkpoint");
  const std::string status_path = parsed.Get("status");
  double threads = 0.0;
  double interval = 0.0;
  double status_interval = 2.0;
  AdmissionLimits limits = RunCommandLimits();
  double max_particles = static_cast<double>(limits.max_particles);
  double max_steps = static_cast<double>(limits.max_steps);
  double max_memory = static_cast<double>(limits.max_memory_bytes);
  double max_files = static_cast<double>(limits.max_output_files);
  double max_output_bytes = static_cast<double>(limits.max_output_bytes);
  if (!NumberFlag(parsed, "threads", 0, &threads) ||
      !NumberFlag(parsed, "checkpoint-interval", 0, &interval) ||
      !NumberFlag(parsed, "status-interval", 0, &status_interval) ||
      !NumberFlag(parsed, "max-particles", 1, &max_particles) ||
      !NumberFlag(parsed, "max-simulated-time", 1, &limits.max_simulated_time) ||
      !NumberFlag(parsed, "max-steps", 1, &max_steps) ||
      !NumberFlag(parsed, "max-particle-steps", 1, &limits.max_particle_steps) ||
      !NumberFlag(parsed, "max-memory", 1, &max_memory) ||
      !NumberFlag(parsed, "max-output-files", 1, &max_files) ||
      !NumberFlag(parsed, "max-output-bytes", 1, &max_output_bytes)) {
    return kExitUsage;
  }
  limits.max_particles = static_cast<int64_t>(max_particles);
  limits.max_steps = static_cast<int64_t>(max_steps);
  limits.max_memory_bytes = static_cast<int64_t>(max_memory);
  limits.max_output_files = static_cast<int64_t>(max_files);
  limits.max_output_bytes = static_cast<int64_t>(max_output_bytes);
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
  status.status().set_threads(static_cast<int>(threads));
  status.status().set_resumed(!checkpoint.empty() && std::filesystem::exists(checkpoint));
  status.Write(server::RunnerStatus::RUNNING);
  RunControl control;
  control.threads = static_cast<int>(threads);
  control.scene_dir = std::filesystem::path(scene_path).parent_path();
  control.checkpoint_path = checkpoint;
  control.checkpoint_interval_s = interval;
  control.snapshot_dir = std::filesystem::path(out) / "snapshots";
  control.trace_path = std::filesystem::path(out) / "traces.csv";
  std::signal(SIGTERM, OnStopSignal);
  std::signal(SIGINT, OnStopSignal);
  if (!checkpoint.empty()) {
    control.checkpoint_request = &g_stop_request;
    control.stop_after_checkpoint_request = true;
  } else {
    control.cancel = &g_stop_request;
  }
  const bool tty = isatty(STDERR_FILENO);
  control.on_time_step = [](const v1::TimeStepReport& report,
                            const std::vector<std::string>& warnings) {
    std::fputs(FormatTimeStepReport(report).c_str(), stderr);
    for (const std::string& warning : warnings)
      std::fprintf(stderr, "warning: %s\n", warning.c_str());
  };
  control.on_progress = [tty, &status](const Progress& p) {
    status.Progress(p);
    // four decimals of a second, or three digits for a run shorter than 10 ms
    const char* format =
        p.simulated_time >= 0.01 || p.simulated_time == 0.0
            ? "%s%-8s t = %.4f s  %5.1f %%  %lld/%lld released  %.0f steps/s  ~%.0f s left%s"
            : "%s%-8s t = %.3g s  %5.1f %%  %lld/%lld released  %.0f steps/s  ~%.0f s left%s";
    std::fprintf(stderr, format, tty ? "\r" : "", p.phase.c_str(), p.simulated_time,
                 100.0 * p.fraction, static_cast<long long>(p.particles_released),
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
    status.status().mutable_progress()->set_phase("finished");
    status.status().mutable_progress()->set_simulated_time(outcome.summary.simulated_time());
    status.Write(server::RunnerStatus::COMPLETED);
  }
  const auto& sum = outcome.summary;
  std::printf("%lld particles, %lld steps, %.4f s simulated in %.2f s (%s); wrote %s\n",
              static_cast<long long>(sum.particles()), static_cast<long long>(sum.steps()),
              sum.simulated_time(), sum.wall_time(), sum.end_reason().c_str(), out.c_str());
  if (sum.has_energy()) {
    std::printf("energy balance error %.2e (%.3g J", sum.energy().relative_error(),
                sum.energy().absolute_error());
    if (sum.energy().initial_elastic() > 0.0)
      std::printf("; the start held %.3g J of elastic energy", sum.energy().initial_elastic());
    std::printf("), ");
  } else {
    std::printf("energy balance not kept (output.energy_balance false), ");
  }
  std::printf("largest overlap %.2f %% of the smaller diameter\n", 100.0 * sum.max_overlap_ratio());
  if (const std::string warning = OverlapWarning(sum.max_overlap_ratio()); !warning.empty())
    std::printf("%s\n", warning.c_str());
  for (const std::string& warning : sum.warnings()) std::printf("warning: %s\n", warning.c_str());
  const auto& classes = outcome.segregation.classes();
  if (std::all_of(classes.begin(), classes.end(),
                  [](const v1::SizeClass& k) { return k.low_count(); })) {
    // a bed of a few particles (an impact test): no index to speak of
    std::printf(
        "  I_seg and a_ij: every size class has fewer than %d particles (summary.json "
        "keeps the values)\n",
        outcome.segregation.min_class_count());
    return kExitOk;
  }
  for (int c = 0; c < classes.size(); ++c) {
    const auto& cls = classes[c];
    if (cls.has_segregation_index()) {
      std::printf("  I_seg Dp%d (%.0f-%.0f mm, %lld particles) = %.3f %%%s\n", c + 1,
                  1e3 * cls.d_low(), 1e3 * cls.d_high(), static_cast<long long>(cls.count()),
                  cls.segregation_index(), cls.low_count() ? "  (low count)" : "");
    }
  }
  for (const auto& p : outcome.segregation.percolation()) {
    if (p.has_a())
      std::printf("  a(%d,%d) over %d-%d = %.3f%s\n", p.i(), p.j(), p.first(), p.last(), p.a(),
                  p.low_count() ? "  (low count)" : "");
  }
  return kExitOk;
}

}  // namespace segfill::server
