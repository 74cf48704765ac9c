// What segfilld does before it opens the database: an owner-only data dir
// and database file, and a lock that keeps a second daemon off both.
#pragma once

#include <filesystem>
#include <vector>

#include "server/status.h"

namespace segfill::server {

// Creates dir and its parents; dir itself, when new, gets mode 0700. An
// existing dir keeps its mode.
Status CreateOwnerOnlyDir(const std::filesystem::path& dir);

// When path does not exist, creates it empty with mode 0600, so that SQLite
// opens it as a new database (its -wal and -shm files take the same mode).
// An existing file keeps its mode.
Status CreateOwnerOnlyFile(const std::filesystem::path& path);

// An exclusive flock on a lock file, held for the object's life. The holder's
// pid is in the file; the file stays after release (a stale one is harmless:
// the kernel drops the lock when its holder dies).
class DaemonLock {
 public:
  DaemonLock() = default;
  DaemonLock(DaemonLock&& other) noexcept;
  DaemonLock& operator=(DaemonLock&& other) noexcept;
  DaemonLock(const DaemonLock&) = delete;
  DaemonLock& operator=(const DaemonLock&) = delete;
  ~DaemonLock();

  // Opens (creating, mode 0600) and locks path, then writes this process's
  // pid into it. Fails without waiting when another process holds it, naming
  // that process's pid.
  static Status Acquire(const std::filesystem::path& path, DaemonLock* out);

  bool held() const { return fd_ >= 0; }

 private:
  int fd_ = -1;  // O_CLOEXEC: job processes do not inherit the lock
};

// The lock file of a data dir (DATA_DIR/segfilld.lock) and of a database
// (DB.lock).
std::filesystem::path DataDirLockPath(const std::filesystem::path& data_dir);
std::filesystem::path DatabaseLockPath(const std::filesystem::path& db);

// Locks both: one daemon per data dir and per database.
Status LockDataDirAndDatabase(const std::filesystem::path& data_dir,
                              const std::filesystem::path& db, std::vector<DaemonLock>* locks);

}  // namespace segfill::server
