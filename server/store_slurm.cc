// slurm_jobs: the Slurm jobs that ran (parts of) each job.
#include "server/store.h"
#include "server/store_internal.h"

namespace segfill::server {

using store_internal::FormatTime;
using store_internal::NowMs;
using store_internal::Stmt;

Status Store::AddSlurmJob(SlurmRecord* r) {
  return Write([&]() {
    Stmt q(writer_,
           "INSERT INTO slurm_jobs (job_id, slurm_job_id, state, node, partition, account, "
           "time_limit, cpus_per_task, mem, submitted_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?);");
    q.Bind(1, r->job_id).Bind(2, r->slurm_job_id).Bind(3, r->state).BindTextOrNull(4, r->node);
    q.BindTextOrNull(5, r->partition).BindTextOrNull(6, r->account);
    q.BindTextOrNull(7, r->time_limit).Bind(8, r->cpus_per_task).BindTextOrNull(9, r->mem);
    q.Bind(10, FormatTime(NowMs()));
    if (Status s = q.Run(); !s.ok()) return s;
    r->id = sqlite3_last_insert_rowid(writer_);
    r->active = true;
    return OkStatus();
  });
}

Status Store::UpdateSlurmState(int64_t id, const std::string& state, const std::string& node) {
  return Write([&]() {
    Stmt u(writer_,
           "UPDATE slurm_jobs SET state = ?, node = coalesce(?, node), started_at = "
           "CASE WHEN started_at IS NULL AND ? = 'RUNNING' THEN ? ELSE started_at END "
           "WHERE id = ?;");
    u.Bind(1, state).BindTextOrNull(2, node).Bind(3, state).Bind(4, FormatTime(NowMs()));
    u.Bind(5, id);
    return u.Run();
  });
}

Status Store::EndSlurmJob(int64_t id, const std::string& state, const std::string& outcome,
                          const std::string& reason) {
  return Write([&]() {
    Stmt u(writer_,
           "UPDATE slurm_jobs SET state = ?, active = 0, outcome = ?, reason = ?, ended_at = ? "
           "WHERE id = ?;");
    u.Bind(1, state).Bind(2, outcome).Bind(3, reason).Bind(4, FormatTime(NowMs())).Bind(5, id);
    return u.Run();
  });
}

Status Store::SlurmJobsOf(int64_t job_id, std::vector<SlurmRecord>* records) {
  std::lock_guard lock(read_mu_);
  Stmt q(reader_,
         "SELECT id, job_id, slurm_job_id, state, node, partition, account, time_limit, "
         "cpus_per_task, mem, active, outcome, reason FROM slurm_jobs WHERE job_id = ? "
         "ORDER BY id;");
  q.Bind(1, job_id);
  records->clear();
  while (q.Step()) {
    SlurmRecord& r = records->emplace_back();
    r.id = q.Int(0);
    r.job_id = q.Int(1);
    r.slurm_job_id = q.Int(2);
    r.state = q.Text(3);
    r.node = q.Text(4);
    r.partition = q.Text(5);
    r.account = q.Text(6);
    r.time_limit = q.Text(7);
    r.cpus_per_task = static_cast<int>(q.Int(8));
    r.mem = q.Text(9);
    r.active = q.Int(10) != 0;
    r.outcome = q.Text(11);
    r.reason = q.Text(12);
  }
  return q.status();
}

}  // namespace segfill::server
