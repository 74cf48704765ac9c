#include "server/serve.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <signal.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

#include "server/config.h"
#include "server/daemon_guard.h"
#include "server/log.h"
#include "server/process_executor.h"
#include "server/service.h"
#include "server/slurm_executor.h"
#include "server/web.h"

namespace segfill::server {
namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;
constexpr auto kShutdownGrace = std::chrono::seconds(5);

bool ReadFile(const std::string& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream s;
  s << in.rdbuf();
  *out = s.str();
  return true;
}

int Fail(const std::string& message) {
  LogError(message);
  return kExitFailure;
}

// TLS when a certificate is given (required off loopback), else plaintext.
Status Credentials(const ServeConfig& cfg, std::shared_ptr<grpc::ServerCredentials>* creds) {
  if (cfg.tls_cert.empty() && cfg.tls_key.empty()) {
    *creds = grpc::InsecureServerCredentials();
    return OkStatus();
  }
  grpc::SslServerCredentialsOptions::PemKeyCertPair pair;
  if (!ReadFile(cfg.tls_key, &pair.private_key)) {
    return FailedPrecondition("cannot read --tls-key " + cfg.tls_key);
  }
  if (!ReadFile(cfg.tls_cert, &pair.cert_chain)) {
    return FailedPrecondition("cannot read --tls-cert " + cfg.tls_cert);
  }
  grpc::SslServerCredentialsOptions options;
  options.pem_key_cert_pairs.push_back(pair);
  *creds = grpc::SslServerCredentials(options);
  return OkStatus();
}

// --executor slurm: the runner on the nodes, the shared dir, sbatch in PATH.
Status MakeSlurmSetup(ServeConfig* cfg, std::unique_ptr<SlurmClient>* slurm,
                      std::unique_ptr<Executor>* executor, Store* store) {
  SlurmOptions& o = cfg->slurm;
  std::error_code ec;
  if (o.runner.empty()) o.runner = std::filesystem::read_symlink("/proc/self/exe", ec).string();
  if (o.runner.empty())
    return FailedPrecondition("cannot tell this binary's path: set --slurm-runner");
  o.shared_dir = std::filesystem::absolute(o.shared_dir, ec);
  std::filesystem::create_directories(o.shared_dir / "jobs", ec);
  if (ec) {
    return FailedPrecondition("cannot create --slurm-shared-dir " + o.shared_dir.string() + ": " +
                              ec.message());
  }
  *slurm = MakeSlurmCommands(o.poll_interval_s, o.command_timeout_s);
  *executor =
      std::make_unique<SlurmExecutor>(store, slurm->get(), o, cfg->core.checkpoint_interval_s);
  return OkStatus();
}

}  // namespace

int ServeMain(int argc, char** argv) {
  for (int k = 0; k < argc; ++k) {
    if (std::string(argv[k]) == "--help" || std::string(argv[k]) == "-h") {
      std::fputs(ServeUsage().c_str(), stdout);
      return kExitOk;
    }
  }
  ServeConfig cfg;
  if (Status s = ParseServeArgs(argc, argv, &cfg); !s.ok()) {
    std::fprintf(stderr, "segfilld serve: %s\n(see segfilld serve --help)\n", s.message().c_str());
    return kExitUsage;
  }
  if (!IsLoopbackAddress(cfg.listen) &&
      (cfg.tls_cert.empty() || cfg.tls_key.empty() || cfg.tokens.empty())) {
    return Fail("listening on " + cfg.listen +
                " (not loopback) needs --tls-cert, --tls-key and --tokens");
  }
  if (!cfg.http.empty() && !IsLoopbackAddress(cfg.http) &&
      (cfg.tls_cert.empty() || cfg.tls_key.empty() || cfg.tokens.empty())) {
    return Fail("--http " + cfg.http + " (not loopback) needs --tls-cert, --tls-key and --tokens");
  }

  // every thread started from here on inherits the blocked signals; the
  // main thread takes them with sigwait
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  std::error_code ec;
  if (Status s = CreateOwnerOnlyDir(cfg.data_dir); !s.ok()) return Fail(s.message());
  std::vector<DaemonLock> locks;  // held until ServeMain returns
  if (Status s = LockDataDirAndDatabase(cfg.data_dir, cfg.db, &locks); !s.ok()) {
    return Fail(s.message());
  }
  if (Status s = CreateOwnerOnlyFile(cfg.db); !s.ok()) return Fail(s.message());
  Authenticator auth;
  if (!cfg.tokens.empty()) {
    if (Status s = Authenticator::FromTokensFile(cfg.tokens, &auth); !s.ok()) {
      return Fail(s.message());
    }
  }
  std::shared_ptr<grpc::ServerCredentials> creds;
  if (Status s = Credentials(cfg, &creds); !s.ok()) return Fail(s.message());
  std::unique_ptr<Store> store;
  if (Status s = Store::Open(cfg.db, &store); !s.ok()) return Fail(s.message());
  std::unique_ptr<EnginePort> engine = MakeEngine();
  std::unique_ptr<SlurmClient> slurm;
  std::unique_ptr<Executor> executor;
  if (cfg.executor == "slurm") {
    if (Status s = MakeSlurmSetup(&cfg, &slurm, &executor, store.get()); !s.ok()) {
      return Fail(s.message());
    }
  } else if (cfg.executor == "local") {
    ProcessOptions process;
    process.runner = cfg.job_runner;
    process.jobs_dir = std::filesystem::absolute(cfg.data_dir) / "jobs";
    process.checkpoint_interval_s = cfg.core.checkpoint_interval_s;
    executor = std::make_unique<ProcessExecutor>(engine.get(), process);
  }
  JobManager core(store.get(), engine.get(), cfg.core, executor.get());
  if (Status s = core.Start(); !s.ok()) return Fail(s.message());
  FillingServiceImpl service(&core, &auth);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(cfg.listen, creds, &port);
  builder.RegisterService(&service);
  const int max_bytes = static_cast<int>(
      std::min<int64_t>(cfg.core.limits.max_message_bytes, std::numeric_limits<int>::max()));
  builder.SetMaxReceiveMessageSize(max_bytes);
  builder.SetMaxSendMessageSize(max_bytes);
  // long watch streams: let clients ping every 10 s without a GOAWAY
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    core.Shutdown();
    return Fail("cannot listen on " + cfg.listen);
  }
  WebServer web(&core, store.get(), &auth);
  if (!cfg.http.empty()) {
    int http_port = 0;
    if (Status s = web.Start({cfg.http, cfg.tls_cert, cfg.tls_key}, &http_port); !s.ok()) {
      server->Shutdown();
      core.Shutdown();
      return Fail(s.message());
    }
    LogInfo(std::string("web page on ") + (cfg.tls_cert.empty() ? "http" : "https") + "://" +
            cfg.http.substr(0, cfg.http.rfind(':')) + ":" + std::to_string(http_port) + "/");
  }
  if (!cfg.port_file.empty()) {
    const std::string tmp = cfg.port_file + ".tmp";
    std::ofstream(tmp) << port << "\n";
    std::filesystem::rename(tmp, cfg.port_file, ec);
  }
  const char* wait_policy = std::getenv("OMP_WAIT_POLICY");
  const char* spin_count = std::getenv("GOMP_SPINCOUNT");
  const std::string workers =
      cfg.executor == "slurm" ? "Slurm job(s) at once, shared dir " + cfg.slurm.shared_dir.string()
      : cfg.executor == "local" ? "worker(s), each job a child process"
                                : "worker(s), jobs in the worker threads";
  LogInfo("serving on " + cfg.listen + " (port " + std::to_string(port) + "), database " + cfg.db +
          ", " + std::to_string(cfg.core.workers) + " " + workers +
          (auth.requires_tokens() ? ", tokens required" : "") +
          ", OMP_WAIT_POLICY=" + (wait_policy ? wait_policy : "(OpenMP default)") +
          (spin_count ? std::string(", GOMP_SPINCOUNT=") + spin_count : std::string()));

  int sig = 0;
  sigwait(&signals, &sig);
  LogInfo(std::string(sig == SIGTERM ? "SIGTERM" : "SIGINT") +
          ": checkpointing running jobs and stopping");
  const auto t0 = std::chrono::steady_clock::now();
  if (auto* health = server->GetHealthCheckService()) health->SetServingStatus(false);
  core.BeginShutdown();  // watch streams see it within a second
  if (!service.WaitIdle(kShutdownGrace)) LogWarning("cancelling calls");
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(100));
  web.Stop();
  const auto t1 = std::chrono::steady_clock::now();
  core.Shutdown();
  const auto t2 = std::chrono::steady_clock::now();
  char took[96];
  std::snprintf(took, sizeof took, "stopped (rpcs %.2f s, workers %.2f s)",
                std::chrono::duration<double>(t1 - t0).count(),
                std::chrono::duration<double>(t2 - t1).count());
  LogInfo(took);
  return kExitOk;
}

int BackupMain(int argc, char** argv) {
  std::string db, out;
  for (int k = 0; k < argc; ++k) {
    const std::string arg = argv[k];
    if (arg == "--help" || arg == "-h") {
      std::puts(
          "usage: segfilld backup --db PATH OUT.db\n\n"
          "Writes a consistent copy of the (live) database with VACUUM INTO.");
      return kExitOk;
    }
    if (arg == "--db" && k + 1 < argc) {
      db = argv[++k];
    } else if (out.empty() && !arg.starts_with("--")) {
      out = arg;
    } else {
      std::fprintf(stderr, "segfilld backup: unexpected argument %s\n", arg.c_str());
      return kExitUsage;
    }
  }
  if (db.empty() || out.empty()) {
    std::fputs("usage: segfilld backup --db PATH OUT.db\n", stderr);
    return kExitUsage;
  }
  if (Status s = Store::BackupFile(db, out); !s.ok()) return Fail(s.message());
  std::fprintf(stderr, "segfilld: %s backed up to %s\n", db.c_str(), out.c_str());
  return kExitOk;
}

}  // namespace segfill::server
