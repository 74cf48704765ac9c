#include "runner.h"

#include <google/protobuf/util/json_util.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "analysis/segregation.h"
#include "checkpoint.h"
#include "engine_version.h"  // generated: SEGFILL_ENGINE_VERSION
#include "output.h"
#include "scene_io.h"
#include "step.h"
#include "trace.h"

namespace segfill {

std::string EngineVersion() { return SEGFILL_ENGINE_VERSION; }

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

RunOutcome Failure(std::string code, std::string message, int64_t step = 0, int64_t particle = -1,
                   std::string quantity = "") {
  RunOutcome out;
  out.status = RunStatus::kFailed;
  out.error.set_code(std::move(code));
  out.error.set_message(std::move(message));
  out.error.set_step(step);
  out.error.set_particle(particle);
  out.error.set_quantity(std::move(quantity));
  return out;
}

// Expected simulated time of the run, s: the feed plus a settling allowance.
double ExpectedDuration(const Model& model) {
  if (!model.feeder.active) return model.numerics.max_time;
  const double feed = model.feeder.release_time.empty() ? 0.0 : model.feeder.release_time.back();
  const double fall =
      std::sqrt(2.0 * model.feeder.exit_height / std::max(model.gravity.norm(), 1e-9));
  return std::min(model.numerics.max_time, feed + fall + 0.5);
}

// The progress bar (see Progress): the feed's share of the expected time
// while particles remain in the chute, then the rest of the bar on a log
// scale from the settling's peak mean kinetic energy down to the rest
// threshold. It reads only the energy the end check measures anyway.
class ProgressBar {
 public:
  ProgressBar(const Model& model, double expected)
      : model_(model),
        expected_(expected),
        feed_end_(model.feeder.release_time.empty() ? 0.0 : model.feeder.release_time.back()),
        feed_share_(std::clamp(feed_end_ / std::max(expected, 1e-12), 0.0, 1.0)) {}

  // A mean kinetic energy (J per particle) the end check measured after the
  // last release.
  void Settling(double kinetic) {
    peak_ = std::max(peak_, kinetic);
    kinetic_ = kinetic;
  }

  // A run resumed while settling: the log scale starts from the energy it
  // resumes with, its base from where the simulated time puts the run (at
  // most 90 %), as the energy at the settling's start is not in the checkpoint.
  void Resumed(const State& s) {
    if (Feeding(s)) return;
    base_ = std::max(feed_share_, std::min(0.9, s.time / std::max(expected_, 1e-12)));
  }

  // interval_s: wall s since the last report; rate: steps per wall s over it.
  Progress Report(const State& s, double rate, double interval_s) {
    const Numerics& n = model_.numerics;
    const double dt = n.time_step;
    Progress p;
    p.phase = Feeding(s) ? "feeding" : "settling";
    p.simulated_time = s.time;
    p.step = s.step;
    p.particles_released = s.next_feed;
    p.particles_total = static_cast<int64_t>(model_.feeder.column.size());
    p.steps_per_second = rate;
    double f = 0.0;
    if (Feeding(s)) {
      f = feed_share_ * std::min(1.0, s.feed_clock / std::max(feed_end_, 1e-12));
    } else {
      const double base = std::max(base_, feed_share_);
      f = base + (1.0 - base) * SettledShare();
    }
    f = std::min(0.999, std::max({f, s.time / std::max(n.max_time, 1e-12), fraction_}));
    fraction_ = f;
    p.fraction = f;
    if (!Feeding(s)) {
      if (settle_from_ < 0.0) settle_from_ = f;
      settle_wall_ += interval_s;
    }
    const double gained = f - settle_from_;
    // wall s left: simulated time at the step rate while feeding; the bar's
    // pace over the settling so far; never beyond max_time
    const auto wall = [&](double sim_s) {
      return rate > 0.0 ? std::max(0.0, sim_s) / dt / rate : 0.0;
    };
    const double bound = wall(n.max_time - s.time);
    if (Feeding(s)) {
      p.eta_seconds = wall(feed_end_ - s.feed_clock + std::max(0.0, expected_ - feed_end_));
    } else if (s.rest_since >= 0.0) {
      p.eta_seconds = wall(n.hold_time - (s.time - s.rest_since));
    } else if (gained > 0.0 && settle_wall_ > 0.0) {
      p.eta_seconds = (1.0 - f) * settle_wall_ / gained + wall(n.hold_time);
    } else {
      // no pace yet: the settling allowance left, else what max_time allows
      p.eta_seconds = s.time < expected_ ? wall(expected_ - s.time + n.hold_time) : bound;
    }
    p.eta_seconds = std::min(p.eta_seconds, bound);
    return p;
  }

 private:
  bool Feeding(const State& s) const {
    return s.next_feed < static_cast<int64_t>(model_.feeder.column.size());
  }
  // log(peak / KE) / log(peak / KE_rest), in [0, 1]
  double SettledShare() const {
    const double rest = model_.numerics.rest_kinetic_energy;
    if (peak_ <= 0.0 || rest <= 0.0) return 0.0;
    if (peak_ <= rest || kinetic_ <= rest) return 1.0;
    return std::clamp(std::log(peak_ / kinetic_) / std::log(peak_ / rest), 0.0, 1.0);
  }

  const Model& model_;
  const double expected_, feed_end_, feed_share_;
  double base_ = 0.0;     // - , where the settling's share begins
  double peak_ = 0.0;     // J per particle, largest mean kinetic energy since the last release
  double kinetic_ = 0.0;  // J per particle, the latest
  double fraction_ = 0.0;
  double settle_from_ = -1.0;  // -, the fraction at the first report while settling
  double settle_wall_ = 0.0;   // wall s of reports while settling
};

v1::Segregation AnalyzeState(const Model& model, const State& s) {
  std::vector<analysis::BedParticle> bed(s.size());
  for (size_t i = 0; i < s.size(); ++i) bed[i] = {s.x[i].x(), s.x[i].z(), 2.0 * s.radius[i]};
  const auto& an = model.scene.analysis();
  analysis::Settings settings =
      analysis::SettingsFromScene(an, model.container_width, model.floor_height);
  return analysis::Analyze(bed, settings);
}

// The run's energy balance (the summary's energy), J: what the particles and
// springs hold now, what went in, and what each mechanism dissipated.
void SummarizeEnergy(const Model& model, const State& state, const Workspace& ws,
                     v1::RunSummary* summary) {
  const EnergySnapshot e = MeasureEnergy(model, state);
  auto* balance = summary->mutable_energy();
  balance->set_kinetic(e.kinetic);
  balance->set_potential(e.potential);
  balance->set_elastic(e.elastic);
  const EnergyAccounts accounts = ClosedEnergyAccounts(model, state, ws);
  balance->set_dissipated_damping(accounts.dissipated_damping);
  balance->set_dissipated_friction(accounts.dissipated_friction);
  balance->set_dissipated_rolling(accounts.dissipated_rolling);
  balance->set_injected(accounts.injected);
  balance->set_initial(accounts.initial);
  balance->set_initial_elastic(accounts.initial_elastic);
  const double input = accounts.initial + accounts.injected;
  const double now_total = e.kinetic + e.potential + e.elastic + accounts.dissipated_damping +
                           accounts.dissipated_friction + accounts.dissipated_rolling;
  const double error = std::abs(now_total - input);
  balance->set_absolute_error(error);
  // relative to the energy that could be dissipated: the input (with the
  // elastic energy of a start in contact) less the final potential; where
  // that is zero (nothing could move) the balance holds if the error is
  // within the rounding of the sums, 64 ulp of their magnitude (beyond it,
  // the error over that rounding)
  const double scale = std::abs(input - e.potential);
  const double rounding = 64.0 * std::numeric_limits<double>::epsilon() *
                          (std::abs(input) + std::abs(e.potential) + e.kinetic + e.elastic);
  balance->set_relative_error(scale > rounding    ? error / scale
                              : error <= rounding ? 0.0
                                                  : error / rounding);
}

std::string Rounded(double v) {
  std::ostringstream out;
  out << std::setprecision(3) << v;
  return out.str();
}

// What a run did not do: empty the chute (a heap at rest against the outlet,
// or max_time first), or come to rest. Its bed is then not the settled
// filling of the whole feed that the scene describes.
std::vector<std::string> EndWarnings(const Model& model, const State& state,
                                     const std::string& end_reason) {
  std::vector<std::string> warnings;
  const int64_t fed = static_cast<int64_t>(model.feeder.column.size());
  if (end_reason == "at_rest" && state.next_feed < fed) {
    warnings.push_back("the heap came to rest against the chute's outlet: " +
                       std::to_string(fed - state.next_feed) + " of " + std::to_string(fed) +
                       " particles stay in the chute (the container is full below the outlet)");
  }
  if (end_reason != "max_time") return warnings;
  const std::string bound =
      "the run ended on numerics.end.max_time (" + Rounded(model.numerics.max_time) + " s)";
  if (state.next_feed < fed) {
    warnings.push_back(bound + " with " + std::to_string(fed - state.next_feed) + " of " +
                       std::to_string(fed) + " particles still in the chute (the heap blocked " +
                       "the outlet for " + Rounded(state.feed_blocked_time) +
                       " s): the bed holds part of the feed; raise numerics.end.max_time");
    return warnings;
  }
  const double kinetic = MeanKineticEnergy(state);
  if (!(kinetic < model.numerics.rest_kinetic_energy)) {
    warnings.push_back(bound + " before the bed came to rest: mean kinetic energy " +
                       Rounded(kinetic) + " J a particle, numerics.end.rest_kinetic_energy " +
                       Rounded(model.numerics.rest_kinetic_energy) + " J");
  }
  return warnings;
}

}  // namespace

RunOutcome RunScene(const v1::Scene& scene, const RunControl& control) {
  Model model;
  std::vector<SceneIssue> issues;
  if (!CompileModel(scene, control.scene_dir, &model, &issues)) {
    RunOutcome out = Failure("invalid_scene", FormatIssues(issues));
    out.normalized_scene = NormalizeScene(scene);
    return out;
  }
  const int threads = control.threads > 0          ? control.threads
                      : model.numerics.threads > 0 ? model.numerics.threads
                                                   : omp_get_num_procs();
  State state;
  Workspace ws;
  ws.threads = threads;
  bool resumed = false;
  std::string discarded_checkpoint;
  if (!control.checkpoint_path.empty() && std::filesystem::exists(control.checkpoint_path)) {
    std::string error;
    CheckpointRefusal refusal = CheckpointRefusal::kNone;
    if (ReadCheckpoint(control.checkpoint_path, model, &state, &error, &refusal)) {
      resumed = true;
    } else if (refusal == CheckpointRefusal::kOtherEngine) {
      // an engine upgrade while the job waited: its results would mix two
      // engines, so the run starts again with this one
      discarded_checkpoint = error + ": set aside, the run starts again";
    } else {
      return Failure("io", error);
    }
  }
  // contact traces: a row per traced contact every trace_interval steps
  ContactTracer tracer(model);
  TraceFile traces;
  const bool tracing = tracer.active() && !control.trace_path.empty();
  if (tracing) {
    std::string error;
    std::vector<analysis::TraceRow> earlier;
    if (!traces.Open(control.trace_path, resumed ? state.step : -1, &earlier, &error))
      return Failure("io", error);
    tracer.Replay(earlier);
  }
  const auto trace_step = [&](int64_t step) {
    if (tracing) tracer.Arm(step, &ws);
  };
  const auto record_traces = [&]() {
    if (tracing) traces.Append(model, tracer.Collect(state, &ws));
  };
  if (!resumed) {
    trace_step(0);
    InitializeState(model, &state, &ws);
    record_traces();
  }
  if (control.on_time_step)
    control.on_time_step(model.numerics.time_step_report, SceneWarnings(model));

  const auto start = Clock::now();
  auto last_poll = start, last_progress = start, last_checkpoint = start;
  int64_t steps_at_progress = state.step;
  const int64_t first_step = state.step;  // of this process's segment of the run
  // a resumed run goes on counting from the wall time its checkpoint carries
  const double wall_before = state.wall_time;
  const double dt = model.numerics.time_step;
  const double expected = ExpectedDuration(model);
  const auto check_every = std::max<int64_t>(1, static_cast<int64_t>(std::llround(1e-3 / dt)));
  PvdSeries snapshots(control.snapshot_dir / "snapshots.pvd");
  bool snapshots_open = false;
  std::string end_reason;
  const auto class_edges = std::vector<double>(model.scene.analysis().class_edges().begin(),
                                               model.scene.analysis().class_edges().end());

  auto write_checkpoint = [&]() -> bool {
    if (control.checkpoint_path.empty()) return true;
    traces.Flush();  // the rows up to its step
    std::string error;
    state.wall_time = wall_before + Seconds(Clock::now() - start);
    return WriteCheckpoint(control.checkpoint_path, model, state, &error);
  };
  ProgressBar bar(model, expected);
  if (resumed) bar.Resumed(state);

  while (true) {
    trace_step(state.step + 1);
    const double blocked_before = state.feed_blocked_time;
    const auto error = Step(model, &state, &ws);
    const bool outlet_blocked = state.feed_blocked_time > blocked_before;
    record_traces();
    if (error) {
      return Failure(error->code, error->message, error->step, error->particle, error->quantity);
    }
    // snapshots on the simulated-time grid
    if (model.numerics.snapshot_interval > 0.0 && !control.snapshot_dir.empty() &&
        state.time >= state.next_snapshot_time) {
      if (!snapshots_open) {
        // the geometry once; a resumed run continues its collection
        std::filesystem::create_directories(control.snapshot_dir);
        WriteFileAtomically(control.snapshot_dir / "geometry.vtp", GeometryVtp(model));
        snapshots.Open(state.snapshot_index);
        snapshots_open = true;
      }
      char name[64];
      std::snprintf(name, sizeof name, "snapshot_%04d.vtp", state.snapshot_index);
      WriteFileAtomically(control.snapshot_dir / name, StateVtp(model, state, class_edges));
      snapshots.Append({state.time, {name, "geometry.vtp"}});
      ++state.snapshot_index;
      state.next_snapshot_time += model.numerics.snapshot_interval;
    }
    // end condition on the simulated-time grid, so resumed runs match
    if (state.step % check_every == 0) {
      const bool all_released = state.next_feed == static_cast<int64_t>(model.feeder.column.size());
      // a heap at rest up to the chute's outlet keeps it blocked for good:
      // the container is full below the outlet, and the run ends there
      const bool feed_over = all_released || outlet_blocked;
      const double kinetic = feed_over ? MeanKineticEnergy(state) : 0.0;
      if (all_released) bar.Settling(kinetic);
      if (feed_over && kinetic < model.numerics.rest_kinetic_energy) {
        if (state.rest_since < 0.0) state.rest_since = state.time;
        if (state.time - state.rest_since >= model.numerics.hold_time) {
          end_reason = "at_rest";
          break;
        }
      } else {
        state.rest_since = -1.0;
      }
    }
    if (state.time >= model.numerics.max_time) {
      end_reason = "max_time";
      break;
    }
    // wall-clock duties: progress, cancellation, checkpoints (a clock read
    // costs ~20 ns, far below one step)
    const auto now = Clock::now();
    if (Seconds(now - last_poll) < 0.05) continue;
    last_poll = now;
    if (control.on_progress && Seconds(now - last_progress) >= control.progress_interval_s) {
      const double interval = Seconds(now - last_progress);
      const double rate = static_cast<double>(state.step - steps_at_progress) / interval;
      control.on_progress(bar.Report(state, rate, interval));
      last_progress = now;
      steps_at_progress = state.step;
    }
    const bool requested = control.checkpoint_request && control.checkpoint_request->load();
    const bool periodic = control.checkpoint_interval_s > 0.0 &&
                          Seconds(now - last_checkpoint) >= control.checkpoint_interval_s;
    if (requested || periodic) {
      if (!write_checkpoint())
        return Failure("io", "cannot write checkpoint " + control.checkpoint_path.string());
      last_checkpoint = now;
      if (requested) {
        control.checkpoint_request->store(false);
        if (control.stop_after_checkpoint_request) {
          RunOutcome out;
          out.status = RunStatus::kCancelled;
          return out;
        }
      }
    }
    if (control.cancel && control.cancel->load()) {
      write_checkpoint();
      RunOutcome out;
      out.status = RunStatus::kCancelled;
      return out;
    }
  }

  // the whole run's, over every segment of a resumed one: what its estimate
  // is compared with
  const double wall = wall_before + Seconds(Clock::now() - start);
  RunOutcome out;
  out.status = RunStatus::kCompleted;
  out.resumed = resumed;
  out.discarded_checkpoint = discarded_checkpoint;
  out.normalized_scene = model.scene;
  out.bed = BedRecords(model, state);
  out.segregation = AnalyzeState(model, state);
  if (model.numerics.write_vtk) {
    out.final_vtp = StateVtp(model, state, class_edges);
    out.geometry_vtp = GeometryVtp(model);
  }

  v1::RunSummary& sum = out.summary;
  sum.set_engine_version(EngineVersion());
  sum.set_particles(static_cast<int64_t>(state.size()));
  sum.set_steps(state.step);
  sum.set_time_step(dt);
  sum.set_simulated_time(state.time);
  sum.set_wall_time(wall);
  sum.set_particle_steps_per_second(wall > 0.0 ? state.particle_steps / wall : 0.0);
  sum.set_threads(threads);
  sum.set_end_reason(end_reason);
  sum.set_max_overlap_ratio(state.max_overlap_ratio);
  sum.set_neighbor_rebuilds(state.neighbor_rebuilds);
  sum.set_rayleigh_time(model.numerics.rayleigh_time);
  *sum.mutable_time_step_report() = model.numerics.time_step_report;
  for (const std::string& warning : SceneWarnings(model)) sum.add_warnings(warning);
  for (const std::string& warning : EndWarnings(model, state, end_reason))
    sum.add_warnings(warning);
  sum.set_feed_blocked_time(state.feed_blocked_time);
  sum.set_particles_unreleased(static_cast<int64_t>(model.feeder.column.size()) - state.next_feed);
  if (state.step > first_step)
    sum.set_drift_in_force_stage_share(static_cast<double>(ws.drifts_in_force_stage) /
                                       static_cast<double>(state.step - first_step));
  if (model.effects.energy_ledger) SummarizeEnergy(model, state, ws, &sum);
  if (!control.checkpoint_path.empty()) std::filesystem::remove(control.checkpoint_path);
  if (control.on_progress) {
    Progress done = bar.Report(state, 0.0, 0.0);
    done.phase = "finished";
    done.fraction = 1.0;
    done.eta_seconds = 0.0;
    const double interval = Seconds(Clock::now() - last_progress);
    done.steps_per_second =
        interval > 0.0 ? static_cast<double>(state.step - steps_at_progress) / interval : 0.0;
    control.on_progress(done);
  }
  return out;
}

void WriteRunOutputs(const std::filesystem::path& dir, const RunOutcome& outcome) {
  if (outcome.status != RunStatus::kCompleted) return;
  std::filesystem::create_directories(dir);
  WriteFileAtomically(dir / "bed.csv", BedCsv(outcome.bed));
  WriteFileAtomically(dir / "scene.json", SceneToJson(outcome.normalized_scene));
  v1::RunReport report;
  *report.mutable_summary() = outcome.summary;
  *report.mutable_segregation() = outcome.segregation;
  WriteFileAtomically(dir / "summary.json", ReadableJson(report, true));
  if (!outcome.final_vtp.empty()) {
    WriteFileAtomically(dir / "bed.vtp", outcome.final_vtp);
    WriteFileAtomically(dir / "geometry.vtp", outcome.geometry_vtp);
    WriteFileAtomically(
        dir / "bed.pvd",
        PvdCollection({{outcome.summary.simulated_time(), {"bed.vtp", "geometry.vtp"}}}));
  }
}

}  // namespace segfill
