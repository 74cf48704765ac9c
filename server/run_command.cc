#include "server/run_command.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <string>

#include "engine/runner.h"
#include "engine/scene_io.h"

namespace segfill::server {
namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

const char* const kUsage = R"(usage: segfilld run SCENE.json --out DIR [--threads N]
                    [--checkpoint FILE [--checkpoint-interval S]]

Runs one scene to a settled bed and writes bed.csv, scene.json and
summary.json into DIR (bed.vtp with output.write_vtk; DIR/snapshots/*.vtp and
snapshots.pvd, ParaView's time series, with output.snapshot_interval). With
--checkpoint, resumes from FILE when it exists and writes it every S wall
seconds (the way a cluster job runs); SIGTERM writes it and stops.
Exit: 0 completed, 1 the run failed, 2 usage.
)";

// SIGTERM/SIGINT: checkpoint (when there is a checkpoint file) and stop.
std::atomic<bool> g_stop_request{false};
void OnStopSignal(int) { g_stop_request.store(true); }

}  // namespace

int RunMain(int argc, char** argv) {
  std::string scene_path, out, checkpoint;
  int threads = 0;
  double interval = 0.0;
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
  v1::Scene scene;
  std::string error;
  if (!LoadSceneFile(scene_path, &scene, &error)) {
    std::fprintf(stderr, "segfilld run: %s\n", error.c_str());
    return kExitFailed;
  }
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
  control.on_progress = [tty](const Progress& p) {
    std::fprintf(stderr, "%st = %.4f s  %5.1f %%  %lld/%lld released  %.0f steps/s  ~%.0f s left%s",
                 tty ? "\r" : "", p.simulated_time, 100.0 * p.fraction,
                 static_cast<long long>(p.particles_released),
                 static_cast<long long>(p.particles_total), p.steps_per_second, p.eta_seconds,
                 tty ? "   " : "\n");
  };
  const RunOutcome outcome = RunScene(scene, control);
  if (tty) std::fputs("\n", stderr);
  if (outcome.status == RunStatus::kCancelled) {
    if (checkpoint.empty()) {
      std::fprintf(stderr, "segfilld run: stopped by signal; nothing written\n");
    } else {
      std::fprintf(stderr, "segfilld run: stopped; checkpoint in %s (the same command resumes)\n",
                   checkpoint.c_str());
    }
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
    return kExitFailed;
  }
  WriteRunOutputs(out, outcome);
  const auto& sum = outcome.summary;
  std::printf("%lld particles, %lld steps, %.4f s simulated in %.2f s (%s); wrote %s\n",
              static_cast<long long>(sum.particles()), static_cast<long long>(sum.steps()),
              sum.simulated_time(), sum.wall_time(), sum.end_reason().c_str(), out.c_str());
  std::printf("energy balance error %.2e, largest overlap %.2f %% of the smaller diameter\n",
              sum.energy().relative_error(), 100.0 * sum.max_overlap_ratio());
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
