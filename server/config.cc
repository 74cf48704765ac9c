#include "server/config.h"

#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <functional>
#include <vector>

#include "offline/cli.h"

namespace segfill::server {
namespace {

using Setter = std::function<bool(ServeConfig*, const std::string&)>;

template <typename T>
bool ParseNumber(const std::string& text, T* out) {
  if constexpr (std::is_floating_point_v<T>) {
    try {
      size_t used = 0;
      *out = static_cast<T>(std::stod(text, &used));
      return used == text.size();
    } catch (...) {
      return false;
    }
  } else {
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), *out);
    return ec == std::errc() && end == text.data() + text.size();
  }
}

// a number >= min into the field that at(config) returns
template <typename T, typename At>
Setter NumberAt(At at, T min) {
  return [=](ServeConfig* c, const std::string& v) {
    T x{};
    if (!ParseNumber(v, &x) || x < min) return false;
    at(c) = x;
    return true;
  };
}

template <typename T>
Setter Number(T CoreOptions::*field, T min) {
  return NumberAt([field](ServeConfig* c) -> T& { return c->core.*field; }, min);
}

template <typename T>
Setter LimitNumber(T Limits::*field, T min) {
  return NumberAt([field](ServeConfig* c) -> T& { return c->core.limits.*field; }, min);
}

template <typename T>
Setter RunLimitNumber(T AdmissionLimits::*field, T min) {
  return NumberAt([field](ServeConfig* c) -> T& { return c->core.limits.run.*field; }, min);
}

template <typename T>
Setter SlurmNumber(T SlurmOptions::*field, T min) {
  return NumberAt([field](ServeConfig* c) -> T& { return c->slurm.*field; }, min);
}

Setter Text(std::string ServeConfig::*field) {
  return [=](ServeConfig* c, const std::string& v) {
    c->*field = v;
    return true;
  };
}

// a slurm resource, empty allowed (the cluster's default), else checked
Setter SlurmText(std::string SlurmResources::*field, std::string (*check)(const std::string&)) {
  return [=](ServeConfig* c, const std::string& v) {
    if (!v.empty() && !check(v).empty()) return false;
    c->slurm.resources.*field = v;
    return true;
  };
}

// One flag of serve: its name (also the config file's key), value, help and
// what it sets.
struct ServeFlag {
  const char* name;
  const char* value_name;
  const char* help;
  Setter set;
};

const std::vector<ServeFlag>& Flags() {
  static const std::vector<ServeFlag> kFlags = {
      {"db", "PATH", "result database (default DATA_DIR/segfill.db)", Text(&ServeConfig::db)},
      {"data-dir", "DIR", "beds, checkpoints (default .segfill)", Text(&ServeConfig::data_dir)},
      {"listen", "ADDR", "default 127.0.0.1:50051; port 0 picks a free one",
       Text(&ServeConfig::listen)},
      {"workers", "N", "jobs run at once (default 1; 0 = queue only)",
       Number(&CoreOptions::workers, 0)},
      {"threads-per-job", "T", "engine threads per job (default 0 = cores / workers)",
       Number(&CoreOptions::threads_per_job, 0)},
      {"checkpoint-interval", "S", "wall seconds between checkpoints (default 30)",
       Number(&CoreOptions::checkpoint_interval_s, 0.0)},
      {"progress-interval", "S", "wall seconds between progress updates (default 0.5)",
       Number(&CoreOptions::progress_interval_s, 0.01)},
      {"calibrate", "0|1",
       "a short throughput run at start, for estimates before\nany job has run (default 1)",
       Number(&CoreOptions::calibrate, 0)},
      {"http", "ADDR:PORT",
       "serve the read-only web page and /api there (default\noff); off loopback needs TLS "
       "and --tokens as --listen",
       Text(&ServeConfig::http)},
      {"tls-cert", "FILE", "PEM certificate chain; required off loopback",
       Text(&ServeConfig::tls_cert)},
      {"tls-key", "FILE", "PEM private key; required off loopback", Text(&ServeConfig::tls_key)},
      {"tokens", "FILE",
       "\"TOKEN USER [admin]\" lines; required off loopback,\noptional on loopback (then every "
       "call needs a token)",
       Text(&ServeConfig::tokens)},
      {"max-particles", "N", "per job (default 2000000)",
       RunLimitNumber(&AdmissionLimits::max_particles, int64_t{1})},
      {"max-simulated-time", "S", "per job, feed and settling included (default 3600)",
       RunLimitNumber(&AdmissionLimits::max_simulated_time, 0.0)},
      {"max-steps", "N", "per job, simulated time / dt (default 1000000000)",
       RunLimitNumber(&AdmissionLimits::max_steps, int64_t{1})},
      {"max-particle-steps", "N", "per job (default 1e13)",
       RunLimitNumber(&AdmissionLimits::max_particle_steps, 1.0)},
      {"max-job-memory", "BYTES", "per job, the run's estimated peak (default 8589934592)",
       RunLimitNumber(&AdmissionLimits::max_memory_bytes, int64_t{1} << 20)},
      {"max-output-files", "N", "per job, snapshots included (default 10000)",
       RunLimitNumber(&AdmissionLimits::max_output_files, int64_t{4})},
      {"max-output-bytes", "BYTES", "per job, the files its run keeps (default 17179869184)",
       RunLimitNumber(&AdmissionLimits::max_output_bytes, int64_t{1} << 20)},
      {"max-message-bytes", "N", "largest request (default 67108864)",
       LimitNumber(&Limits::max_message_bytes, int64_t{1024})},
      {"max-batch-jobs", "N", "jobs per SubmitJobs call (default 10000)",
       LimitNumber(&Limits::max_batch_jobs, 1)},
      {"port-file", "FILE", "write the bound port here once serving",
       Text(&ServeConfig::port_file)},
      {"executor", "local|thread|slurm",
       "where jobs run: local (default), each job a child\nprocess under resource limits from "
       "its estimate\n(docs/operations.md); thread, in the worker thread\n(no isolation); slurm, "
       "as Slurm jobs, --workers\nof them at once (deploy/slurm/README.md)",
       [](ServeConfig* c, const std::string& v) {
         c->executor = v;
         return v == "local" || v == "thread" || v == "slurm";
       }},
      {"job-runner", "PATH", "the segfilld binary local children run (default: this)",
       [](ServeConfig* c, const std::string& v) {
         c->job_runner = v;
         return !v.empty();
       }},
      {"slurm-partition", "P", "sbatch --partition (default: the cluster's)",
       SlurmText(&SlurmResources::partition, &CheckSlurmName)},
      {"slurm-account", "A", "sbatch --account (default: the user's)",
       SlurmText(&SlurmResources::account, &CheckSlurmName)},
      {"slurm-time", "T", "sbatch --time, e.g. 04:00:00 (default: the partition's)",
       SlurmText(&SlurmResources::time_limit, &CheckTimeLimit)},
      {"slurm-cpus-per-task", "N", "sbatch --cpus-per-task = the job's threads (default 1)",
       NumberAt([](ServeConfig* c) -> int& { return c->slurm.resources.cpus_per_task; }, 1)},
      {"slurm-mem", "M", "sbatch --mem, e.g. 2G (default: the cluster's)",
       SlurmText(&SlurmResources::mem, &CheckMemory)},
      {"slurm-shared-dir", "DIR", "seen by the daemon and every node (default DATA_DIR/slurm)",
       [](ServeConfig* c, const std::string& v) {
         c->slurm.shared_dir = v;
         return !v.empty();
       }},
      {"slurm-runner", "PATH", "segfilld on the nodes (default: this binary)",
       [](ServeConfig* c, const std::string& v) {
         c->slurm.runner = v;
         return !v.empty();
       }},
      {"slurm-signal-seconds", "S",
       "SIGTERM (a checkpoint) S s before the time limit (default 120)",
       SlurmNumber(&SlurmOptions::signal_seconds, 0)},
      {"slurm-poll-interval", "S", "wall s between looks at the jobs' files and squeue (default 2)",
       SlurmNumber(&SlurmOptions::poll_interval_s, 0.05)},
      {"slurm-max-resubmits", "N",
       "new Slurm jobs after ones that ended without a result (default 3)",
       SlurmNumber(&SlurmOptions::max_resubmits, 0)},
      {"slurm-command-timeout", "S", "for one sbatch/squeue/scancel (default 60)",
       SlurmNumber(&SlurmOptions::command_timeout_s, 1.0)},
  };
  return kFlags;
}

const ServeFlag* FindFlag(const std::string& name) {
  for (const ServeFlag& f : Flags()) {
    if (name == f.name) return &f;
  }
  return nullptr;
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

Status Set(ServeConfig* config, const std::string& key, const std::string& value,
           const std::string& where) {
  const ServeFlag* flag = FindFlag(key);
  if (!flag) {
    std::vector<std::string> names;
    for (const ServeFlag& f : Flags()) names.emplace_back(f.name);
    const std::string near = cli::NearestName(key, names);
    return InvalidArgument(where + "unknown option " + key +
                           (near.empty() ? "" : "; did you mean " + near + "?"));
  }
  if (!flag->set(config, value)) {
    return InvalidArgument(where + "bad value for " + key + ": \"" + value + "\"");
  }
  return OkStatus();
}

Status ReadConfigFile(const std::string& path, ServeConfig* config) {
  std::ifstream in(path);
  if (!in) return InvalidArgument("cannot read config file " + path + ": " + std::strerror(errno));
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    line = Trim(line);
    if (line.empty()) continue;
    const auto eq = line.find('=');
    const std::string where = path + ":" + std::to_string(n) + ": ";
    if (eq == std::string::npos) return InvalidArgument(where + "expected key = value");
    if (Status s = Set(config, Trim(line.substr(0, eq)), Trim(line.substr(eq + 1)), where);
        !s.ok()) {
      return s;
    }
  }
  return OkStatus();
}

}  // namespace

cli::CommandSpec ServeSpec() {
  cli::CommandSpec spec{
      "serve",
      "[--config FILE] [options]",
      "Runs the filling service: a gRPC daemon with a job queue, N workers and one\n"
      "SQLite result database. Every option may also be set in the config file as\n"
      "\"name = value\" (flags win; of a flag given twice, the last). With --executor\n"
      "slurm, the labels slurm.partition, slurm.account, slurm.time,\n"
      "slurm.cpus-per-task and slurm.mem override the --slurm-* values per job.\n"
      "SIGTERM or SIGINT: running jobs checkpoint and go back to the queue, watch\n"
      "streams end, the daemon exits 0. After SIGKILL, a restart resumes them.",
      {{"config", "FILE", "\"name = value\" lines read before the flags"}},
      0,
      0};
  // a flag given twice takes its last value (a wrapper's flags after a unit's)
  for (const ServeFlag& f : Flags()) spec.options.push_back({f.name, f.value_name, f.help, true});
  return spec;
}

Status ParseServeArgs(int argc, char** argv, ServeConfig* config) {
  const std::vector<std::string> args(argv, argv + argc);
  cli::ParsedArgs parsed;
  std::string error;
  if (!cli::ParseArgs(args, ServeSpec(), &parsed, &error)) return InvalidArgument(error);
  if (parsed.Has("config")) {
    if (Status s = ReadConfigFile(parsed.Get("config"), config); !s.ok()) return s;
  }
  for (const auto& [key, values] : parsed.values) {
    if (key == "config") continue;
    if (Status s = Set(config, key, values.back(), ""); !s.ok()) return s;
  }
  if (config->db.empty()) config->db = config->data_dir + "/segfill.db";
  if (config->slurm.shared_dir.empty()) {
    config->slurm.shared_dir = std::filesystem::path(config->data_dir) / "slurm";
  }
  config->core.data_dir = config->data_dir;
  return OkStatus();
}

std::string ServeUsage() { return cli::Usage(ServeSpec(), "segfilld"); }

}  // namespace segfill::server
