// A completed run's result: its job row, the results row and the
// per-class tables and maps it fills.
#include "server/store.h"
#include "server/store_internal.h"

namespace segfill::server {

using store_internal::FormatTime;
using store_internal::NowMs;
using store_internal::Stmt;

namespace {

// C_i(x, z) of one class, as the scene's normalization defines it.
double Concentration(const v1::Segregation& seg, const v1::SizeClass& cls, int x, int z) {
  const int nz = seg.z_sections();
  const int nx = seg.x_sections();
  const double n = static_cast<double>(cls.counts(x * nz + z));
  if (seg.normalization() == "total") {
    return cls.count() > 0 ? 100.0 * nz * n / static_cast<double>(cls.count()) : 0.0;
  }
  int64_t row = 0;
  for (int xi = 0; xi < nx; ++xi) row += cls.counts(xi * nz + z);
  return row > 0 ? 100.0 * n / static_cast<double>(row) : 0.0;
}

}  // namespace

Status Store::FinishCompleted(int64_t id, const CompletedRun& run) {
  return Write([&]() {
    const v1::RunSummary& sum = run.summary;
    const v1::Segregation& seg = run.segregation;
    {
      Stmt u(writer_,
             "UPDATE jobs SET state = 'completed', finished_at = ?, fraction = 1, "
             "simulated_time = ?, run_host = ? WHERE id = ?;");
      u.Bind(1, FormatTime(NowMs())).Bind(2, sum.simulated_time());
      u.BindTextOrNull(3, run.run_host).Bind(4, id);
      if (Status s = u.Run(); !s.ok()) return s;
    }
    {
      Stmt a(writer_,
             "INSERT OR REPLACE INTO artifacts (job_id, path, kind, size_bytes, sha256, "
             "content_type) VALUES (?, ?, ?, ?, ?, ?);");
      for (const v1::Artifact& artifact : run.artifacts) {
        a.Reset();
        a.Bind(1, id).Bind(2, artifact.path()).Bind(3, artifact.kind());
        a.Bind(4, artifact.size_bytes()).Bind(5, artifact.sha256()).Bind(6, artifact.content_type());
        if (Status s = a.Run(); !s.ok()) return s;
      }
    }
    {
      // the estimate made at submission, if any, learns what the run took
      Stmt e(writer_,
             "UPDATE estimates SET actual_steps = ?, actual_particle_steps = ?, "
             "actual_simulated_time = ?, actual_wall_time = ?, "
             "wall_time_ratio = CASE WHEN wall_time > 0 THEN ? / wall_time END WHERE job_id = ?;");
      e.Bind(1, sum.steps()).Bind(2, sum.particle_steps_per_second() * sum.wall_time());
      e.Bind(3, sum.simulated_time()).Bind(4, sum.wall_time()).Bind(5, sum.wall_time()).Bind(6, id);
      if (Status s = e.Run(); !s.ok()) return s;
    }
    {
      Stmt q(writer_,
             "INSERT OR REPLACE INTO results (job_id, engine_version, particles, steps, "
             "time_step, simulated_time, wall_time, particle_steps_per_second, threads, "
             "end_reason, max_overlap_ratio, energy_relative_error, x_sections, z_sections, "
             "x_min, x_max, z_bottom, z_top, normalization, bed_sha256, bed_file, "
             "bed_particles, summary, segregation) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, "
             "?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?);");
      q.Bind(1, id).Bind(2, sum.engine_version()).Bind(3, sum.particles()).Bind(4, sum.steps());
      q.Bind(5, sum.time_step()).Bind(6, sum.simulated_time()).Bind(7, sum.wall_time());
      q.Bind(8, sum.particle_steps_per_second()).Bind(9, sum.threads()).Bind(10, sum.end_reason());
      q.Bind(11, sum.max_overlap_ratio());
      q.BindOptional(12, sum.has_energy(), sum.energy().relative_error());
      q.Bind(13, seg.x_sections()).Bind(14, seg.z_sections()).Bind(15, seg.x_min());
      q.Bind(16, seg.x_max()).Bind(17, seg.z_bottom()).Bind(18, seg.z_top());
      q.Bind(19, seg.normalization()).Bind(20, run.bed_sha256).Bind(21, run.bed_file);
      q.Bind(22, run.bed_particles);
      std::string summary_blob, seg_blob;
      sum.SerializeToString(&summary_blob);
      seg.SerializeToString(&seg_blob);
      q.BindBlob(23, summary_blob).BindBlob(24, seg_blob);
      if (Status s = q.Run(); !s.ok()) return s;
    }
    Stmt cls(writer_,
             "INSERT INTO class_indices (job_id, class_index, d_low, d_high, count, "
             "segregation_index, rows_used, low_count) VALUES (?, ?, ?, ?, ?, ?, ?, ?);");
    Stmt map(writer_,
             "INSERT INTO maps (job_id, class_index, x_section, z_section, count, "
             "concentration) VALUES (?, ?, ?, ?, ?, ?);");
    Stmt mean(writer_,
              "INSERT INTO mean_concentrations (job_id, class_index, x_section, "
              "mean_concentration) VALUES (?, ?, ?, ?);");
    const int nx = seg.x_sections();
    const int nz = seg.z_sections();
    for (int c = 0; c < seg.classes_size(); ++c) {
      const v1::SizeClass& k = seg.classes(c);
      cls.Reset();
      cls.Bind(1, id).Bind(2, c + 1).Bind(3, k.d_low()).Bind(4, k.d_high()).Bind(5, k.count());
      cls.BindOptional(6, k.has_segregation_index(), k.segregation_index()).Bind(7, k.rows_used());
      cls.Bind(8, k.low_count() ? 1 : 0);
      if (Status s = cls.Run(); !s.ok()) return s;
      if (k.counts_size() == nx * nz) {
        for (int x = 0; x < nx; ++x) {
          for (int z = 0; z < nz; ++z) {
            map.Reset();
            map.Bind(1, id).Bind(2, c + 1).Bind(3, x + 1).Bind(4, z + 1);
            map.Bind(5, k.counts(x * nz + z)).Bind(6, Concentration(seg, k, x, z));
            if (Status s = map.Run(); !s.ok()) return s;
          }
        }
      }
      for (int x = 0; x < k.mean_concentration_size(); ++x) {
        mean.Reset();
        mean.Bind(1, id).Bind(2, c + 1).Bind(3, x + 1).Bind(4, k.mean_concentration(x));
        if (Status s = mean.Run(); !s.ok()) return s;
      }
    }
    Stmt perc(writer_,
              "INSERT OR REPLACE INTO percolation_indices (job_id, i, j, first_position, "
              "last_position, a, points, reason) VALUES (?, ?, ?, ?, ?, ?, ?, ?);");
    for (const auto& p : seg.percolation()) {
      perc.Reset();
      perc.Bind(1, id).Bind(2, p.i()).Bind(3, p.j()).Bind(4, p.first()).Bind(5, p.last());
      perc.BindOptional(6, p.has_a(), p.a()).Bind(7, p.points()).Bind(8, p.reason());
      if (Status s = perc.Run(); !s.ok()) return s;
    }
    return OkStatus();
  });
}

Status Store::GetResult(int64_t job_id, v1::Result* result) {
  v1::Job job;
  if (Status s = GetJob(job_id, &job); !s.ok()) return s;
  if (job.state() != v1::JOB_STATE_COMPLETED) {
    std::string why = "job " + std::to_string(job_id) + " is " + StateName(job.state());
    if (job.state() == v1::JOB_STATE_FAILED) why += ": " + job.error().message();
    return FailedPrecondition(why + "; a result exists only for a completed job");
  }
  // a submission the cache answered reads its job's result
  const int64_t run_id = job.result_job_id() ? job.result_job_id() : job_id;
  std::vector<v1::Artifact> artifacts;
  if (Status s = ListArtifacts(run_id, &artifacts); !s.ok()) return s;
  std::lock_guard lock(read_mu_);
  Stmt q(reader_,
         "SELECT summary, segregation, bed_sha256, bed_file, bed_particles FROM results "
         "WHERE job_id = ?;");
  q.Bind(1, run_id);
  if (!q.Step()) return q.status().ok() ? Internal("result row missing") : q.status();
  result->Clear();
  result->set_job_id(job_id);
  result->set_run_job_id(run_id);
  for (v1::Artifact& a : artifacts) *result->add_artifacts() = std::move(a);
  if (!result->mutable_summary()->ParseFromString(q.Blob(0)) ||
      !result->mutable_segregation()->ParseFromString(q.Blob(1))) {
    return Internal("stored result does not parse");
  }
  result->set_bed_sha256(q.Text(2));
  result->set_bed_file(q.Text(3));
  result->set_bed_particles(q.Int(4));
  return OkStatus();
}

}  // namespace segfill::server
