// The Store's connections: opening and migrating the file, the write
// transaction, integrity checks and backups; the helpers its parts share.
#include "server/store.h"

#include <sqlite3.h>

#include <chrono>
#include <cstdio>
#include <ctime>

#include "server/store_internal.h"
#include "server/store_schema.h"

namespace segfill::server {
namespace store_internal {

int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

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

Status SqlError(sqlite3* db, const std::string& what) {
  return Internal("database: " + what + ": " + sqlite3_errmsg(db));
}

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

}  // namespace store_internal

using store_internal::Exec;
using store_internal::Stmt;

namespace {

constexpr int kBusyTimeoutMs = 10000;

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

}  // namespace

int StoreSchemaVersion() { return static_cast<int>(Migrations().size()); }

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
