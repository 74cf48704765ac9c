// The daemon's log: one line per event on stderr,
//   2026-12-24T02:45:44.123Z segfilld info job 12: text
// with the UTC time (ISO 8601, ms), the level and the job where there is one.
#pragma once

#include <cstdint>
#include <string>

namespace segfill::server {

enum class LogLevel { kInfo, kWarning, kError };

// job_id 0: an event of the daemon, not of one job.
void LogLine(LogLevel level, int64_t job_id, const std::string& text);
// The line LogLine writes (without the newline) at Unix time ms.
std::string FormatLogLine(LogLevel level, int64_t job_id, const std::string& text, int64_t ms);

inline void LogInfo(int64_t job_id, const std::string& text) {
  LogLine(LogLevel::kInfo, job_id, text);
}
inline void LogWarning(int64_t job_id, const std::string& text) {
  LogLine(LogLevel::kWarning, job_id, text);
}
inline void LogError(int64_t job_id, const std::string& text) {
  LogLine(LogLevel::kError, job_id, text);
}
inline void LogInfo(const std::string& text) { LogInfo(0, text); }
inline void LogWarning(const std::string& text) { LogWarning(0, text); }
inline void LogError(const std::string& text) { LogError(0, text); }

}  // namespace segfill::server
