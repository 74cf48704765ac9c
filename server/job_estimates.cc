// The core's estimates (JobManager::Estimate, EstimateFrom): steps and
// particle-steps from the engine, wall time from the throughput of past jobs
// on the same threads or else the start's calibration run (Calibrate).
#include <cstdio>

#include "server/job_manager.h"
#include "server/log.h"

namespace segfill::server {

void JobManager::Calibrate() {
  RunControl control;
  control.threads = JobThreads();
  control.cancel = &stopping_;
  const v1::Scene scene = engine_->CalibrationScene();
  if (!scene.has_chute() && scene.particles_size() == 0) return;
  RunOutcome out = engine_->Run(scene, control);
  if (out.status != RunStatus::kCompleted || !(out.summary.particle_steps_per_second() > 0)) {
    if (!stopping_) LogWarning("throughput calibration did not complete: " + out.error.message());
    return;
  }
  const v1::RunSummary& sum = out.summary;
  // kept in the database first, then used: an estimate that names the
  // calibration finds its row (an estimate between the two had raced it)
  if (Status s = store_->PutCalibration(control.threads, sum.particles(),
                                        sum.particle_steps_per_second(), sum.wall_time());
      !s.ok()) {
    LogError("calibration: " + s.message());
  }
  {
    std::lock_guard lock(mu_);
    calibrated_pss_ = sum.particle_steps_per_second();
    calibrated_mean_particles_ =
        sum.steps() > 0
            ? sum.particle_steps_per_second() * sum.wall_time() / static_cast<double>(sum.steps())
            : 0.0;
  }
  char line[160];
  std::snprintf(line, sizeof line,
                "throughput calibration: %.3g particle-steps/s on %d thread(s) (%.1f s)",
                sum.particle_steps_per_second(), control.threads, sum.wall_time());
  LogInfo(line);
}

Status JobManager::Estimate(const v1::Scene& scene, v1::JobEstimate* out) {
  RunEstimate e;
  std::string error;
  if (!engine_->Estimate(scene, &e, &error)) return InvalidArgument("no estimate: " + error, {});
  EstimateFrom(e, scene, out);
  return OkStatus();
}

void JobManager::EstimateFrom(const RunEstimate& e, const v1::Scene& scene, v1::JobEstimate* out) {
  *out = v1::JobEstimate();
  out->set_particles(e.particles);
  out->set_time_step(e.time_step);
  out->set_feed_time(e.feed_time);
  out->set_simulated_time(e.simulated_time);
  out->set_ends_at_max_time(e.ends_at_max_time);
  out->set_steps(e.steps);
  out->set_particle_steps(e.particle_steps);
  for (const std::string& warning : e.warnings) out->add_warnings(warning);
  const int threads = options_.threads_per_job > 0 || scene.numerics().threads() <= 0
                          ? JobThreads()
                          : scene.numerics().threads();
  out->set_threads(threads);
  double pss = 0.0, measured_on = 0.0;
  int jobs = 0;
  const double mean_particles = e.steps > 0 ? e.particle_steps / static_cast<double>(e.steps) : 0.0;
  if (Status s = store_->RecentThroughput(threads, mean_particles, e.energy_ledger, 20, &pss, &jobs,
                                          &measured_on);
      !s.ok()) {
    LogWarning("estimate: " + s.message());
    jobs = 0;
  }
  if (jobs > 0) {
    out->set_throughput_source("past_jobs");
  } else {
    std::lock_guard lock(mu_);
    pss = calibrated_pss_;
    measured_on = calibrated_mean_particles_;
    if (pss > 0) out->set_throughput_source("calibration");
  }
  out->set_mean_particles(mean_particles);
  out->set_throughput_mean_particles(pss > 0 ? measured_on : 0.0);
  if (pss > 0 && mean_particles > Store::kSimilarJobSize * measured_on) {
    char note[320];
    std::snprintf(note, sizeof note,
                  "throughput measured on %.0f particles per step, this scene averages %.0f: "
                  "larger beds run slower per particle-step here, so the wall time is "
                  "optimistic until a job of this size has run (bench/RESULTS.md)",
                  measured_on, mean_particles);
    out->set_throughput_note(note);
  } else if (pss > 0 && jobs == 0 && !e.energy_ledger) {
    out->set_throughput_note(
        "throughput measured with the energy ledger, which this scene turns off "
        "(output.energy_balance false): the wall time is pessimistic until such a job has run");
  }
  out->set_particle_steps_per_second(pss);
  out->set_wall_seconds(pss > 0 ? e.particle_steps / pss : 0.0);
  out->set_accuracy(e.accuracy);
  out->set_rayleigh_fraction(e.resolved.rayleigh_fraction);
  out->set_stiffness_scale(e.resolved.stiffness_scale);
  out->set_accuracy_measured(e.expected.measured);
  out->set_expected_iseg_deviation(e.expected.iseg_deviation);
  out->set_expected_a_deviation(e.expected.a_deviation);
  out->set_iseg_seed_noise(e.expected.iseg_seed_noise);
  out->set_a_seed_noise(e.expected.a_seed_noise);
  out->set_expected_max_overlap_ratio(e.expected.max_overlap_ratio);
  out->set_max_impact_speed(e.max_impact_speed);
  out->set_impact_overlap_ratio(e.impact_overlap_ratio);
  out->set_accuracy_note(e.expected.note);
}

}  // namespace segfill::server
