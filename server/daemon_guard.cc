#include "server/daemon_guard.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <string>
#include <thread>

namespace segfill::server {
namespace {

namespace fs = std::filesystem;

std::string Errno() { return std::strerror(errno); }

// The pid a lock's holder wrote; empty while it has not yet written it.
std::string HolderPid(int fd) {
  char buf[32] = {};
  const ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
  if (n <= 0) return "";
  std::string pid(buf, static_cast<size_t>(n));
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  return pid;
}

}  // namespace

Status CreateOwnerOnlyDir(const fs::path& dir) {
  fs::path leaf = dir.lexically_normal();
  if (leaf.filename().empty() && leaf.has_parent_path()) leaf = leaf.parent_path();  // "x/data/"
  std::error_code ec;
  if (leaf.has_parent_path()) fs::create_directories(leaf.parent_path(), ec);
  if (ec) return FailedPrecondition("cannot create data dir " + dir.string() + ": " + ec.message());
  // mkdir with 0700, rather than chmod after the fact, leaves no moment in
  // which the new dir is open to others
  if (mkdir(leaf.c_str(), 0700) == 0) {
    if (chmod(leaf.c_str(), 0700) != 0) {  // a umask may have taken owner bits too
      return FailedPrecondition("cannot chmod 700 data dir " + dir.string() + ": " + Errno());
    }
    return OkStatus();
  }
  if (errno != EEXIST) {
    return FailedPrecondition("cannot create data dir " + dir.string() + ": " + Errno());
  }
  if (!fs::is_directory(leaf, ec)) {
    return FailedPrecondition("data dir " + dir.string() + " exists and is not a directory");
  }
  return OkStatus();
}

Status CreateOwnerOnlyFile(const fs::path& path) {
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) {
    if (errno == EEXIST) return OkStatus();
    return FailedPrecondition("cannot create database " + path.string() + ": " + Errno());
  }
  const bool ok = fchmod(fd, 0600) == 0;
  const std::string error = ok ? "" : Errno();
  close(fd);
  if (!ok) return FailedPrecondition("cannot chmod 600 database " + path.string() + ": " + error);
  return OkStatus();
}

DaemonLock::DaemonLock(DaemonLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }

DaemonLock& DaemonLock::operator=(DaemonLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) close(fd_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

DaemonLock::~DaemonLock() {
  if (fd_ >= 0) close(fd_);  // closing the last descriptor releases the flock
}

Status DaemonLock::Acquire(const fs::path& path, DaemonLock* out) {
  const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
  if (fd < 0) return FailedPrecondition("cannot open lock file " + path.string() + ": " + Errno());
  DaemonLock lock;
  lock.fd_ = fd;
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (errno != EWOULDBLOCK) {
      return FailedPrecondition("cannot lock " + path.string() + ": " + Errno());
    }
    // the holder writes its pid just after it takes the lock: give it a moment
    std::string pid = HolderPid(fd);
    for (int tries = 0; pid.empty() && tries < 20; ++tries) {
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
      pid = HolderPid(fd);
    }
    return FailedPrecondition("another segfilld (pid " + (pid.empty() ? "unknown" : pid) +
                              ") holds " + path.string() +
                              ": one daemon per database and data directory");
  }
  const std::string pid = std::to_string(getpid()) + "\n";
  if (ftruncate(fd, 0) != 0 ||
      pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    return FailedPrecondition("cannot write pid to lock file " + path.string() + ": " + Errno());
  }
  *out = std::move(lock);
  return OkStatus();
}

fs::path DataDirLockPath(const fs::path& data_dir) { return data_dir / "segfilld.lock"; }

fs::path DatabaseLockPath(const fs::path& db) {
  fs::path lock = db;
  lock += ".lock";
  return lock;
}

Status LockDataDirAndDatabase(const fs::path& data_dir, const fs::path& db,
                              std::vector<DaemonLock>* locks) {
  const fs::path dir_lock = DataDirLockPath(data_dir), db_lock = DatabaseLockPath(db);
  std::vector<DaemonLock> held(1);
  if (Status s = DaemonLock::Acquire(dir_lock, &held[0]); !s.ok()) return s;
  // flock conflicts between two descriptors of one process too: lock the
  // file once when both names lead to it (a --db named DATA_DIR/segfilld)
  std::error_code ec;
  if (!fs::equivalent(dir_lock, db_lock, ec)) {  // false also when db_lock is new
    held.emplace_back();
    if (Status s = DaemonLock::Acquire(db_lock, &held[1]); !s.ok()) return s;
  }
  *locks = std::move(held);
  return OkStatus();
}

}  // namespace segfill::server
