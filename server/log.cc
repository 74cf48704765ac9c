#include "server/log.h"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <mutex>

namespace segfill::server {

std::string FormatLogLine(LogLevel level, int64_t job_id, const std::string& text, int64_t ms) {
  const std::time_t secs = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char when[32];
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%S", &tm);
  char millis[8];
  std::snprintf(millis, sizeof millis, ".%03dZ", static_cast<int>(ms % 1000));
  const char* name = level == LogLevel::kInfo      ? "info"
                     : level == LogLevel::kWarning ? "warning"
                                                   : "error";
  std::string line = std::string(when) + millis + " segfilld " + name;
  if (job_id > 0) line += " job " + std::to_string(job_id);
  return line + ": " + text;
}

void LogLine(LogLevel level, int64_t job_id, const std::string& text) {
  const int64_t ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                         std::chrono::system_clock::now().time_since_epoch())
                         .count();
  const std::string line = FormatLogLine(level, job_id, text, ms) + "\n";
  static std::mutex mutex;  // whole lines from concurrent threads
  std::lock_guard lock(mutex);
  std::fwrite(line.data(), 1, line.size(), stderr);
  std::fflush(stderr);
}

}  // namespace segfill::server
