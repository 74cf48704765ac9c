// The jobs table: submission, lookup and listing, the queue (claim,
// requeue) and a job's end when it fails or is cancelled (completion:
// store_results.cc).
#include <cctype>
#include <cstdio>
#include <ctime>
#include <string_view>

#include "server/store.h"
#include "server/store_internal.h"

namespace segfill::server {

using store_internal::Exec;
using store_internal::FormatTime;
using store_internal::NowMs;
using store_internal::Stmt;

namespace {

int64_t ParseTime(const std::string& text) {
  std::tm tm{};
  int ms = 0;
  if (std::sscanf(text.c_str(), "%d-%d-%dT%d:%d:%d.%dZ", &tm.tm_year, &tm.tm_mon, &tm.tm_mday,
                  &tm.tm_hour, &tm.tm_min, &tm.tm_sec, &ms) < 6) {
    return 0;
  }
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return static_cast<int64_t>(timegm(&tm)) * 1000 + ms;
}

const char* const kJobColumns =
    "id, name, owner, priority, state, scene_sha256, cache_key, engine_version, "
    "client_request_id, forced, submitted_at, started_at, finished_at, attempts, fraction, "
    "simulated_time, error_code, error_message, error_step, error_particle, error_quantity, "
    "note, result_job_id, client_version, client_command, client_host, client_os_user, "
    "run_host, parent_job_id";

void JobFromRow(const Stmt& q, v1::Job* job) {
  job->set_id(q.Int(0));
  job->set_name(q.Text(1));
  job->set_owner(q.Text(2));
  job->set_priority(static_cast<int32_t>(q.Int(3)));
  job->set_state(StateFromName(q.Text(4)));
  job->set_scene_sha256(q.Text(5));
  job->set_cache_key(q.Text(6));
  job->set_engine_version(q.Text(7));
  job->set_client_request_id(q.Text(8));
  job->set_forced(q.Int(9) != 0);
  job->set_submitted_at_ms(ParseTime(q.Text(10)));
  if (!q.IsNull(11)) job->set_started_at_ms(ParseTime(q.Text(11)));
  if (!q.IsNull(12)) job->set_finished_at_ms(ParseTime(q.Text(12)));
  job->set_attempts(static_cast<int32_t>(q.Int(13)));
  auto* progress = job->mutable_progress();
  progress->set_job_id(job->id());
  progress->set_state(job->state());
  progress->set_fraction(q.Double(14));
  progress->set_simulated_time(q.Double(15));
  if (!q.IsNull(16)) {
    auto* error = job->mutable_error();
    error->set_code(q.Text(16));
    error->set_message(q.Text(17));
    error->set_step(q.Int(18));
    error->set_particle(q.Int(19));
    error->set_quantity(q.Text(20));
  }
  job->set_note(q.Text(21));
  if (!q.IsNull(22)) job->set_result_job_id(q.Int(22));
  auto* client = job->mutable_client();
  client->set_version(q.Text(23));
  client->set_command_line(q.Text(24));
  client->set_host(q.Text(25));
  client->set_os_user(q.Text(26));
  auto* provenance = job->mutable_provenance();
  provenance->set_engine_version(job->engine_version());
  if (const auto plus = job->engine_version().find('+'); plus != std::string::npos)
    provenance->set_engine_commit(job->engine_version().substr(plus + 1));
  provenance->set_host(q.Text(27));
  if (!q.IsNull(28)) provenance->set_parent_job_id(q.Int(28));
}

// Labels of a job into *job; the statement is reused across jobs.
Status ReadLabels(Stmt& labels, v1::Job* job) {
  labels.Reset();
  labels.Bind(1, job->id());
  while (labels.Step()) (*job->mutable_labels())[labels.Text(0)] = labels.Text(1);
  return labels.status();
}

}  // namespace

// the enum's own names, lowercase and without the prefix
std::string StateName(v1::JobState state) {
  if (state == v1::JOB_STATE_UNSPECIFIED || !v1::JobState_IsValid(state)) return "unspecified";
  std::string name = v1::JobState_Name(state).substr(std::string_view("JOB_STATE_").size());
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return name;
}

v1::JobState StateFromName(const std::string& name) {
  std::string upper = "JOB_STATE_" + name;
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  v1::JobState state = v1::JOB_STATE_UNSPECIFIED;
  return v1::JobState_Parse(upper, &state) ? state : v1::JOB_STATE_UNSPECIFIED;
}

bool IsFinal(v1::JobState state) {
  return state == v1::JOB_STATE_COMPLETED || state == v1::JOB_STATE_FAILED ||
         state == v1::JOB_STATE_CANCELLED;
}

Status Store::ReadJobRow(sqlite3* db, int64_t id, v1::Job* job) {
  Stmt q(db, std::string("SELECT ") + kJobColumns + " FROM jobs WHERE id = ?;");
  q.Bind(1, id);
  if (!q.Step()) {
    return q.status().ok() ? NotFound("job " + std::to_string(id) + " not found") : q.status();
  }
  job->Clear();
  JobFromRow(q, job);
  Stmt labels(db, "SELECT key, value FROM labels WHERE job_id = ?;");
  return ReadLabels(labels, job);
}

Status Store::SubmitOne(const NewJob& job, SubmitOutcome* out) {
  *out = SubmitOutcome();
  if (!job.client_request_id.empty()) {
    Stmt q(writer_, "SELECT id FROM jobs WHERE owner = ? AND client_request_id = ?;");
    q.Bind(1, job.owner).Bind(2, job.client_request_id);
    if (q.Step()) {
      out->duplicate_request = true;
      return ReadJobRow(writer_, q.Int(0), &out->job);
    }
    if (!q.status().ok()) return q.status();
  }
  int64_t cached_job = 0;
  if (!job.force) {
    // a completed job first, then the newest queued or running one
    Stmt q(writer_,
           "SELECT id FROM jobs WHERE cache_key = ? AND result_job_id IS NULL AND state IN "
           "('queued', 'running', 'completed') ORDER BY state = 'completed' DESC, id DESC "
           "LIMIT 1;");
    q.Bind(1, job.cache_key);
    if (q.Step()) cached_job = q.Int(0);
    if (!q.status().ok()) return q.status();
  }
  const std::string now = FormatTime(NowMs());
  if (!cached_job) {
    const v1::Scene& sc = job.scene;
    Stmt q(writer_,
           "INSERT OR IGNORE INTO scenes (sha256, name, description, chute_material, "
           "feed_velocity, chute_particle_count, explicit_particles, container_width, "
           "container_depth, container_height, max_time, seed, scene_json, scene, created_at) "
           "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?);");
    const bool chute = sc.has_chute();
    const bool box = sc.has_container();
    q.Bind(1, job.scene_sha256).Bind(2, sc.name()).Bind(3, sc.description());
    if (chute) {
      q.Bind(4, sc.chute().material())
          .Bind(5, sc.chute().feed_velocity())
          .Bind(6, sc.chute().particle_count());
    } else {
      q.BindNull(4).BindNull(5).BindNull(6);
    }
    q.Bind(7, static_cast<int64_t>(sc.particles_size()));
    q.BindOptional(8, box, sc.container().width())
        .BindOptional(9, box, sc.container().depth())
        .BindOptional(10, box, sc.container().height());
    q.BindOptional(11, sc.numerics().has_end(), sc.numerics().end().max_time());
    q.Bind(12, static_cast<int64_t>(sc.numerics().seed()));
    std::string blob;
    sc.SerializeToString(&blob);
    q.Bind(13, job.canonical_scene_json).BindBlob(14, blob).Bind(15, now);
    if (Status s = q.Run(); !s.ok()) return s;
  }
  int64_t parent = 0;
  if (!job.particles_sha256.empty()) {
    Stmt q(writer_, "SELECT min(job_id) FROM results WHERE bed_sha256 = ?;");
    q.Bind(1, job.particles_sha256);
    if (q.Step() && !q.IsNull(0)) parent = q.Int(0);
    if (!q.status().ok()) return q.status();
  }
  {
    // a cache hit copies its job's state and progress (the trigger
    // jobs_shared_state keeps them in step from then on)
    Stmt q(writer_,
           "INSERT INTO jobs (name, owner, priority, state, scene_sha256, cache_key, "
           "engine_version, client_request_id, forced, submitted_at, client_version, "
           "client_command, client_host, client_os_user, parent_job_id, result_job_id, "
           "started_at, finished_at, attempts, fraction, simulated_time, run_host) "
           "SELECT ?1, ?2, ?3, coalesce(r.state, 'queued'), ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, "
           "?12, ?13, ?14, r.id, r.started_at, r.finished_at, coalesce(r.attempts, 0), "
           "coalesce(r.fraction, 0), r.simulated_time, r.run_host "
           "FROM (SELECT 1) LEFT JOIN jobs r ON r.id = ?15;");
    q.Bind(1, job.name).Bind(2, job.owner).Bind(3, job.priority).Bind(4, job.scene_sha256);
    q.Bind(5, job.cache_key).Bind(6, job.engine_version).BindTextOrNull(7, job.client_request_id);
    q.Bind(8, job.force ? 1 : 0).Bind(9, now);
    q.BindTextOrNull(10, job.client.version()).BindTextOrNull(11, job.client.command_line());
    q.BindTextOrNull(12, job.client.host()).BindTextOrNull(13, job.client.os_user());
    if (parent) q.Bind(14, parent); else q.BindNull(14);
    if (cached_job) q.Bind(15, cached_job); else q.BindNull(15);
    if (Status s = q.Run(); !s.ok()) return s;
  }
  out->cached = cached_job != 0;
  const int64_t id = sqlite3_last_insert_rowid(writer_);
  Stmt label(writer_, "INSERT INTO labels (job_id, key, value) VALUES (?, ?, ?);");
  for (const auto& [key, value] : job.labels) {
    label.Reset();
    label.Bind(1, id).Bind(2, key).Bind(3, value);
    if (Status s = label.Run(); !s.ok()) return s;
  }
  return ReadJobRow(writer_, id, &out->job);
}

Status Store::Submit(const std::vector<NewJob>& jobs, std::vector<SubmitOutcome>* out) {
  std::vector<SubmitOutcome> outcomes(jobs.size());
  Status s = Write([&]() {
    for (size_t k = 0; k < jobs.size(); ++k) {
      if (Status e = SubmitOne(jobs[k], &outcomes[k]); !e.ok()) return e;
    }
    return OkStatus();
  });
  if (s.ok()) *out = std::move(outcomes);
  return s;
}

Status Store::GetJob(int64_t id, v1::Job* job) {
  std::lock_guard lock(read_mu_);
  return ReadJobRow(reader_, id, job);
}

Status Store::UpdateJob(int64_t id, const std::map<std::string, std::string>& set_labels,
                        const std::vector<std::string>& remove_labels, const std::string* note) {
  return Write([&]() {
    Stmt exists(writer_, "SELECT 1 FROM jobs WHERE id = ?;");
    exists.Bind(1, id);
    if (!exists.Step()) {
      return exists.status().ok() ? NotFound("job " + std::to_string(id) + " not found")
                                  : exists.status();
    }
    Stmt remove(writer_, "DELETE FROM labels WHERE job_id = ? AND key = ?;");
    for (const std::string& key : remove_labels) {
      remove.Reset();
      remove.Bind(1, id).Bind(2, key);
      if (Status s = remove.Run(); !s.ok()) return s;
    }
    Stmt set(writer_, "INSERT OR REPLACE INTO labels (job_id, key, value) VALUES (?, ?, ?);");
    for (const auto& [key, value] : set_labels) {
      set.Reset();
      set.Bind(1, id).Bind(2, key).Bind(3, value);
      if (Status s = set.Run(); !s.ok()) return s;
    }
    if (note) {
      Stmt u(writer_, "UPDATE jobs SET note = ? WHERE id = ?;");
      u.Bind(1, *note).Bind(2, id);
      if (Status s = u.Run(); !s.ok()) return s;
    }
    return OkStatus();
  });
}

Status Store::ListArtifacts(int64_t run_job_id, std::vector<v1::Artifact>* artifacts) {
  std::lock_guard lock(read_mu_);
  Stmt q(reader_,
         "SELECT path, kind, size_bytes, sha256, content_type FROM artifacts WHERE job_id = ? "
         "ORDER BY path;");
  q.Bind(1, run_job_id);
  artifacts->clear();
  while (q.Step()) {
    v1::Artifact& a = artifacts->emplace_back();
    a.set_path(q.Text(0));
    a.set_kind(q.Text(1));
    a.set_size_bytes(q.Int(2));
    a.set_sha256(q.Text(3));
    a.set_content_type(q.Text(4));
  }
  return q.status();
}

Status Store::GetSceneJson(int64_t job_id, std::string* json) {
  std::lock_guard lock(read_mu_);
  Stmt q(reader_,
         "SELECT s.scene_json FROM jobs j JOIN scenes s ON s.sha256 = j.scene_sha256 "
         "WHERE j.id = ?;");
  q.Bind(1, job_id);
  if (!q.Step()) return q.status().ok() ? NotFound("job " + std::to_string(job_id)) : q.status();
  *json = q.Text(0);
  return OkStatus();
}

Status Store::GetScene(int64_t job_id, v1::Scene* scene) {
  std::lock_guard lock(read_mu_);
  Stmt q(reader_,
         "SELECT s.scene FROM jobs j JOIN scenes s ON s.sha256 = j.scene_sha256 "
         "WHERE j.id = ?;");
  q.Bind(1, job_id);
  if (!q.Step()) return q.status().ok() ? NotFound("job " + std::to_string(job_id)) : q.status();
  if (!scene->ParseFromString(q.Blob(0))) return Internal("stored scene does not parse");
  return OkStatus();
}

Status Store::ListJobs(const ListFilter& filter, std::vector<v1::Job>* jobs,
                       int64_t* next_before_id) {
  std::string sql = std::string("SELECT ") + kJobColumns + " FROM jobs WHERE 1";
  if (!filter.states.empty()) {
    sql += " AND state IN (";
    for (size_t k = 0; k < filter.states.size(); ++k) sql += k ? ", ?" : "?";
    sql += ")";
  }
  if (!filter.name.empty()) sql += " AND name = ?";
  if (!filter.owner.empty()) sql += " AND owner = ?";
  if (filter.before_id > 0) sql += " AND id < ?";
  for (size_t k = 0; k < filter.labels.size(); ++k) {
    sql +=
        " AND EXISTS (SELECT 1 FROM labels l WHERE l.job_id = jobs.id AND l.key = ? AND "
        "l.value = ?)";
  }
  sql += " ORDER BY id DESC LIMIT ?;";

  std::lock_guard lock(read_mu_);
  Stmt q(reader_, sql);
  int b = 1;
  for (auto state : filter.states) q.Bind(b++, StateName(state));
  if (!filter.name.empty()) q.Bind(b++, filter.name);
  if (!filter.owner.empty()) q.Bind(b++, filter.owner);
  if (filter.before_id > 0) q.Bind(b++, filter.before_id);
  for (const auto& [key, value] : filter.labels) {
    q.Bind(b, key).Bind(b + 1, value);
    b += 2;
  }
  q.Bind(b, filter.page_size + 1);
  jobs->clear();
  *next_before_id = 0;
  Stmt labels(reader_, "SELECT key, value FROM labels WHERE job_id = ?;");
  while (q.Step()) {
    if (static_cast<int>(jobs->size()) == filter.page_size) {
      *next_before_id = jobs->back().id();
      break;
    }
    v1::Job& job = jobs->emplace_back();
    JobFromRow(q, &job);
    if (Status s = ReadLabels(labels, &job); !s.ok()) return s;
  }
  return q.status();
}

Status Store::CountByState(std::map<v1::JobState, int64_t>* counts) {
  std::lock_guard lock(read_mu_);
  // runs, not submissions the cache answered
  Stmt q(reader_,
         "SELECT state, count(*) FROM jobs WHERE result_job_id IS NULL GROUP BY state;");
  counts->clear();
  while (q.Step()) (*counts)[StateFromName(q.Text(0))] = q.Int(1);
  return q.status();
}

Status Store::ClaimNext(std::optional<ClaimedJob>* claimed) {
  claimed->reset();
  return Write([&]() {
    Stmt q(writer_,
           "SELECT id FROM jobs WHERE state = 'queued' AND result_job_id IS NULL ORDER BY EXISTS (SELECT 1 FROM slurm_jobs s "
           "WHERE s.job_id = jobs.id AND s.active = 1) DESC, priority DESC, id LIMIT 1;");
    if (!q.Step()) return q.status();
    const int64_t id = q.Int(0);
    Stmt u(writer_,
           "UPDATE jobs SET state = 'running', attempts = attempts + 1, "
           "started_at = coalesce(started_at, ?) WHERE id = ?;");
    u.Bind(1, FormatTime(NowMs())).Bind(2, id);
    if (Status s = u.Run(); !s.ok()) return s;
    ClaimedJob c;
    if (Status s = ReadJobRow(writer_, id, &c.job); !s.ok()) return s;
    Stmt sc(writer_,
            "SELECT s.scene FROM jobs j JOIN scenes s ON s.sha256 = j.scene_sha256 "
            "WHERE j.id = ?;");
    sc.Bind(1, id);
    if (!sc.Step() || !c.scene.ParseFromString(sc.Blob(0))) {
      return Internal("scene of job " + std::to_string(id) + " unreadable");
    }
    *claimed = std::move(c);
    return OkStatus();
  });
}

Status Store::RequeueRunning(int64_t* requeued) {
  return Write([&]() {
    Status s = Exec(writer_,
                    "UPDATE jobs SET state = 'queued' WHERE state = 'running' AND "
                    "result_job_id IS NULL;");
    *requeued = sqlite3_changes(writer_);
    return s;
  });
}

Status Store::Requeue(int64_t id, double fraction) {
  return Write([&]() {
    Stmt u(writer_,
           "UPDATE jobs SET state = 'queued', fraction = ? WHERE id = ? AND state = 'running';");
    u.Bind(1, fraction).Bind(2, id);
    return u.Run();
  });
}

Status Store::CancelIfQueued(int64_t id, bool* cancelled) {
  *cancelled = false;
  return Write([&]() {
    Stmt u(writer_,
           "UPDATE jobs SET state = 'cancelled', finished_at = ? WHERE id = ? AND "
           "(state = 'queued' OR (result_job_id IS NOT NULL AND state = 'running'));");
    u.Bind(1, FormatTime(NowMs())).Bind(2, id);
    Status s = u.Run();
    *cancelled = sqlite3_changes(writer_) > 0;
    return s;
  });
}

Status Store::FinishFailed(int64_t id, const v1::RunError& error, double fraction) {
  return Write([&]() {
    Stmt u(writer_,
           "UPDATE jobs SET state = 'failed', finished_at = ?, fraction = ?, error_code = ?, "
           "error_message = ?, error_step = ?, error_particle = ?, error_quantity = ? "
           "WHERE id = ?;");
    u.Bind(1, FormatTime(NowMs())).Bind(2, fraction).Bind(3, error.code());
    u.Bind(4, error.message()).Bind(5, error.step()).Bind(6, error.particle());
    u.Bind(7, error.quantity()).Bind(8, id);
    return u.Run();
  });
}

Status Store::FinishCancelled(int64_t id, double fraction) {
  return Write([&]() {
    Stmt u(writer_,
           "UPDATE jobs SET state = 'cancelled', finished_at = ?, fraction = ? WHERE id = ?;");
    u.Bind(1, FormatTime(NowMs())).Bind(2, fraction).Bind(3, id);
    return u.Run();
  });
}

}  // namespace segfill::server
