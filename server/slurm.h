// Slurm as the slurm executor sees it: the settings, per-job resource
// overrides (labels slurm.*), and a client for sbatch, squeue, scancel and
// sacct. The client is an interface so that the executor's decisions can be
// tested against a scripted cluster; MakeSlurmCommands() is the real one.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "server/status.h"

namespace segfill::server {

// What every Slurm job asks for; a job's labels may override each.
struct SlurmResources {
  std::string partition;   // empty = the cluster's default partition
  std::string account;     // empty = the user's default account
  std::string time_limit;  // Slurm's format (MM, HH:MM:SS, D-HH:MM, ...); empty = partition's
  int cpus_per_task = 1;   // the runner's engine threads
  std::string mem;         // e.g. 2G, 500M; empty = the cluster's default
};

// Settings of `segfilld serve --executor slurm` (serve --slurm-*).
struct SlurmOptions {
  SlurmResources resources;
  std::filesystem::path shared_dir;  // seen by the daemon and every node; default DATA_DIR/slurm
  std::string runner;                // segfilld on the nodes; default this binary
  int signal_seconds = 120;          // SIGTERM this long before the time limit (--signal)
  double poll_interval_s = 2.0;      // wall s between looks at the files and at squeue
  int max_resubmits = 3;             // new Slurm jobs for one job after ones that ended early
  double command_timeout_s = 60.0;   // for one sbatch/squeue/scancel call
};

// The label keys that override SlurmResources, e.g. slurm.time = 02:00:00.
const std::vector<std::string>& SlurmLabelKeys();
// Problems with the slurm.* labels, as "labels[slurm.time]" field errors.
std::vector<FieldError> CheckSlurmLabels(const std::map<std::string, std::string>& labels,
                                         const std::string& prefix);
// Empty when valid, else why (the same checks config and labels get).
std::string CheckTimeLimit(const std::string& text);
std::string CheckMemory(const std::string& text);
std::string CheckSlurmName(const std::string& text);
// The options' resources with a job's label overrides applied (labels checked).
SlurmResources ResourcesFor(const SlurmResources& base,
                            const std::map<std::string, std::string>& labels);

struct SlurmSubmit {
  std::string job_name;
  std::filesystem::path work_dir;  // --chdir
  std::filesystem::path script;
  std::filesystem::path log;  // --output (may contain %j)
  SlurmResources resources;
  int signal_seconds = 0;
};

struct SlurmJobInfo {
  std::string state;   // PENDING, RUNNING, COMPLETED, FAILED, TIMEOUT, ...
  std::string node;    // NodeList; empty while pending
  std::string reason;  // Slurm's reason field
};

// Terminal Slurm job states: the job will not run again under this id.
bool IsSlurmEndState(const std::string& state);

class SlurmClient {
 public:
  virtual ~SlurmClient() = default;
  // UNAVAILABLE when Slurm did not answer (try again later), else why it refused.
  virtual Status Submit(const SlurmSubmit& request, int64_t* slurm_job_id) = 0;
  // scancel: the runner gets SIGTERM (checkpoints), then the job ends.
  virtual Status Cancel(int64_t slurm_job_id) = 0;
  // Slurm's view of the job. *found false when Slurm answered and no longer
  // knows the job; *as_of is when that answer was asked for (answers are
  // shared between jobs for about a poll interval).
  virtual Status Query(int64_t slurm_job_id, SlurmJobInfo* info, bool* found,
                       std::chrono::system_clock::time_point* as_of) = 0;
};

// sbatch, squeue (one call per poll interval for every job), scancel, and
// sacct for a job squeue no longer lists (when the cluster keeps accounting).
std::unique_ptr<SlurmClient> MakeSlurmCommands(double poll_interval_s, double command_timeout_s);

}  // namespace segfill::server
