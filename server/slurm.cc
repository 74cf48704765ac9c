#include "server/slurm.h"

#include <cctype>
#include <mutex>
#include <sstream>

#include "server/subprocess.h"

namespace segfill::server {
namespace {

using SystemClock = std::chrono::system_clock;

bool AllDigits(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  }
  return true;
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(s);
  while (std::getline(in, part, sep)) parts.push_back(part);
  if (!s.empty() && s.back() == sep) parts.emplace_back();
  return parts;
}

std::string Trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  size_t b = 0;
  while (b < s.size() && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  return s.substr(b);
}

// the first line of a command's error output, for messages
std::string FirstLine(const ProcessResult& r) {
  std::string text = Trim(r.err.empty() ? r.out : r.err);
  if (const auto nl = text.find('\n'); nl != std::string::npos) text.resize(nl);
  return text.empty() ? "exit " + std::to_string(r.exit_code) : text;
}

class SlurmCommands : public SlurmClient {
 public:
  SlurmCommands(double poll_interval_s, double timeout_s)
      : max_age_(std::chrono::duration_cast<SystemClock::duration>(
            std::chrono::duration<double>(0.9 * poll_interval_s))),
        timeout_s_(timeout_s) {}

  Status Submit(const SlurmSubmit& q, int64_t* slurm_job_id) override {
    std::vector<std::string> argv = {"sbatch",
                                     "--parsable",
                                     "--job-name=" + q.job_name,
                                     "--chdir=" + q.work_dir.string(),
                                     "--output=" + q.log.string(),
                                     "--open-mode=append",
                                     "--nodes=1",
                                     "--ntasks=1",
                                     "--cpus-per-task=" + std::to_string(q.resources.cpus_per_task),
                                     "--requeue"};
    const SlurmResources& r = q.resources;
    if (q.signal_seconds > 0) argv.push_back("--signal=B:TERM@" + std::to_string(q.signal_seconds));
    if (!r.partition.empty()) argv.push_back("--partition=" + r.partition);
    if (!r.account.empty()) argv.push_back("--account=" + r.account);
    if (!r.time_limit.empty()) argv.push_back("--time=" + r.time_limit);
    if (!r.mem.empty()) argv.push_back("--mem=" + r.mem);
    argv.push_back(q.script.string());
    const ProcessResult res = RunProcess(argv, timeout_s_);
    // --parsable prints "ID" or "ID;CLUSTER"
    const std::string id = Trim(res.out.substr(0, res.out.find(';')));
    if (res.exit_code != 0 || !AllDigits(id)) {
      // a controller that does not answer is worth waiting for; a refusal is not
      const std::string why = FirstLine(res);
      bool transient = res.timed_out || res.exit_code < 0;
      for (const char* word : {"contact", "temporarily", "timed out", "Socket", "refused"}) {
        transient = transient || why.find(word) != std::string::npos;
      }
      return {transient ? ErrorCode::kUnavailable : ErrorCode::kFailedPrecondition,
              "sbatch failed: " + why};
    }
    *slurm_job_id = std::stoll(id);
    std::lock_guard lock(mu_);
    refreshed_at_ = {};  // the next query sees the new job
    return OkStatus();
  }

  Status Cancel(int64_t slurm_job_id) override {
    const ProcessResult res = RunProcess({"scancel", std::to_string(slurm_job_id)}, timeout_s_);
    if (res.exit_code != 0) return {ErrorCode::kUnavailable, "scancel failed: " + FirstLine(res)};
    return OkStatus();
  }

  Status Query(int64_t slurm_job_id, SlurmJobInfo* info, bool* found,
               SystemClock::time_point* as_of) override {
    std::lock_guard lock(mu_);
    if (SystemClock::now() - refreshed_at_ > max_age_) {
      const SystemClock::time_point asked = SystemClock::now();
      // every state: ended jobs stay listed for MinJobAge (300 s by default)
      const ProcessResult res = RunProcess(
          {"squeue", "--noheader", "--me", "--states=all", "--format=%i|%T|%N|%r"}, timeout_s_);
      if (res.exit_code != 0) return {ErrorCode::kUnavailable, "squeue failed: " + FirstLine(res)};
      jobs_.clear();
      for (const std::string& line : Split(res.out, '\n')) {
        const auto f = Split(line, '|');
        if (f.size() < 4 || !AllDigits(Trim(f[0]))) continue;
        jobs_[std::stoll(Trim(f[0]))] = {Trim(f[1]), Trim(f[2]), Trim(f[3])};
      }
      refreshed_at_ = asked;
    }
    *as_of = refreshed_at_;
    if (auto it = jobs_.find(slurm_job_id); it != jobs_.end()) {
      *info = it->second;
      *found = true;
      return OkStatus();
    }
    // gone from squeue: accounting, when the cluster has it, knows how it ended
    const ProcessResult acct =
        RunProcess({"sacct", "--noheader", "--parsable2", "--allocations",
                    "--jobs=" + std::to_string(slurm_job_id), "--format=State,NodeList"},
                   timeout_s_);
    const auto f = Split(Trim(acct.out), '|');
    *found = acct.exit_code == 0 && f.size() >= 2 && !Trim(f[0]).empty();
    if (*found) {
      // "CANCELLED by 0" -> CANCELLED
      *info = {Trim(f[0]).substr(0, Trim(f[0]).find(' ')), Trim(f[1]), "from sacct"};
      jobs_[slurm_job_id] = *info;
    }
    return OkStatus();
  }

 private:
  const SystemClock::duration max_age_;
  const double timeout_s_;
  std::mutex mu_;  // one squeue at a time; the others wait for its answer
  SystemClock::time_point refreshed_at_{};
  std::map<int64_t, SlurmJobInfo> jobs_;
};

}  // namespace

const std::vector<std::string>& SlurmLabelKeys() {
  static const std::vector<std::string> kKeys = {"slurm.partition", "slurm.account", "slurm.time",
                                                 "slurm.cpus-per-task", "slurm.mem"};
  return kKeys;
}

std::string CheckTimeLimit(const std::string& text) {
  // MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS (Slurm's --time)
  const std::string bad =
      "not a Slurm time limit (MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS): \"" + text + "\"";
  std::string rest = text;
  if (const auto dash = text.find('-'); dash != std::string::npos) {
    if (!AllDigits(text.substr(0, dash))) return bad;
    rest = text.substr(dash + 1);
  }
  const auto parts = Split(rest, ':');
  if (parts.empty() || parts.size() > 3) return bad;
  for (const auto& p : parts) {
    if (!AllDigits(p)) return bad;
  }
  for (size_t k = 1; k < parts.size(); ++k) {
    if (std::stoi(parts[k]) >= 60) return bad;
  }
  if (rest != text && std::stoi(parts[0]) >= 24) return bad;  // D-HH...
  return "";
}

std::string CheckMemory(const std::string& text) {
  std::string digits = text;
  if (!digits.empty() && std::string("KMGT").find(digits.back()) != std::string::npos) {
    digits.pop_back();
  }
  if (!AllDigits(digits) || std::stoll(digits) == 0) {
    return "not a Slurm memory size (a positive integer, optionally K, M, G or T): \"" + text +
           "\"";
  }
  return "";
}

std::string CheckSlurmName(const std::string& text) {
  for (char c : text) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') {
      return "only letters, digits, '_', '-' and '.': \"" + text + "\"";
    }
  }
  return text.empty() ? "must not be empty" : "";
}

std::vector<FieldError> CheckSlurmLabels(const std::map<std::string, std::string>& labels,
                                         const std::string& prefix) {
  std::vector<FieldError> issues;
  for (const auto& [key, value] : labels) {
    if (!key.starts_with("slurm.")) continue;
    const std::string field = prefix + "labels[" + key + "]";
    std::string why;
    if (key == "slurm.partition" || key == "slurm.account") {
      why = CheckSlurmName(value);
    } else if (key == "slurm.time") {
      why = CheckTimeLimit(value);
    } else if (key == "slurm.mem") {
      why = CheckMemory(value);
    } else if (key == "slurm.cpus-per-task") {
      if (!AllDigits(value) || value.size() > 4 || std::stoi(value) < 1) {
        why = "a whole number of CPUs >= 1: \"" + value + "\"";
      }
    } else {
      why =
          "unknown Slurm option; known: slurm.partition, slurm.account, slurm.time, "
          "slurm.cpus-per-task, slurm.mem";
    }
    if (!why.empty()) issues.push_back({field, why});
  }
  return issues;
}

SlurmResources ResourcesFor(const SlurmResources& base,
                            const std::map<std::string, std::string>& labels) {
  SlurmResources r = base;
  auto get = [&](const char* key, std::string* out) {
    if (auto it = labels.find(key); it != labels.end()) *out = it->second;
  };
  get("slurm.partition", &r.partition);
  get("slurm.account", &r.account);
  get("slurm.time", &r.time_limit);
  get("slurm.mem", &r.mem);
  if (auto it = labels.find("slurm.cpus-per-task"); it != labels.end()) {
    r.cpus_per_task = std::stoi(it->second);
  }
  return r;
}

bool IsSlurmEndState(const std::string& state) {
  static const std::vector<std::string> kEnd = {
      "COMPLETED", "FAILED",   "TIMEOUT",   "CANCELLED", "NODE_FAIL",   "OUT_OF_MEMORY",
      "BOOT_FAIL", "DEADLINE", "PREEMPTED", "REVOKED",   "SPECIAL_EXIT"};
  for (const auto& s : kEnd) {
    if (state == s) return true;
  }
  return false;
}

std::unique_ptr<SlurmClient> MakeSlurmCommands(double poll_interval_s, double command_timeout_s) {
  return std::make_unique<SlurmCommands>(poll_interval_s, command_timeout_s);
}

}  // namespace segfill::server
