#include "server/process_executor.h"

#include <fcntl.h>
#include <google/protobuf/util/json_util.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <thread>

#include "server/log.h"
#include "server/runner_files.h"

namespace segfill::server {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr auto kPoll = std::chrono::milliseconds(50);
constexpr auto kOrphanWait = std::chrono::seconds(30);  // a checkpoint of a large bed
constexpr int kExternalDeathsAllowed = 1;               // requeues after outside kills

std::string SignalName(int sig) {
  const char* abbrev = sigabbrev_np(sig);
  return abbrev ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
}

bool WriteText(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out.flush()) return false;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  return !ec;
}

int ReadCount(const fs::path& path) {
  const std::string text = ReadTextFile(path);
  return text.empty() ? 0 : std::atoi(text.c_str());
}

// The process pid is still there and runs in dir (a job's child).
bool IsRunIn(pid_t pid, const fs::path& dir) {
  std::error_code ec;
  const fs::path cwd = fs::read_symlink("/proc/" + std::to_string(pid) + "/cwd", ec);
  return !ec && fs::equivalent(cwd, dir, ec);
}

std::string Gib(int64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f GiB", static_cast<double>(bytes) / (1 << 30));
  return text;
}

}  // namespace

ProcessExecutor::ProcessExecutor(EnginePort* engine, ProcessOptions options)
    : engine_(engine), options_(std::move(options)) {
  std::error_code ec;
  if (options_.runner.empty()) options_.runner = fs::read_symlink("/proc/self/exe", ec);
}

fs::path ProcessExecutor::JobDir(int64_t job_id) const {
  return options_.jobs_dir / ("job-" + std::to_string(job_id));
}

ChildLimits ProcessExecutor::LimitsFor(const v1::Scene& scene, int threads) const {
  // the scene was admitted at submit; here only its needs count
  AdmissionLimits unlimited;
  unlimited.max_particles = unlimited.max_steps = unlimited.max_memory_bytes =
      unlimited.max_output_files = std::numeric_limits<int64_t>::max();
  unlimited.max_simulated_time = unlimited.max_particle_steps = 1e300;
  ResourceNeeds needs;
  (void)engine_->Admit(scene, unlimited, &needs);
  const ProcessOptions& o = options_;
  auto clamp = [](double v) { return static_cast<int64_t>(std::min(v, 4e18)); };
  ChildLimits l;
  l.address_space_bytes = clamp(static_cast<double>(o.address_space_base) +
                                o.address_space_factor * static_cast<double>(needs.memory_bytes) +
                                static_cast<double>(std::max(1, threads)) * (128 << 20));
  l.cpu_seconds =
      clamp(o.cpu_base_s + needs.estimate.particle_steps / std::max(1.0, o.slowest_throughput));
  l.file_size_bytes = clamp(static_cast<double>(o.file_size_base) +
                            o.file_size_factor * static_cast<double>(needs.largest_file_bytes));
  l.open_files = o.open_files;
  return l;
}

pid_t ProcessExecutor::Spawn(int64_t job_id, const std::vector<std::string>& argv,
                             const ChildLimits& limits, std::string* error) const {
  const fs::path dir = JobDir(job_id);
  const std::string log = (dir / "run.log").string();
  const std::string dir_text = dir.string();
  std::vector<std::string> args = argv;
  std::vector<char*> c_args;
  for (auto& a : args) c_args.push_back(a.data());
  c_args.push_back(nullptr);
  const pid_t parent = getpid();
  const rlimit as{static_cast<rlim_t>(limits.address_space_bytes),
                  static_cast<rlim_t>(limits.address_space_bytes)};
  // the soft CPU limit sends SIGXCPU, the hard one a second later SIGKILL
  const rlimit cpu{static_cast<rlim_t>(limits.cpu_seconds),
                   static_cast<rlim_t>(limits.cpu_seconds + 1)};
  const rlimit fsize{static_cast<rlim_t>(limits.file_size_bytes),
                     static_cast<rlim_t>(limits.file_size_bytes)};
  const rlimit nofile{static_cast<rlim_t>(limits.open_files),
                      static_cast<rlim_t>(limits.open_files)};
  const pid_t pid = fork();
  if (pid < 0) {
    *error = std::string("fork: ") + std::strerror(errno);
    return -1;
  }
  if (pid == 0) {
    // the child: only async-signal-safe calls until exec
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(126);  // the daemon died before the line above
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);  // serve blocks SIGTERM in every thread
    for (int sig : {SIGTERM, SIGINT, SIGHUP, SIGPIPE, SIGXCPU, SIGXFSZ}) signal(sig, SIG_DFL);
    if (chdir(dir_text.c_str()) != 0) _exit(126);
    const int in = open("/dev/null", O_RDONLY);
    const int out = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
    if (in < 0 || out < 0) _exit(126);
    dup2(in, STDIN_FILENO);
    dup2(out, STDOUT_FILENO);
    dup2(out, STDERR_FILENO);
    syscall(SYS_close_range, 3U, ~0U, 0U);  // the daemon's sockets, database and lock
    setrlimit(RLIMIT_AS, &as);
    setrlimit(RLIMIT_CPU, &cpu);
    setrlimit(RLIMIT_FSIZE, &fsize);
    setrlimit(RLIMIT_NOFILE, &nofile);
    execv(c_args[0], c_args.data());
    _exit(127);
  }
  return pid;
}

Execution ProcessExecutor::AfterSignal(const ClaimedJob& job, int sig, const ChildLimits& limits) {
  const fs::path dir = JobDir(job.job.id());
  const std::string died = "the run died by " + SignalName(sig);
  const std::string tail = "; " + LogTail(dir / "run.log");
  switch (sig) {
    case SIGXCPU:
      return FailedExecution("limit", "the run exceeded its CPU time limit of " +
                                          std::to_string(limits.cpu_seconds) + " s (" +
                                          SignalName(sig) + ")");
    case SIGXFSZ:
      return FailedExecution("limit", "the run exceeded its file size limit of " +
                                          Gib(limits.file_size_bytes) + " (" + SignalName(sig) +
                                          ")");
    case SIGSEGV:
    case SIGABRT:
    case SIGBUS:
    case SIGILL:
    case SIGFPE:
      return FailedExecution(
          "crash", died + " (address space limit " + Gib(limits.address_space_bytes) + ")" + tail);
    default:
      break;
  }
  const int deaths = ReadCount(dir / "signal_deaths") + 1;
  WriteText(dir / "signal_deaths", std::to_string(deaths) + "\n");
  if (deaths > kExternalDeathsAllowed) {
    return FailedExecution(
        "signal", died + ", the " + std::to_string(deaths) + "th time: not queued again" + tail);
  }
  Execution e = FailedExecution("signal", died + " (killed from outside)");
  e.retry = true;
  return e;
}

Execution ProcessExecutor::Run(const ClaimedJob& job, const RunControl& control) {
  const int64_t id = job.job.id();
  const fs::path dir = JobDir(id);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return FailedExecution("io", "cannot create " + dir.string() + ": " + ec.message());
  fs::remove(dir / "status.json", ec);
  // a resumed run keeps the snapshots it wrote before its checkpoint
  if (control.checkpoint_path.empty() || !fs::exists(control.checkpoint_path, ec))
    fs::remove_all(dir / "out", ec);
  google::protobuf::util::JsonPrintOptions json;
  json.preserve_proto_field_names = true;
  std::string scene;
  (void)google::protobuf::util::MessageToJsonString(job.scene, &scene, json);
  if (!WriteText(dir / "scene.json", scene))
    return FailedExecution("io", "cannot write " + (dir / "scene.json").string());

  char interval[32], status_interval[32];
  std::snprintf(interval, sizeof interval, "%g", options_.checkpoint_interval_s);
  std::snprintf(status_interval, sizeof status_interval, "%g", options_.status_interval_s);
  std::vector<std::string> argv = {options_.runner.string(),
                                   "run",
                                   "scene.json",
                                   "--out",
                                   "out",
                                   "--status",
                                   "status.json",
                                   "--status-interval",
                                   status_interval,
                                   "--threads",
                                   std::to_string(control.threads)};
  if (!control.checkpoint_path.empty()) {
    argv.insert(argv.end(), {"--checkpoint", fs::absolute(control.checkpoint_path).string(),
                             "--checkpoint-interval", interval});
  }
  const ChildLimits limits = LimitsFor(job.scene, control.threads);
  std::string error;
  const pid_t pid = Spawn(id, argv, limits, &error);
  if (pid < 0) return FailedExecution("io", "cannot start the run: " + error);
  WriteText(dir / "pid", std::to_string(pid) + "\n");

  bool stop_sent = false, cancelled = false;
  int wait_status = 0;
  int64_t last_step = -1;
  auto report_progress = [&] {
    const auto status = ReadRunnerStatus(dir / "status.json");
    if (!status || status->state() != RunnerStatus::RUNNING || !control.on_progress) return;
    if (status->progress().step() == last_step) return;
    last_step = status->progress().step();
    control.on_progress(ProgressFromStatus(status->progress()));
  };
  while (true) {
    const pid_t done = waitpid(pid, &wait_status, WNOHANG);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) {
      wait_status = 0;
      break;
    }
    if (control.cancel && control.cancel->load() && !cancelled) {
      cancelled = true;
      kill(pid, SIGKILL);  // nothing of a cancelled run is kept
    } else if (control.checkpoint_request && control.checkpoint_request->load() && !stop_sent) {
      stop_sent = true;
      kill(pid, SIGTERM);  // the runner checkpoints and stops
    }
    report_progress();
    std::this_thread::sleep_for(kPoll);
  }
  fs::remove(dir / "pid", ec);
  if (cancelled) return CancelledExecution();
  const auto status = ReadRunnerStatus(dir / "status.json");
  // a SIGTERM the daemon sent for shutdown may land before the runner
  // installs its handler: a stop, not a death
  if (WIFSIGNALED(wait_status) && stop_sent && WTERMSIG(wait_status) == SIGTERM)
    return CancelledExecution();
  if (WIFSIGNALED(wait_status)) return AfterSignal(job, WTERMSIG(wait_status), limits);
  const int code = WIFEXITED(wait_status) ? WEXITSTATUS(wait_status) : -1;
  if (status && status->state() == RunnerStatus::COMPLETED && code == 0) {
    return CollectRunnerOutput(job, *status, dir / "out", "runner");
  }
  if (status && status->state() == RunnerStatus::STOPPED)
    return CancelledExecution();  // for shutdown
  if (status && status->state() == RunnerStatus::FAILED && status->has_error()) {
    Execution e;
    e.run.status = RunStatus::kFailed;
    e.run.error = status->error();
    return e;
  }
  return FailedExecution("runner", "the run exited with code " + std::to_string(code) +
                                       " without a result; " + LogTail(dir / "run.log"));
}

void ProcessExecutor::Cleanup(int64_t job_id) {
  // scene.json, status.json and run.log stay for the record; the run's files
  // are in results/
  std::error_code ec;
  fs::remove_all(JobDir(job_id) / "out", ec);
  fs::remove(JobDir(job_id) / "signal_deaths", ec);
}

void ProcessExecutor::Recover() {
  std::error_code ec;
  if (!fs::is_directory(options_.jobs_dir, ec)) return;
  for (const auto& entry : fs::directory_iterator(options_.jobs_dir, ec)) {
    const fs::path pid_file = entry.path() / "pid";
    const std::string text = ReadTextFile(pid_file);
    if (text.empty()) continue;
    const pid_t pid = static_cast<pid_t>(std::atoll(text.c_str()));
    if (pid > 0 && IsRunIn(pid, entry.path())) {
      // its daemon died: the child got SIGTERM from PR_SET_PDEATHSIG and is
      // writing its checkpoint; wait for it, then make sure it is gone
      LogWarning("a run of the previous daemon (pid " + std::to_string(pid) + ", " +
                 entry.path().filename().string() + ") is still stopping; waiting for it");
      kill(pid, SIGTERM);
      const auto until = Clock::now() + kOrphanWait;
      while (IsRunIn(pid, entry.path()) && Clock::now() < until) std::this_thread::sleep_for(kPoll);
      if (IsRunIn(pid, entry.path())) {
        LogWarning("stopping pid " + std::to_string(pid) + " with SIGKILL");
        kill(pid, SIGKILL);
        while (IsRunIn(pid, entry.path())) std::this_thread::sleep_for(kPoll);
      }
    }
    fs::remove(pid_file, ec);
  }
}

}  // namespace segfill::server
