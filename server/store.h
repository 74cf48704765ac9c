// The result database: one SQLite file the lab can read with plain sqlite3
// (schema in docs/database.md). WAL journal, busy timeout, foreign keys on,
// schema versioned with PRAGMA user_version and migrated at open. Every write
// is one BEGIN IMMEDIATE transaction on the single writer connection; reads
// use a second connection and never wait for a writer.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "segfill/v1/result.pb.h"
#include "segfill/v1/scene.pb.h"
#include "segfill/v1/service.pb.h"
#include "server/status.h"

struct sqlite3;

namespace segfill::server {

// The schema version this build writes; older files are migrated at open.
int StoreSchemaVersion();

// Job states as stored in jobs.state (for people: 'queued', 'running', ...).
std::string StateName(v1::JobState state);
v1::JobState StateFromName(const std::string& name);
bool IsFinal(v1::JobState state);

// A job to insert, already validated.
struct NewJob {
  v1::Scene scene;
  std::string canonical_scene_json;
  std::string scene_sha256;
  std::string cache_key;
  std::string engine_version;
  std::string name;
  std::string owner;
  std::map<std::string, std::string> labels;
  int32_t priority = 0;
  std::string client_request_id;
  bool force = false;
  v1::ClientInfo client;
  // SHA-256 of the particles file the scene's particles came from; the job
  // whose bed has it becomes the parent
  std::string particles_sha256;
};

struct SubmitOutcome {
  v1::Job job;
  bool cached = false;             // an existing job with the same cache key
  bool duplicate_request = false;  // (owner, client_request_id) seen before
};

struct ListFilter {
  std::vector<v1::JobState> states;
  std::map<std::string, std::string> labels;
  std::string name;
  std::string owner;
  int page_size = 100;
  int64_t before_id = 0;  // 0 = from the newest
};

// The web page's jobs table (store_web.cc): filters, a sort column and an
// offset page, all in SQL.
struct WebJobQuery {
  std::vector<std::string> states;  // "queued", ...; empty = all
  std::string owner;
  std::string material;
  std::map<std::string, std::string> labels;  // key -> value; "" = the key set to anything
  // id, name, state, progress, material, particles, accuracy, owner, labels,
  // estimate, actual, submitted (unknown: id)
  std::string sort = "id";
  bool descending = true;
  int page = 0;  // 0-based
  int page_size = 50;
};

// One row of it; a submission the cache answered shows its run's numbers.
struct WebJobRow {
  int64_t id = 0;
  std::string name, state, owner, material, accuracy, submitted_at;
  int64_t result_job_id = 0;
  int64_t particles = -1;  // the run's, else the estimate's; -1 = unknown
  double fraction = 0.0;
  double estimate_wall_s = -1.0;  // -1 = unknown
  double actual_wall_s = -1.0;
  std::map<std::string, std::string> labels;
};

// The values the filters offer.
struct WebFacets {
  std::vector<std::string> owners, materials, label_keys;
};

// A job a worker took from the queue.
struct ClaimedJob {
  v1::Job job;
  v1::Scene scene;
};

// What a completed run stores.
struct CompletedRun {
  v1::RunSummary summary;
  v1::Segregation segregation;
  std::string bed_sha256;
  std::string bed_file;  // relative to the data dir
  int64_t bed_particles = 0;
  std::string run_host;                 // the host whose process ran it
  std::vector<v1::Artifact> artifacts;  // the files kept under ArtifactDir
};

// One Slurm job that ran (part of) a job: a row of slurm_jobs.
struct SlurmRecord {
  int64_t id = 0;  // slurm_jobs.id
  int64_t job_id = 0;
  int64_t slurm_job_id = 0;
  std::string state;  // Slurm's, as last seen; VANISHED when Slurm no longer knows it
  std::string node;
  std::string partition, account, time_limit, mem;  // as submitted; empty = default
  int cpus_per_task = 1;
  bool active = true;   // the daemon still follows it
  std::string outcome;  // when inactive: completed, failed, cancelled, resubmitted
  std::string reason;   // why it ended so
};

class Store {
 public:
  // Opens (creating if needed) and migrates the database.
  static Status Open(const std::filesystem::path& path, std::unique_ptr<Store>* out);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // Inserts the jobs in one transaction, in order. For each: a known
  // (owner, client_request_id) returns that job; unless force, a queued,
  // running or completed job with the same cache key answers it: the new
  // row is a submission of its own (name, labels, owner, client) whose
  // result_job_id names that job, and it follows that job's state.
  Status Submit(const std::vector<NewJob>& jobs, std::vector<SubmitOutcome>* out);

  Status GetJob(int64_t id, v1::Job* job);
  // Labels set (replaced) and removed, and the note when given, in one write.
  Status UpdateJob(int64_t id, const std::map<std::string, std::string>& set_labels,
                   const std::vector<std::string>& remove_labels, const std::string* note);
  // The files a completed run kept (artifacts table), sorted by path.
  Status ListArtifacts(int64_t run_job_id, std::vector<v1::Artifact>* artifacts);
  // The canonical scene JSON of a job.
  Status GetSceneJson(int64_t job_id, std::string* json);
  Status GetScene(int64_t job_id, v1::Scene* scene);
  // Newest first; *next_before_id is 0 on the last page.
  Status ListJobs(const ListFilter& filter, std::vector<v1::Job>* jobs, int64_t* next_before_id);
  Status CountByState(std::map<v1::JobState, int64_t>* counts);
  // The jobs table of the web page: one page of rows and the matching total.
  Status BrowseJobs(const WebJobQuery& query, std::vector<WebJobRow>* rows, int64_t* total);
  Status BrowseFacets(WebFacets* facets);

  // Takes the queued job of highest priority, then oldest, and marks it
  // running (attempts + 1); jobs whose Slurm job is still followed come
  // first (a restarted daemon re-attaches to them). nullopt when empty.
  Status ClaimNext(std::optional<ClaimedJob>* claimed);
  // Running jobs of a previous process go back to the queue (at start).
  Status RequeueRunning(int64_t* requeued);
  // A running job that stopped for shutdown goes back to the queue.
  Status Requeue(int64_t id, double fraction);

  // Cancels a queued job, or a submission the cache answered that has not
  // ended (its job runs on for the others); false otherwise.
  Status CancelIfQueued(int64_t id, bool* cancelled);
  Status FinishCompleted(int64_t id, const CompletedRun& run);
  Status FinishFailed(int64_t id, const v1::RunError& error, double fraction);
  Status FinishCancelled(int64_t id, double fraction);

  // FAILED_PRECONDITION unless the job completed.
  Status GetResult(int64_t job_id, v1::Result* result);

  // The estimate made at submission (estimates table); FinishCompleted adds
  // the actual steps and times to it.
  Status PutEstimate(int64_t job_id, const v1::JobEstimate& estimate);
  // false in *found when the job has none.
  Status GetEstimate(int64_t job_id, v1::JobEstimate* estimate, bool* found);
  // Median particle-steps per second of the last `limit` completed jobs that
  // ran on `threads` threads with a mean particle count per step within a
  // factor kSimilarJobSize of mean_particles, with the energy ledger on or
  // off as energy_balance says (a run without it, which has no energy
  // balance, runs faster: docs/model.md) (*jobs = how many; 0 leaves
  // *median at 0), and the mean over those jobs of their particles per step
  // (*jobs_mean_particles). The engine's throughput depends on the bed size
  // (per-step costs weigh on small beds, caches on large ones: the start
  // calibration, about 250 particles per step, ran at 8.0e6 particle-steps/s
  // on one thread, the paper-scale glass filling, 28,626 particles, at
  // 2.0e6; bench/RESULTS.md), so jobs of another size do not predict it.
  static constexpr double kSimilarJobSize = 3.0;
  Status RecentThroughput(int threads, double mean_particles, bool energy_balance, int limit,
                          double* median, int* jobs, double* jobs_mean_particles);
  Status PutCalibration(int threads, int64_t particles, double particle_steps_per_second,
                        double wall_time);

  // slurm_jobs: a new submission (*id set), its state as Slurm reports it,
  // and the end of the daemon following it (active = 0, outcome, reason).
  Status AddSlurmJob(SlurmRecord* record);
  Status UpdateSlurmState(int64_t id, const std::string& state, const std::string& node);
  Status EndSlurmJob(int64_t id, const std::string& state, const std::string& outcome,
                     const std::string& reason);
  // Every Slurm job of a job, oldest first.
  Status SlurmJobsOf(int64_t job_id, std::vector<SlurmRecord>* records);

  // "ok" when PRAGMA integrity_check passes, else its first message.
  Status IntegrityCheck(std::string* report);
  // A PRAGMA's value on the writer connection (diagnostics, tests).
  Status ReadPragma(const std::string& name, std::string* value);
  // A consistent copy of the live database (VACUUM INTO).
  Status Backup(const std::filesystem::path& target);
  // The same from outside the daemon: opens the database read-only (no
  // migration, nothing created: a missing database is an error) and copies it
  // while the daemon may keep writing.
  static Status BackupFile(const std::filesystem::path& database,
                           const std::filesystem::path& target);

 private:
  Store() = default;
  Status Write(const std::function<Status()>& body);
  Status ReadJobRow(sqlite3* db, int64_t id, v1::Job* job);
  Status SubmitOne(const NewJob& job, SubmitOutcome* out);

  std::mutex write_mu_;
  sqlite3* writer_ = nullptr;
  std::mutex read_mu_;
  sqlite3* reader_ = nullptr;
};

}  // namespace segfill::server
