// Running a real binary from a test: a shell command line with its output
// kept in scratch files, read back with its exit code.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace segfill::testing {

// A file's whole text ("" when it cannot be read).
inline std::string ReadWholeFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// What a command line did: its exit code (-1 when it did not exit), stdout
// and stderr.
struct ShellResult {
  int code = -1;
  std::string out;
  std::string err;
};

// Runs command in a shell, its stdout and stderr in scratch/stdout.txt and
// scratch/stderr.txt.
inline ShellResult RunShellCommand(const std::string& command,
                                   const std::filesystem::path& scratch) {
  const std::filesystem::path out = scratch / "stdout.txt";
  const std::filesystem::path err = scratch / "stderr.txt";
  const std::string shell = command + " >" + out.string() + " 2>" + err.string();
  const int status = std::system(shell.c_str());
  ShellResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadWholeFile(out);
  r.err = ReadWholeFile(err);
  return r;
}

}  // namespace segfill::testing
