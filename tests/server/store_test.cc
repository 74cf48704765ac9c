// The result database: migrations, pragmas, the queue order, cache and
// idempotency rules, and the tables a completed run fills.
#include "server/store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>

#include "server/sha256.h"

namespace segfill::server {
namespace {

namespace fs = std::filesystem;

fs::path TempDb(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("segfill-store-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path db = dir / (name + ".db");
  fs::remove(db);
  fs::remove(db.string() + "-wal");
  fs::remove(db.string() + "-shm");
  return db;
}

// one value of a query, as text, on a separate connection
std::string Query(const fs::path& db, const std::string& sql) {
  sqlite3* conn = nullptr;
  sqlite3_open(db.c_str(), &conn);
  sqlite3_stmt* stmt = nullptr;
  std::string out;
  if (sqlite3_prepare_v2(conn, sql.c_str(), -1, &stmt, nullptr) == SQLITE_OK &&
      sqlite3_step(stmt) == SQLITE_ROW && sqlite3_column_text(stmt, 0)) {
    out = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
  }
  sqlite3_finalize(stmt);
  sqlite3_close(conn);
  return out;
}

NewJob MakeJob(const std::string& scene_name, int priority = 0, const std::string& owner = "ann") {
  NewJob j;
  j.scene.set_name(scene_name);
  j.scene.mutable_container()->set_width(0.1);
  j.canonical_scene_json = "{\"name\":\"" + scene_name + "\"}";
  j.scene_sha256 = Sha256Hex(j.canonical_scene_json);
  j.engine_version = "test";
  j.cache_key = Sha256Hex(j.canonical_scene_json + "\ntest");
  j.name = scene_name;
  j.owner = owner;
  j.priority = priority;
  return j;
}

int64_t SubmitOne(Store* store, const NewJob& job, SubmitOutcome* outcome = nullptr) {
  std::vector<SubmitOutcome> out;
  EXPECT_TRUE(store->Submit({job}, &out).ok());
  if (outcome) *outcome = out.at(0);
  return out.at(0).job.id();
}

CompletedRun SampleRun() {
  CompletedRun run;
  run.summary.set_engine_version("test");
  run.summary.set_particles(10);
  run.summary.set_end_reason("at_rest");
  auto& seg = run.segregation;
  seg.set_x_sections(2);
  seg.set_z_sections(2);
  seg.set_normalization("row");
  for (int c = 0; c < 2; ++c) {
    auto* k = seg.add_classes();
    k->set_d_low(0.004 * c);
    k->set_d_high(0.004 * (c + 1));
    k->set_count(5);
    k->set_segregation_index(10.0 * (c + 1));
    for (int v : {1, 2, 1, 1}) k->add_counts(v);
    k->add_mean_concentration(40);
    k->add_mean_concentration(60);
  }
  auto* p = seg.add_percolation();
  p->set_i(1);
  p->set_j(2);
  p->set_first(1);
  p->set_last(2);
  p->set_a(0.25);
  p->set_points(2);
  run.bed_sha256 = "abc";
  run.bed_file = "beds/abc.csv";
  run.bed_particles = 10;
  return run;
}

TEST(Store, CreatesSchemaWithWalAndUserVersion) {
  const fs::path db = TempDb("schema");
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::Open(db, &store).ok());
  EXPECT_EQ(Query(db, "PRAGMA journal_mode;"), "wal");
  EXPECT_EQ(Query(db, "PRAGMA user_version;"), std::to_string(StoreSchemaVersion()));
  for (const char* table : {"jobs", "scenes", "results", "class_indices", "percolation_indices",
                            "maps", "labels", "mean_concentrations"}) {
    EXPECT_EQ(
        Query(db, std::string("SELECT name FROM sqlite_master WHERE name = '") + table + "';"),
        table);
  }
  store.reset();
  // reopening migrates nothing and keeps the data
  ASSERT_TRUE(Store::Open(db, &store).ok());
  EXPECT_EQ(Query(db, "PRAGMA user_version;"), std::to_string(StoreSchemaVersion()));
}

TEST(Store, RefusesANewerSchema) {
  const fs::path db = TempDb("newer");
  {
    std::unique_ptr<Store> store;
    ASSERT_TRUE(Store::Open(db, &store).ok());
  }
  Query(db, "PRAGMA user_version = 99;");
  std::unique_ptr<Store> store;
  const Status s = Store::Open(db, &store);
  EXPECT_EQ(s.code(), ErrorCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("newer"), std::string::npos) << s.message();
}

TEST(Store, ConnectionPragmas) {
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::Open(TempDb("pragmas"), &store).ok());
  std::string value;
  ASSERT_TRUE(store->ReadPragma("foreign_keys", &value).ok());
  EXPECT_EQ(value, "1");
  ASSERT_TRUE(store->ReadPragma("busy_timeout", &value).ok());
  EXPECT_EQ(value, "10000");
  ASSERT_TRUE(store->ReadPragma("synchronous", &value).ok());
  EXPECT_EQ(value, "2");  // FULL: a commit survives power loss
}

TEST(Store, ClaimsByPriorityThenAge) {
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::Open(TempDb("order"), &store).ok());
  const int64_t low_old = SubmitOne(store.get(), MakeJob("low-old", 0));
  const int64_t high = SubmitOne(store.get(), MakeJob("high", 5));
  const int64_t low_new = SubmitOne(store.get(), MakeJob("low-new", 0));
  std::vector<int64_t> order;
  for (int k = 0; k < 4; ++k) {
    std::optional<ClaimedJob> c;
    ASSERT_TRUE(store->ClaimNext(&c).ok());
    if (!c) break;
    EXPECT_EQ(c->job.state(), v1::JOB_STATE_RUNNING);
    EXPECT_EQ(c->scene.name(), c->job.name());
    order.push_back(c->job.id());
  }
  EXPECT_EQ(order, (std::vector<int64_t>{high, low_old, low_new}));
}

TEST(Store, CacheHitsSkipFailedAndCancelledAndForce) {
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::Open(TempDb("cache"), &store).ok());
  SubmitOutcome first, again, forced;
  const int64_t id = SubmitOne(store.get(), MakeJob("same"), &first);
  EXPECT_FALSE(first.cached);
  SubmitOne(store.get(), MakeJob("same"), &again);
  EXPECT_TRUE(again.cached);
  EXPECT_NE(again.job.id(), id) << "a submission of its own";
  EXPECT_EQ(again.job.result_job_id(), id) << "answered by the first job's run";
  NewJob f = MakeJob("same");
  f.force = true;
  SubmitOne(store.get(), f, &forced);
  EXPECT_FALSE(forced.cached);
  EXPECT_NE(forced.job.id(), id);

  // once both fail or are cancelled, nothing serves as cache
  v1::RunError error;
  error.set_code("diverged");
  ASSERT_TRUE(store->FinishFailed(id, error, 0.5).ok());
  bool cancelled = false;
  ASSERT_TRUE(store->CancelIfQueued(forced.job.id(), &cancelled).ok());
  EXPECT_TRUE(cancelled);
  SubmitOutcome fresh;
  SubmitOne(store.get(), MakeJob("same"), &fresh);
  EXPECT_FALSE(fresh.cached);
}

TEST(Store, ClientRequestIdIsIdempotentPerOwner) {
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::Open(TempDb("idem"), &store).ok());
  NewJob j = MakeJob("x");
  j.client_request_id = "req-1";
  j.force = true;
  SubmitOutcome a, b, c;
  SubmitOne(store.get(), j, &a);
  SubmitOne(store.get(), j, &b);
  EXPECT_TRUE(b.duplicate_request);
  EXPECT_EQ(a.job.id(), b.job.id());
  j.owner = "bob";
  SubmitOne(store.get(), j, &c);
  EXPECT_FALSE(c.duplicate_request);
  EXPECT_NE(c.job.id(), a.job.id());
}

TEST(Store, CompletedRunFillsTheTablesAndResult) {
  const fs::path db = TempDb("result");
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::Open(db, &store).ok());
  const int64_t id = SubmitOne(store.get(), MakeJob("r"));
  v1::Result result;
  EXPECT_EQ(store->GetResult(id, &result).code(), ErrorCode::kFailedPrecondition);
  EXPECT_EQ(store->GetResult(id + 100, &result).code(), ErrorCode::kNotFound);
  std::optional<ClaimedJob> c;
  ASSERT_TRUE(store->ClaimNext(&c).ok());
  ASSERT_TRUE(store->FinishCompleted(id, SampleRun()).ok());
  ASSERT_TRUE(store->GetResult(id, &result).ok());
  EXPECT_EQ(result.segregation().SerializeAsString(), SampleRun().segregation.SerializeAsString());
  EXPECT_EQ(result.bed_file(), "beds/abc.csv");
  EXPECT_EQ(Query(db, "SELECT segregation_index FROM class_indices WHERE class_index = 2;"),
            "20.0");
  EXPECT_EQ(Query(db, "SELECT a FROM percolation_indices WHERE i = 1 AND j = 2;"), "0.25");
  EXPECT_EQ(Query(db, "SELECT count(*) FROM maps;"), "8");
  // C_1(x = 2, z = 1) with row normalisation: 100 * n(2,1) / (n(1,1) + n(2,1)) = 100 * 1 / 2
  EXPECT_EQ(Query(db,
                  "SELECT concentration FROM maps WHERE class_index = 1 AND x_section = 2 "
                  "AND z_section = 1;"),
            "50.0");
  EXPECT_EQ(Query(db, "SELECT state FROM jobs WHERE id = " + std::to_string(id) + ";"),
            "completed");
  std::string report;
  ASSERT_TRUE(store->IntegrityCheck(&report).ok());
  EXPECT_EQ(report, "ok");
}

// A run with output.energy_balance false has no energy balance: its
// results row holds NULL, not an error of 0 that would read as a perfect
// balance.
TEST(Store, ARunWithoutAnEnergyBalanceLeavesItsErrorNull) {
  const fs::path db = TempDb("energy");
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::Open(db, &store).ok());
  const int64_t balanced = SubmitOne(store.get(), MakeJob("balanced"));
  const int64_t unbalanced = SubmitOne(store.get(), MakeJob("unbalanced"));
  std::optional<ClaimedJob> c;
  ASSERT_TRUE(store->ClaimNext(&c).ok());
  ASSERT_TRUE(store->ClaimNext(&c).ok());
  CompletedRun with = SampleRun();
  with.summary.mutable_energy()->set_relative_error(0.25);
  ASSERT_TRUE(store->FinishCompleted(balanced, with).ok());
  ASSERT_TRUE(store->FinishCompleted(unbalanced, SampleRun()).ok());
  const auto error_of = [&](int64_t id) {
    return Query(db, "SELECT coalesce(energy_relative_error, 'null') FROM results WHERE job_id = " +
                         std::to_string(id) + ";");
  };
  EXPECT_EQ(error_of(balanced), "0.25");
  EXPECT_EQ(error_of(unbalanced), "null");
}

TEST(Store, ListFiltersAndPages) {
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::Open(TempDb("list"), &store).ok());
  for (int k = 0; k < 25; ++k) {
    NewJob j = MakeJob("job" + std::to_string(k), 0, k % 2 ? "ann" : "bob");
    j.labels["material"] = k % 3 ? "glass" : "alumina";
    SubmitOne(store.get(), j);
  }
  ListFilter f;
  f.page_size = 10;
  std::vector<v1::Job> jobs;
  int64_t next = 0;
  std::vector<int64_t> ids;
  do {
    f.before_id = next;
    ASSERT_TRUE(store->ListJobs(f, &jobs, &next).ok());
    for (auto& j : jobs) ids.push_back(j.id());
  } while (next != 0);
  ASSERT_EQ(ids.size(), 25u);
  EXPECT_TRUE(std::is_sorted(ids.rbegin(), ids.rend()));

  f = ListFilter();
  f.owner = "ann";
  f.labels["material"] = "alumina";
  ASSERT_TRUE(store->ListJobs(f, &jobs, &next).ok());
  // k odd and k % 3 == 0: 3, 9, 15, 21
  EXPECT_EQ(jobs.size(), 4u);
  for (const auto& j : jobs) EXPECT_EQ(j.labels().at("material"), "alumina");
  f = ListFilter();
  f.states = {v1::JOB_STATE_RUNNING};
  ASSERT_TRUE(store->ListJobs(f, &jobs, &next).ok());
  EXPECT_TRUE(jobs.empty());
}

TEST(Store, RequeueRunningAfterACrash) {
  const fs::path db = TempDb("requeue");
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::Open(db, &store).ok());
  const int64_t id = SubmitOne(store.get(), MakeJob("r"));
  std::optional<ClaimedJob> c;
  ASSERT_TRUE(store->ClaimNext(&c).ok());
  store.reset();
  ASSERT_TRUE(Store::Open(db, &store).ok());
  int64_t n = 0;
  ASSERT_TRUE(store->RequeueRunning(&n).ok());
  EXPECT_EQ(n, 1);
  ASSERT_TRUE(store->ClaimNext(&c).ok());
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->job.id(), id);
  EXPECT_EQ(c->job.attempts(), 2);
}

void ExpectIntactCopyWithOneJob(const fs::path& copy) {
  EXPECT_EQ(Query(copy, "SELECT count(*) FROM jobs;"), "1");
  EXPECT_EQ(Query(copy, "PRAGMA integrity_check;"), "ok");
}

TEST(Store, BackupIsAConsistentCopy) {
  const fs::path db = TempDb("live");
  const fs::path copy = TempDb("copy");
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::Open(db, &store).ok());
  SubmitOne(store.get(), MakeJob("b"));
  ASSERT_TRUE(store->Backup(copy).ok());
  ExpectIntactCopyWithOneJob(copy);
}

TEST(Store, BackupFromOutsideReadsOnlyAndCreatesNothing) {
  const fs::path db = TempDb("live-outside");
  const fs::path copy = TempDb("copy-outside");
  {
    std::unique_ptr<Store> store;
    ASSERT_TRUE(Store::Open(db, &store).ok());
    SubmitOne(store.get(), MakeJob("c"));
    // the daemon keeps its store open while the backup runs
    ASSERT_TRUE(Store::BackupFile(db, copy).ok());
  }
  ExpectIntactCopyWithOneJob(copy);
  // an existing target is never overwritten
  EXPECT_FALSE(Store::BackupFile(db, copy).ok());
  // a mistyped database path is an error, not a new empty database
  const fs::path missing = TempDb("missing");
  const Status s = Store::BackupFile(missing, TempDb("copy-missing"));
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(missing.string()), std::string::npos) << s.message();
  EXPECT_FALSE(fs::exists(missing));
}

TEST(Sha256, KnownDigests) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex(std::string(1000, 'a')),
            "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3");
}

TEST(Store, ACacheHitIsASubmissionThatFollowsItsRun) {
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::Open(TempDb("shared"), &store).ok());
  const int64_t run = SubmitOne(store.get(), MakeJob("shared", 0, "ann"));
  NewJob again = MakeJob("shared", 0, "bob");
  again.name = "bob's study";
  again.labels = {{"project", "thesis"}};
  again.client.set_command_line("segfill submit shared.json");
  SubmitOutcome hit;
  const int64_t bobs = SubmitOne(store.get(), again, &hit);
  EXPECT_TRUE(hit.cached);
  EXPECT_EQ(hit.job.result_job_id(), run);
  EXPECT_EQ(hit.job.owner(), "bob");
  EXPECT_EQ(hit.job.name(), "bob's study");
  EXPECT_EQ(hit.job.labels().at("project"), "thesis");
  EXPECT_EQ(hit.job.client().command_line(), "segfill submit shared.json");
  const int64_t carls = SubmitOne(store.get(), MakeJob("shared", 0, "carl"));
  // only the run is queued work
  std::optional<ClaimedJob> claimed;
  ASSERT_TRUE(store->ClaimNext(&claimed).ok());
  ASSERT_TRUE(claimed);
  EXPECT_EQ(claimed->job.id(), run);
  ASSERT_TRUE(store->ClaimNext(&claimed).ok());
  EXPECT_FALSE(claimed) << "a submission the cache answered never runs";
  v1::Job job;
  ASSERT_TRUE(store->GetJob(bobs, &job).ok());
  EXPECT_EQ(job.state(), v1::JOB_STATE_RUNNING) << "the trigger keeps it in step";
  // carl cancels his submission: the run goes on
  bool cancelled = false;
  ASSERT_TRUE(store->CancelIfQueued(carls, &cancelled).ok());
  EXPECT_TRUE(cancelled);
  CompletedRun result = SampleRun();
  result.run_host = "node7";
  ASSERT_TRUE(store->FinishCompleted(run, result).ok());
  ASSERT_TRUE(store->GetJob(bobs, &job).ok());
  EXPECT_EQ(job.state(), v1::JOB_STATE_COMPLETED);
  EXPECT_EQ(job.provenance().host(), "node7");
  EXPECT_GT(job.finished_at_ms(), 0);
  ASSERT_TRUE(store->GetJob(carls, &job).ok());
  EXPECT_EQ(job.state(), v1::JOB_STATE_CANCELLED);
  v1::Result r;
  ASSERT_TRUE(store->GetResult(bobs, &r).ok());
  EXPECT_EQ(r.job_id(), bobs);
  EXPECT_EQ(r.run_job_id(), run);
  EXPECT_FALSE(store->GetResult(carls, &r).ok());
  std::map<v1::JobState, int64_t> counts;
  ASSERT_TRUE(store->CountByState(&counts).ok());
  EXPECT_EQ(counts[v1::JOB_STATE_COMPLETED], 1) << "runs are counted, not submissions";
  // the label filter sees the submission
  ListFilter filter;
  filter.labels = {{"project", "thesis"}};
  std::vector<v1::Job> jobs;
  int64_t next = 0;
  ASSERT_TRUE(store->ListJobs(filter, &jobs, &next).ok());
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].id(), bobs);
}

TEST(Store, LabelsAndNoteChangeInOneWrite) {
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::Open(TempDb("update"), &store).ok());
  NewJob j = MakeJob("update");
  j.labels = {{"stage", "draft"}, {"drop", "me"}};
  const int64_t id = SubmitOne(store.get(), j);
  const std::string note = "seed 3 looks odd";
  ASSERT_TRUE(store->UpdateJob(id, {{"stage", "final"}, {"new", "1"}}, {"drop"}, &note).ok());
  v1::Job job;
  ASSERT_TRUE(store->GetJob(id, &job).ok());
  EXPECT_EQ(job.labels().size(), 2u);
  EXPECT_EQ(job.labels().at("stage"), "final");
  EXPECT_EQ(job.labels().at("new"), "1");
  EXPECT_EQ(job.note(), note);
  ASSERT_TRUE(store->UpdateJob(id, {}, {}, nullptr).ok());
  ASSERT_TRUE(store->GetJob(id, &job).ok());
  EXPECT_EQ(job.note(), note) << "no note given: unchanged";
  EXPECT_EQ(store->UpdateJob(999, {}, {}, nullptr).code(), ErrorCode::kNotFound);
}

TEST(Store, ArtifactsAndLowCountsAreStoredWithTheResult) {
  std::unique_ptr<Store> store;
  ASSERT_TRUE(Store::Open(TempDb("artifacts"), &store).ok());
  const int64_t id = SubmitOne(store.get(), MakeJob("artifacts"));
  CompletedRun run = SampleRun();
  run.segregation.mutable_classes(0)->set_low_count(true);
  for (const char* path : {"summary.json", "bed.csv"}) {
    v1::Artifact& a = run.artifacts.emplace_back();
    a.set_path(path);
    a.set_kind(path[0] == 'b' ? "bed" : "summary");
    a.set_size_bytes(10);
    a.set_sha256(std::string(64, 'a'));
    a.set_content_type("text/csv");
  }
  ASSERT_TRUE(store->FinishCompleted(id, run).ok());
  std::vector<v1::Artifact> artifacts;
  ASSERT_TRUE(store->ListArtifacts(id, &artifacts).ok());
  ASSERT_EQ(artifacts.size(), 2u);
  EXPECT_EQ(artifacts[0].path(), "bed.csv") << "sorted by path";
  std::string flags;
  ASSERT_TRUE(store->ReadPragma("user_version", &flags).ok());
  EXPECT_EQ(flags, std::to_string(StoreSchemaVersion()));
}

}  // namespace
}  // namespace segfill::server
