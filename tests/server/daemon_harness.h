// Starts the real segfilld on a free loopback port with a temporary
// database, and runs the real segfill binary; shared by the server and
// client integration tests.
#pragma once

#include <grpcpp/grpcpp.h>
#include <sys/types.h>

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "segfill/v1/service.grpc.pb.h"

namespace segfill::testing {

// A fresh directory under the test temp dir.
std::filesystem::path FreshDir(const std::string& name);

// A scene's JSON up to its particle list (`"particles": [`): glass spheres
// and steel walls (E = 1e7 Pa, e = 0.5, friction 0.3) in a box of the given
// size (m).
std::string GlassSceneHeadJson(const std::string& name, double width, double depth, double height);

// A small scene: 24 explicit particles (4 and 12 mm) in a 10 x 2 x 10 cm box.
// With never_rest the run lasts the whole max_time (s of simulated time).
std::string SmallSceneJson(double max_time, bool never_rest = false, int seed = 1);
v1::Scene SmallScene(double max_time, bool never_rest = false, int seed = 1);

class Daemon {
 public:
  // dir holds the database, the data dir, the port file and the log.
  explicit Daemon(std::filesystem::path dir) : dir_(std::move(dir)) {}
  ~Daemon();

  // Starts `segfilld serve` with the test defaults plus extra; waits until it
  // serves. False (with the log in log()) when it exited instead.
  bool Start(const std::vector<std::string>& extra = {});
  void Signal(int sig);
  // Waits for the process to end; its exit code, or 128 + signal.
  int Wait(double timeout_s = 30.0);
  bool Running();

  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path db() const { return dir_ / "segfill.db"; }
  std::filesystem::path data_dir() const { return dir_ / "data"; }
  std::string log() const;
  std::unique_ptr<v1::FillingService::Stub> Stub() const;

 private:
  std::filesystem::path dir_;
  pid_t pid_ = -1;
  int port_ = 0;
  int exit_code_ = -1;
};

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Runs argv (argv[0] a path), extra environment on top of ours.
CommandResult RunCommand(const std::vector<std::string>& argv,
                         const std::map<std::string, std::string>& env = {},
                         double timeout_s = 120.0);

// The segfill CLI with SEGFILL_SERVER pointing at the daemon.
CommandResult Segfill(const Daemon& daemon, const std::vector<std::string>& args,
                      const std::map<std::string, std::string>& env = {});

// Polls GetJob until pred(job) or timeout; the last job read.
v1::Job WaitForJob(v1::FillingService::Stub* stub, int64_t id,
                   const std::function<bool(const v1::Job&)>& pred, double timeout_s = 60.0,
                   const std::string& token = "");

// A context with a deadline and, if given, a bearer token.
std::unique_ptr<grpc::ClientContext> Context(const std::string& token = "",
                                             double deadline_s = 30.0);

std::string ReadFile(const std::filesystem::path& path);

}  // namespace segfill::testing
