// Estimates made at submission, the throughput recent runs achieved and
// the start calibrations.
#include <algorithm>
#include <cctype>

#include "server/store.h"
#include "server/store_internal.h"

namespace segfill::server {

using store_internal::FormatTime;
using store_internal::NowMs;
using store_internal::Stmt;

Status Store::PutEstimate(int64_t job_id, const v1::JobEstimate& e) {
  return Write([&]() {
    Stmt q(
        writer_,
        "INSERT OR REPLACE INTO estimates (job_id, accuracy, rayleigh_fraction, stiffness_scale, "
        "time_step, particles, steps, particle_steps, simulated_time, threads, "
        "particle_steps_per_second, throughput_source, wall_time, estimate, created_at) "
        "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?);");
    std::string accuracy = v1::Accuracy_Name(e.accuracy());
    if (accuracy.starts_with("ACCURACY_")) accuracy = accuracy.substr(9);
    for (char& c : accuracy) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    q.Bind(1, job_id).Bind(2, accuracy).Bind(3, e.rayleigh_fraction()).Bind(4, e.stiffness_scale());
    q.Bind(5, e.time_step()).Bind(6, e.particles()).Bind(7, e.steps()).Bind(8, e.particle_steps());
    q.Bind(9, e.simulated_time()).Bind(10, e.threads());
    q.BindOptional(11, e.particle_steps_per_second() > 0, e.particle_steps_per_second());
    q.Bind(12, e.throughput_source());
    q.BindOptional(13, e.wall_seconds() > 0, e.wall_seconds());
    std::string blob;
    e.SerializeToString(&blob);
    q.BindBlob(14, blob).Bind(15, FormatTime(NowMs()));
    return q.Run();
  });
}

Status Store::GetEstimate(int64_t job_id, v1::JobEstimate* e, bool* found) {
  std::lock_guard lock(read_mu_);
  Stmt q(reader_,
         "SELECT estimate, actual_steps, actual_particle_steps, actual_simulated_time, "
         "actual_wall_time FROM estimates WHERE job_id = ?;");
  q.Bind(1, job_id);
  *found = q.Step();
  if (!*found) return OkStatus();
  e->ParseFromString(q.Blob(0));
  if (!q.IsNull(1)) {
    e->set_actual_steps(q.Int(1));
    e->set_actual_particle_steps(q.Double(2));
    e->set_actual_simulated_time(q.Double(3));
    e->set_actual_wall_seconds(q.Double(4));
  }
  return OkStatus();
}

Status Store::RecentThroughput(int threads, double mean_particles, bool energy_balance, int limit,
                               double* median, int* jobs, double* jobs_mean_particles) {
  std::lock_guard lock(read_mu_);
  // mean particles per step of a job = its particle-steps / steps
  Stmt q(reader_,
         "SELECT particle_steps_per_second, "
         "particle_steps_per_second * wall_time / steps AS mean_particles "
         "FROM results WHERE threads = ? AND particle_steps_per_second > 0 AND steps > 0 AND "
         "mean_particles BETWEEN ? AND ? AND (energy_relative_error IS NOT NULL) = ? "
         "ORDER BY job_id DESC LIMIT ?;");
  q.Bind(1, threads)
      .Bind(2, mean_particles / kSimilarJobSize)
      .Bind(3, mean_particles * kSimilarJobSize)
      .Bind(4, energy_balance ? 1 : 0)
      .Bind(5, limit);
  std::vector<double> v;
  double particles_sum = 0.0;
  while (q.Step()) {
    v.push_back(q.Double(0));
    particles_sum += q.Double(1);
  }
  *jobs = static_cast<int>(v.size());
  *jobs_mean_particles = v.empty() ? 0.0 : particles_sum / static_cast<double>(v.size());
  *median = 0.0;
  if (!v.empty()) {
    std::sort(v.begin(), v.end());
    *median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  }
  return OkStatus();
}

Status Store::PutCalibration(int threads, int64_t particles, double particle_steps_per_second,
                             double wall_time) {
  return Write([&]() {
    Stmt q(writer_,
           "INSERT INTO calibrations (measured_at, threads, particles, particle_steps_per_second, "
           "wall_time) VALUES (?, ?, ?, ?, ?);");
    q.Bind(1, FormatTime(NowMs()))
        .Bind(2, threads)
        .Bind(3, particles)
        .Bind(4, particle_steps_per_second);
    q.Bind(5, wall_time);
    return q.Run();
  });
}

}  // namespace segfill::server
