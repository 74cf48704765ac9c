// The daemon's owner-only data dir and database, and its lock files: one
// daemon per data dir and per database, across processes.
#include "server/daemon_guard.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace segfill::server {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("segfill-guard-" + std::to_string(getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

unsigned ModeOf(const fs::path& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return 0xffff;
  return st.st_mode & 07777;
}

std::string Slurp(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Sets the umask for a test's life: the modes under test must not come from it.
class Umask {
 public:
  explicit Umask(mode_t mask) : old_(umask(mask)) {}
  ~Umask() { umask(old_); }

 private:
  mode_t old_;
};

TEST(DaemonGuard, NewDataDirIsOwnerOnly) {
  Umask mask(022);
  const fs::path root = FreshDir("dirs");
  const fs::path data = root / "a" / "b" / "data";
  ASSERT_TRUE(CreateOwnerOnlyDir(data).ok());
  EXPECT_EQ(ModeOf(data), 0700u);
  EXPECT_EQ(ModeOf(root / "a"), 0755u);  // parents as create_directories makes them

  const fs::path slash = root / "slash";
  ASSERT_TRUE(CreateOwnerOnlyDir(slash.string() + "/").ok());
  EXPECT_EQ(ModeOf(slash), 0700u);

  const fs::path existing = root / "existing";
  fs::create_directory(existing);
  fs::permissions(existing, fs::perms(0750));
  ASSERT_TRUE(CreateOwnerOnlyDir(existing).ok());
  EXPECT_EQ(ModeOf(existing), 0750u);  // an operator's choice stays

  std::ofstream(root / "file") << "x";
  EXPECT_FALSE(CreateOwnerOnlyDir(root / "file").ok());
}

TEST(DaemonGuard, NewDatabaseIsOwnerOnlyAndSoAreItsWalFiles) {
  Umask mask(022);
  const fs::path dir = FreshDir("db");
  const fs::path db = dir / "segfill.db";
  ASSERT_TRUE(CreateOwnerOnlyFile(db).ok());
  EXPECT_EQ(ModeOf(db), 0600u);
  EXPECT_EQ(fs::file_size(db), 0u);

  sqlite3* handle = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &handle), SQLITE_OK);
  ASSERT_EQ(
      sqlite3_exec(handle, "PRAGMA journal_mode=WAL; CREATE TABLE t (x); INSERT INTO t VALUES (1);",
                   nullptr, nullptr, nullptr),
      SQLITE_OK)
      << sqlite3_errmsg(handle);
  EXPECT_EQ(ModeOf(dir / "segfill.db-wal"), 0600u);
  EXPECT_EQ(ModeOf(dir / "segfill.db-shm"), 0600u);
  sqlite3_close(handle);

  const fs::path existing = dir / "existing.db";
  std::ofstream(existing) << "kept";
  fs::permissions(existing, fs::perms(0640));
  ASSERT_TRUE(CreateOwnerOnlyFile(existing).ok());
  EXPECT_EQ(ModeOf(existing), 0640u);
  EXPECT_EQ(Slurp(existing), "kept");

  EXPECT_FALSE(CreateOwnerOnlyFile(dir / "missing" / "x.db").ok());
}

TEST(DaemonGuard, LockHoldsThePidAndIsNotInherited) {
  const fs::path path = FreshDir("lock") / "segfilld.lock";
  DaemonLock lock;
  ASSERT_TRUE(DaemonLock::Acquire(path, &lock).ok());
  EXPECT_TRUE(lock.held());
  EXPECT_EQ(Slurp(path), std::to_string(getpid()) + "\n");
  EXPECT_EQ(ModeOf(path) & 077u, 0u);

  // a second descriptor in this process conflicts as well
  DaemonLock again;
  const Status s = DaemonLock::Acquire(path, &again);
  EXPECT_FALSE(s.ok());
  EXPECT_FALSE(again.held());
  EXPECT_NE(s.message().find("pid " + std::to_string(getpid())), std::string::npos) << s.message();

  // the descriptor is close-on-exec: job processes do not keep the lock
  int found = 0;
  for (const auto& entry : fs::directory_iterator("/proc/self/fd")) {
    std::error_code ec;
    if (fs::read_symlink(entry.path(), ec) != path) continue;
    const int fd = std::stoi(entry.path().filename().string());
    EXPECT_NE(fcntl(fd, F_GETFD) & FD_CLOEXEC, 0);
    ++found;
  }
  EXPECT_EQ(found, 1);

  DaemonLock moved = std::move(lock);
  EXPECT_TRUE(moved.held());
  EXPECT_FALSE(lock.held());  // NOLINT(bugprone-use-after-move)
  moved = DaemonLock();
  EXPECT_TRUE(DaemonLock::Acquire(path, &again).ok());
}

TEST(DaemonGuard, AnotherProcessHoldingTheLockIsNamedByPid) {
  const fs::path path = FreshDir("cross") / "segfilld.lock";
  int ready[2], go[2];
  ASSERT_EQ(pipe(ready), 0);
  ASSERT_EQ(pipe(go), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(ready[0]);
    close(go[1]);
    DaemonLock held;
    const char ok = DaemonLock::Acquire(path, &held).ok() ? 'y' : 'n';
    if (write(ready[1], &ok, 1) != 1) _exit(2);
    char c;
    while (read(go[0], &c, 1) > 0) {
    }
    _exit(0);
  }
  close(ready[1]);
  close(go[0]);
  char ok = 0;
  ASSERT_EQ(read(ready[0], &ok, 1), 1);
  ASSERT_EQ(ok, 'y');

  DaemonLock lock;
  const Status s = DaemonLock::Acquire(path, &lock);
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "another segfilld (pid " + std::to_string(child) + ") holds " +
                             path.string() + ": one daemon per database and data directory");
  EXPECT_EQ(Slurp(path), std::to_string(child) + "\n");

  close(go[1]);  // the child exits, and the kernel drops its lock
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  close(ready[0]);
  ASSERT_TRUE(DaemonLock::Acquire(path, &lock).ok());
  EXPECT_EQ(Slurp(path), std::to_string(getpid()) + "\n");  // the stale pid replaced
}

TEST(DaemonGuard, DataDirAndDatabaseAreLockedApart) {
  const fs::path dir = FreshDir("both");
  fs::create_directories(dir / "data");
  fs::create_directories(dir / "other");
  const fs::path db = dir / "segfill.db";
  EXPECT_EQ(DataDirLockPath(dir / "data"), dir / "data" / "segfilld.lock");
  EXPECT_EQ(DatabaseLockPath(db), dir / "segfill.db.lock");

  std::vector<DaemonLock> locks;
  ASSERT_TRUE(LockDataDirAndDatabase(dir / "data", db, &locks).ok());
  EXPECT_EQ(locks.size(), 2u);
  EXPECT_TRUE(fs::exists(dir / "data" / "segfilld.lock"));
  EXPECT_TRUE(fs::exists(dir / "segfill.db.lock"));

  // the same database from another data dir, and another database in the
  // same data dir: both refused
  std::vector<DaemonLock> second;
  Status s = LockDataDirAndDatabase(dir / "other", db, &second);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("segfill.db.lock"), std::string::npos) << s.message();
  s = LockDataDirAndDatabase(dir / "data", dir / "other.db", &second);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("segfilld.lock"), std::string::npos) << s.message();
  EXPECT_TRUE(second.empty());

  locks.clear();
  EXPECT_TRUE(LockDataDirAndDatabase(dir / "other", db, &second).ok());

  // one file under both names is locked once
  std::vector<DaemonLock> same;
  EXPECT_TRUE(LockDataDirAndDatabase(dir / "data", dir / "data" / "segfilld", &same).ok());
  EXPECT_EQ(same.size(), 1u);
}

}  // namespace
}  // namespace segfill::server
