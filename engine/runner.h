// The standalone runner: one scene from start (or checkpoint) to a settled
// bed and its segregation analysis. `segfilld run` and the daemon's workers
// both go through RunScene, so a job behaves the same wherever it runs.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "segfill/v1/result.pb.h"
#include "segfill/v1/scene.pb.h"

namespace segfill {

// Progress of a run, reported at most every RunControl::progress_interval_s
// and once more when it completes. fraction follows the phase: the chute's
// travel (as a share of the expected simulated time) while feeding; then the
// mean kinetic energy's way down to the rest threshold on a log scale; never
// less than the share of max_time simulated, never decreasing, 1 only when
// finished.
struct Progress {
  std::string phase;            // "feeding", "settling" or "finished"
  double fraction = 0.0;        // -
  double simulated_time = 0.0;  // s
  int64_t step = 0;
  int64_t particles_released = 0;
  int64_t particles_total = 0;
  double steps_per_second = 0.0;  // wall-clock rate of the recent interval
  double eta_seconds = 0.0;       // wall s left at the recent rate
};

// How the caller steers a run. Everything is optional.
struct RunControl {
  int threads = 0;  // 0 = scene's numerics.threads, then all cores
  std::function<void(const Progress&)> on_progress;
  // Called once before the first step with the time step's limits and the
  // warnings of an explicit step beyond one (Numerics::time_step_report).
  std::function<void(const v1::TimeStepReport&, const std::vector<std::string>& warnings)>
      on_time_step;
  double progress_interval_s = 0.5;  // wall s between on_progress calls
  // Polled at least every 0.5 s of wall time; true ends the run as kCancelled
  // (after writing a checkpoint when checkpoint_path is set).
  const std::atomic<bool>* cancel = nullptr;
  // Checkpoint file. If it exists when the run starts, the run resumes from it
  // (continuing bitwise identically). Written atomically (tmp + rename).
  std::filesystem::path checkpoint_path;
  double checkpoint_interval_s = 0.0;  // wall s between checkpoints; 0 = only on request
  // Set to request a checkpoint at the next poll (e.g. from SIGTERM); the
  // runner clears it after writing.
  std::atomic<bool>* checkpoint_request = nullptr;
  // Stop (as kCancelled) right after writing a requested checkpoint.
  bool stop_after_checkpoint_request = false;
  // Scene file's folder: particles_csv is resolved against it.
  std::filesystem::path scene_dir;
  // Where snapshots (snapshot_NNNN.vtp, geometry.vtp and snapshots.pvd) go
  // when the scene asks for them (output.snapshot_interval > 0); empty = none.
  // A resumed run continues the snapshots.pvd there.
  std::filesystem::path snapshot_dir;
  // Where the contact traces go when the scene asks for them
  // (output.traces; engine/trace.h), e.g. OUT/traces.csv; empty = none. A
  // resumed run continues the file after its rows up to the checkpoint.
  std::filesystem::path trace_path;
};

enum class RunStatus { kCompleted, kCancelled, kFailed };

// One particle of the final bed, as written to bed.csv.
struct BedRecord {
  int64_t id;
  double x, y, z;     // m
  double vx, vy, vz;  // m/s
  double wx, wy, wz;  // rad/s
  double d;           // m
  std::string material;
};

struct RunOutcome {
  RunStatus status = RunStatus::kFailed;
  v1::RunError error;           // set when kFailed
  v1::RunSummary summary;       // set when kCompleted
  v1::Segregation segregation;  // set when kCompleted
  std::vector<BedRecord> bed;   // final particles (kCompleted)
  v1::Scene normalized_scene;   // the scene with every default filled in
  std::string final_vtp;        // the final bed as .vtp when output.write_vtk
  std::string geometry_vtp;     // the walls and the chute as .vtp when output.write_vtk
  bool resumed = false;         // started from a checkpoint
  // why a checkpoint of another engine was set aside (the run started again
  // from t = 0, with this engine); empty when none was
  std::string discarded_checkpoint;
};

// Runs the scene. Never throws for bad input: an invalid scene returns
// kFailed with error.code "invalid_scene" and every problem in message.
RunOutcome RunScene(const v1::Scene& scene, const RunControl& control);

// Writes bed.csv, scene.json (normalised) and summary.json (summary and
// segregation) into dir, each atomically, and with output.write_vtk bed.vtp,
// geometry.vtp and bed.pvd (the two as one time); nothing is written for a
// failed run.
void WriteRunOutputs(const std::filesystem::path& dir, const RunOutcome& outcome);

// The version that is part of every result and of the cache key.
std::string EngineVersion();

}  // namespace segfill
