#include "server/store.h"

#include <sqlite3.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "server/store_schema.h"

namespace segfill::server {
namespace {

constexpr int kBusyTimeoutMs = 10000;

int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// UTC, ISO 8601 with milliseconds: sorts as text, readable by sqlite's
// date functions.
std::string FormatTime(int64_t ms) {
  const std::time_t secs = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(ms % 1000));
  return buf;
}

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

Status SqlError(sqlite3* db, const std::string& what) {
  return Internal("database: " + what + ": " + sqlite3_errmsg(db));
}

// A prepared statement with 1-based binds and 0-based columns.
class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt_, nullptr) != SQLITE_OK) {
      error_ = SqlError(db, "prepare");
    }
  }
  ~Stmt() { sqlite3_finalize(stmt_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  const Status& status() const { return error_; }
  Stmt& Bind(int i, int64_t v) {
    sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  Stmt& Bind(int i, int v) { return Bind(i, static_cast<int64_t>(v)); }
  Stmt& Bind(int i, double v) {
    sqlite3_bind_double(stmt_, i, v);
    return *this;
  }
  Stmt& Bind(int i, const std::string& v) {
    sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& Bind(int i, const char* v) { return Bind(i, std::string(v)); }
  Stmt& BindBlob(int i, const std::string& v) {
    sqlite3_bind_blob(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& BindNull(int i) {
    sqlite3_bind_null(stmt_, i);
    return *this;
  }
  Stmt& BindOptional(int i, bool has, double v) { return has ? Bind(i, v) : BindNull(i); }
  Stmt& BindTextOrNull(int i, const std::string& v) { return v.empty() ? BindNull(i) : Bind(i, v); }

  // true while there is a row; errors end up in status()
  bool Step() {
    if (!error_.ok()) return false;
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc != SQLITE_DONE) error_ = SqlError(db_, "step");
    return false;
  }
  Status Run() {
    Step();
    return error_;
  }
  void Reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }

  bool IsNull(int c) const { return sqlite3_column_type(stmt_, c) == SQLITE_NULL; }
  int64_t Int(int c) const { return sqlite3_column_int64(stmt_, c); }
  double Double(int c) const { return sqlite3_column_double(stmt_, c); }
  std::string Text(int c) const {
    const auto* p = sqlite3_column_text(stmt_, c);
    return p ? std::string(reinterpret_cast<const char*>(p),
                           static_cast<size_t>(sqlite3_column_bytes(stmt_, c)))
             : std::string();
  }
  std::string Blob(int c) const {
    const void* p = sqlite3_column_blob(stmt_, c);
    return p ? std::string(static_cast<const char*>(p),
                           static_cast<size_t>(sqlite3_column_bytes(stmt_, c)))
             : std::string();
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  Status error_;
};

Status Exec(sqlite3* db, const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    Status s =
        Internal("database: " + std::string(err ? err : "error") + " in: " + sql.substr(0, 60));
    sqlite3_free(err);
    return s;
  }
  return OkStatus();
}

Status OpenConnection(const std::filesystem::path& path, sqlite3** db) {
  if (sqlite3_open_v2(path.c_str(), db,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                      nullptr) != SQLITE_OK) {
    Status s = Internal("cannot open database " + path.string() + ": " +
                        (*db ? sqlite3_errmsg(*db) : "out of memory"));
    sqlite3_close(*db);
    *db = nullptr;
    return s;
  }
  sqlite3_busy_timeout(*db, kBusyTimeoutMs);
  // durable commits: a job accepted survives a crash and a power loss
  return Exec(*db, "PRAGMA foreign_keys = ON; PRAGMA synchronous = FULL;");
}

// A consistent copy of db's database at target (which must not exist).
Status VacuumInto(sqlite3* db, const std::filesystem::path& target) {
  Stmt q(db, "VACUUM INTO ?;");
  q.Bind(1, target.string());
  return q.Run();
}

Status Migrate(sqlite3* db) {
  const auto& migrations = Migrations();
  if (Status s = Exec(db, "BEGIN IMMEDIATE;"); !s.ok()) return s;
  int version = 0;
  {
    Stmt q(db, "PRAGMA user_version;");
    if (q.Step()) version = static_cast<int>(q.Int(0));
  }
  Status result;
  if (version > static_cast<int>(migrations.size())) {
    result = FailedPrecondition("database schema version " + std::to_string(version) +
                                " is newer than this segfilld knows (" +
                                std::to_string(migrations.size()) + ")");
  }
  for (size_t v = static_cast<size_t>(version); result.ok() && v < migrations.size(); ++v) {
    result = Exec(db, migrations[v]);
  }
  if (result.ok() && version < static_cast<int>(migrations.size())) {
    result = Exec(db, "PRAGMA user_version = " + std::to_string(migrations.size()) + ";");
  }
  if (!result.ok()) {
    Exec(db, "ROLLBACK;");
    return result;
  }
  return Exec(db, "COMMIT;");
}

const char* const kJobColumns =
    "id, name, owner, priority, state, scene_sha256, cache_key, engine_version, "
    "client_request_id, forced, submitted_at, started_at, finished_at, attempts, fraction, "
    "simulated_time, error_code, error_message, error_step, error_particle, error_quantity";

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
}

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

int StoreSchemaVersion() { return static_cast<int>(Migrations().size()); }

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

Status Store::Open(const std::filesystem::path& path, std::unique_ptr<Store>* out) {
  std::unique_ptr<Store> store(new Store());
  if (Status s = OpenConnection(path, &store->writer_); !s.ok()) return s;
  // WAL is a property of the file; synchronous stays FULL (durable commits)
  if (Status s = Exec(store->writer_, "PRAGMA journal_mode = WAL;"); !s.ok()) return s;
  if (Status s = Migrate(store->writer_); !s.ok()) return s;
  if (Status s = OpenConnection(path, &store->reader_); !s.ok()) return s;
  *out = std::move(store);
  return OkStatus();
}

Store::~Store() {
  sqlite3_close(reader_);
  sqlite3_close(writer_);
}

Status Store::Write(const std::function<Status()>& body) {
  std::lock_guard lock(write_mu_);
  if (Status s = Exec(writer_, "BEGIN IMMEDIATE;"); !s.ok()) return s;
  Status s = body();
  if (!s.ok()) {
    Exec(writer_, "ROLLBACK;");
    return s;
  }
  return Exec(writer_, "COMMIT;");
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
  labels.Bind(1, id);
  while (labels.Step()) (*job->mutable_labels())[labels.Text(0)] = labels.Text(1);
  return labels.status();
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
  if (!job.force) {
    // a completed job first, then the newest queued or running one
    Stmt q(writer_,
           "SELECT id FROM jobs WHERE cache_key = ? AND state IN ('queued', 'running', "
           "'completed') ORDER BY state = 'completed' DESC, id DESC LIMIT 1;");
    q.Bind(1, job.cache_key);
    if (q.Step()) {
      out->cached = true;
      return ReadJobRow(writer_, q.Int(0), &out->job);
    }
    if (!q.status().ok()) return q.status();
  }
  const std::string now = FormatTime(NowMs());
  {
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
  {
    Stmt q(writer_,
           "INSERT INTO jobs (name, owner, priority, state, scene_sha256, cache_key, "
           "engine_version, client_request_id, forced, submitted_at) "
           "VALUES (?, ?, ?, 'queued', ?, ?, ?, ?, ?, ?);");
    q.Bind(1, job.name).Bind(2, job.owner).Bind(3, job.priority).Bind(4, job.scene_sha256);
    q.Bind(5, job.cache_key).Bind(6, job.engine_version).BindTextOrNull(7, job.client_request_id);
    q.Bind(8, job.force ? 1 : 0).Bind(9, now);
    if (Status s = q.Run(); !s.ok()) return s;
  }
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
    labels.Reset();
    labels.Bind(1, job.id());
    while (labels.Step()) (*job.mutable_labels())[labels.Text(0)] = labels.Text(1);
    if (!labels.status().ok()) return labels.status();
  }
  return q.status();
}

Status Store::CountByState(std::map<v1::JobState, int64_t>* counts) {
  std::lock_guard lock(read_mu_);
  Stmt q(reader_, "SELECT state, count(*) FROM jobs GROUP BY state;");
  counts->clear();
  while (q.Step()) (*counts)[StateFromName(q.Text(0))] = q.Int(1);
  return q.status();
}

Status Store::ClaimNext(std::optional<ClaimedJob>* claimed) {
  claimed->reset();
  return Write([&]() {
    Stmt q(writer_,
           "SELECT id FROM jobs WHERE state = 'queued' ORDER BY EXISTS (SELECT 1 FROM slurm_jobs s "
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
    Status s = Exec(writer_, "UPDATE jobs SET state = 'queued' WHERE state = 'running';");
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
           "state = 'queued';");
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

Status Store::FinishCompleted(int64_t id, const CompletedRun& run) {
  return Write([&]() {
    const v1::RunSummary& sum = run.summary;
    const v1::Segregation& seg = run.segregation;
    {
      Stmt u(writer_,
             "UPDATE jobs SET state = 'completed', finished_at = ?, fraction = 1, "
             "simulated_time = ? WHERE id = ?;");
      u.Bind(1, FormatTime(NowMs())).Bind(2, sum.simulated_time()).Bind(3, id);
      if (Status s = u.Run(); !s.ok()) return s;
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
             "segregation_index, rows_used) VALUES (?, ?, ?, ?, ?, ?, ?);");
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
  std::lock_guard lock(read_mu_);
  Stmt q(reader_,
         "SELECT summary, segregation, bed_sha256, bed_file, bed_particles FROM results "
         "WHERE job_id = ?;");
  q.Bind(1, job_id);
  if (!q.Step()) return q.status().ok() ? Internal("result row missing") : q.status();
  result->Clear();
  result->set_job_id(job_id);
  if (!result->mutable_summary()->ParseFromString(q.Blob(0)) ||
      !result->mutable_segregation()->ParseFromString(q.Blob(1))) {
    return Internal("stored result does not parse");
  }
  result->set_bed_sha256(q.Text(2));
  result->set_bed_file(q.Text(3));
  result->set_bed_particles(q.Int(4));
  return OkStatus();
}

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

Status Store::IntegrityCheck(std::string* report) {
  std::lock_guard lock(read_mu_);
  Stmt q(reader_, "PRAGMA integrity_check;");
  if (q.Step()) *report = q.Text(0);
  return q.status();
}

Status Store::ReadPragma(const std::string& name, std::string* value) {
  std::lock_guard lock(write_mu_);
  Stmt q(writer_, "PRAGMA " + name + ";");
  if (q.Step()) *value = q.Text(0);
  return q.status();
}

Status Store::BackupFile(const std::filesystem::path& database,
                         const std::filesystem::path& target) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(database.c_str(), &db, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, nullptr) !=
      SQLITE_OK) {
    Status s = NotFound("cannot open database " + database.string() +
                        " read-only: " + (db ? sqlite3_errmsg(db) : "out of memory"));
    sqlite3_close(db);
    return s;
  }
  sqlite3_busy_timeout(db, kBusyTimeoutMs);
  const Status result = VacuumInto(db, target);
  sqlite3_close(db);
  return result;
}

Status Store::Backup(const std::filesystem::path& target) {
  std::lock_guard lock(read_mu_);
  return VacuumInto(reader_, target);
}

}  // namespace segfill::server
