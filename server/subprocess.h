// Runs a command (sbatch, squeue, ...) and collects what it printed. Safe in
// a threaded daemon: posix_spawn, no shell, the child gets default signal
// dispositions and an empty signal mask (serve blocks SIGTERM in every thread).
#pragma once

#include <string>
#include <vector>

namespace segfill::server {

struct ProcessResult {
  int exit_code = -1;  // 128 + signal when killed; -1 when it did not start
  bool timed_out = false;
  std::string out;
  std::string err;  // includes why it did not start
};

// argv[0] is looked up in PATH. Killed (SIGKILL) after timeout_s wall seconds.
ProcessResult RunProcess(const std::vector<std::string>& argv, double timeout_s);

// "sbatch --parsable x" for messages.
std::string CommandLine(const std::vector<std::string>& argv);

}  // namespace segfill::server
