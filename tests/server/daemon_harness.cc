#include "daemon_harness.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "engine/scene_io.h"

namespace segfill::testing {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

int ExitCodeOf(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

}  // namespace

fs::path FreshDir(const std::string& name) {
  const char* tmp = std::getenv("TMPDIR");
  const fs::path dir =
      fs::path(tmp && *tmp ? tmp : "/tmp") / ("segfill-test-" + std::to_string(getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string GlassSceneHeadJson(const std::string& name, double width, double depth, double height) {
  std::ostringstream s;
  s.precision(17);
  s << R"({"name": ")" << name << R"(",
  "materials": [{"name": "glass", "density": 2500, "youngs_modulus": 1e7, "poisson_ratio": 0.25},
                {"name": "steel", "density": 7800, "youngs_modulus": 1e7, "poisson_ratio": 0.3}],
  "pairs": [{"material_a": "glass", "material_b": "glass", "restitution": 0.5,
             "sliding_friction": 0.3}],
  "wall_pairs": [{"particle_material": "glass", "wall_material": "steel", "restitution": 0.5,
                  "sliding_friction": 0.3}],
  "container": {"width": )"
    << width << R"(, "depth": )" << depth << R"(, "height": )" << height
    << R"(, "wall_material": "steel"},
  "particles": [)";
  return s.str();
}

std::string SmallSceneJson(double max_time, bool never_rest, int seed) {
  std::ostringstream s;
  s.precision(17);
  s << GlassSceneHeadJson("small", 0.1, 0.02, 0.1);
  for (int k = 0; k < 24; ++k) {
    s << (k ? ", " : "") << R"({"position": {"x": )" << 0.01 + 0.015 * (k % 6)
      << R"(, "y": 0.01, "z": )" << 0.01 + 0.015 * (k / 6) << R"(}, "diameter": )"
      << (k % 2 ? 0.012 : 0.004) << R"(, "material": "glass"})";
  }
  s << R"(],
  "numerics": {"seed": )"
    << seed << R"(, "end": {"max_time": )" << max_time
    << (never_rest ? R"(, "rest_kinetic_energy": 0)" : "") << "}}}";
  return s.str();
}

v1::Scene SmallScene(double max_time, bool never_rest, int seed) {
  v1::Scene scene;
  std::string error;
  if (!ParseSceneJson(SmallSceneJson(max_time, never_rest, seed), &scene, &error)) {
    std::fprintf(stderr, "SmallScene: %s\n", error.c_str());
    std::abort();
  }
  return scene;
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

Daemon::~Daemon() {
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
}

bool Daemon::Start(const std::vector<std::string>& extra) {
  const fs::path port_file = dir_ / "port";
  fs::remove(port_file);
  std::vector<std::string> args = {SEGFILLD_PATH,
                                   "serve",
                                   "--db",
                                   db().string(),
                                   "--data-dir",
                                   data_dir().string(),
                                   "--listen",
                                   "127.0.0.1:0",
                                   "--port-file",
                                   port_file.string(),
                                   "--threads-per-job",
                                   "1",
                                   "--progress-interval",
                                   "0.1"};
  args.insert(args.end(), extra.begin(), extra.end());
  const std::string log_path = (dir_ / "daemon.log").string();
  pid_ = fork();
  if (pid_ == 0) {
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  const auto start = Clock::now();
  while (Since(start) < 20.0) {
    if (fs::exists(port_file)) {
      port_ = std::stoi(ReadFile(port_file));
      return true;
    }
    if (!Running()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

bool Daemon::Running() {
  if (pid_ <= 0) return false;
  int status = 0;
  if (waitpid(pid_, &status, WNOHANG) == pid_) {
    exit_code_ = ExitCodeOf(status);
    pid_ = -1;
    return false;
  }
  return true;
}

void Daemon::Signal(int sig) {
  if (pid_ > 0) kill(pid_, sig);
}

int Daemon::Wait(double timeout_s) {
  const auto start = Clock::now();
  while (Running()) {
    if (Since(start) > timeout_s) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return exit_code_;
}

std::string Daemon::log() const { return ReadFile(dir_ / "daemon.log"); }

std::unique_ptr<v1::FillingService::Stub> Daemon::Stub() const {
  return v1::FillingService::NewStub(
      grpc::CreateChannel(address(), grpc::InsecureChannelCredentials()));
}

CommandResult RunCommand(const std::vector<std::string>& argv,
                         const std::map<std::string, std::string>& env, double timeout_s) {
  static int counter = 0;
  const fs::path dir = FreshDir("cmd-" + std::to_string(++counter));
  const std::string out_path = (dir / "out").string(), err_path = (dir / "err").string();
  const pid_t pid = fork();
  if (pid == 0) {
    const int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int null = open("/dev/null", O_RDONLY);
    dup2(null, STDIN_FILENO);
    dup2(out, STDOUT_FILENO);
    dup2(err, STDERR_FILENO);
    for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
    std::vector<std::string> copy = argv;
    std::vector<char*> args;
    for (auto& a : copy) args.push_back(a.data());
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  CommandResult result;
  const auto start = Clock::now();
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) != pid) {
    if (Since(start) > timeout_s) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  result.exit_code = ExitCodeOf(status);
  result.out = ReadFile(out_path);
  result.err = ReadFile(err_path);
  return result;
}

CommandResult Segfill(const Daemon& daemon, const std::vector<std::string>& args,
                      const std::map<std::string, std::string>& env) {
  std::vector<std::string> argv = {SEGFILL_CLI_PATH};
  argv.insert(argv.end(), args.begin(), args.end());
  std::map<std::string, std::string> all = env;
  all.emplace("SEGFILL_SERVER", daemon.address());
  all.emplace("XDG_CONFIG_HOME", FreshDir("no-config").string());
  return RunCommand(argv, all);
}

std::unique_ptr<grpc::ClientContext> Context(const std::string& token, double deadline_s) {
  auto ctx = std::make_unique<grpc::ClientContext>();
  if (!token.empty()) ctx->AddMetadata("authorization", "Bearer " + token);
  ctx->set_deadline(std::chrono::system_clock::now() +
                    std::chrono::milliseconds(static_cast<int64_t>(deadline_s * 1000)));
  return ctx;
}

v1::Job WaitForJob(v1::FillingService::Stub* stub, int64_t id,
                   const std::function<bool(const v1::Job&)>& pred, double timeout_s,
                   const std::string& token) {
  v1::Job job;
  const auto start = Clock::now();
  while (Since(start) < timeout_s) {
    v1::GetJobRequest req;
    req.set_job_id(id);
    auto ctx = Context(token);
    if (stub->GetJob(ctx.get(), req, &job).ok() && pred(job)) return job;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return job;
}

}  // namespace segfill::testing
