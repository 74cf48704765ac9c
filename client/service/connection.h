// How the service commands reach segfilld. The address, token and TLS root
// come from the flag, else the environment (SEGFILL_SERVER, SEGFILL_TOKEN,
// SEGFILL_CA), else ~/.config/segfill/config ("server = host:port",
// "token = ...", "ca = FILE"), else localhost:50051 without a token.
#pragma once

#include <grpcpp/grpcpp.h>

#include <map>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "offline/cli.h"
#include "segfill/v1/service.grpc.pb.h"

namespace segfill::cli {

// spec with --server, --token and --ca appended (every service command).
CommandSpec WithConnection(CommandSpec spec);

// "--label KEY=VALUE" values into *labels; false after printing the error.
bool ParseLabels(const std::vector<std::string>& values, const std::string& command,
                 std::ostream& err, std::map<std::string, std::string>* labels);

// Whether address is HOST:PORT with HOST an IPv4 address, a [bracketed] IPv6
// address or a name, and PORT in 1..65535; false with *error naming the form.
bool CheckServerAddress(const std::string& address, std::string* error);

class Connection {
 public:
  // Resolves the settings; false with *error (a --server that is no
  // HOST:PORT, an unreadable CA file): a usage error.
  bool Open(const ParsedArgs& args, std::string* error);
  // Open, then waits (up to deadline_s) until segfilld answers. Returns
  // kExitOk, or the exit code after printing one line to err: kExitUsage for
  // bad settings, kExitRuntime for a daemon it cannot reach.
  int Connect(const ParsedArgs& args, const std::string& command, std::ostream& err,
              double deadline_s = 10.0);
  v1::FillingService::Stub* stub() const { return stub_.get(); }
  const std::string& address() const { return address_; }
  // Token, user name and a deadline (0 = none) on a new call.
  void Prepare(grpc::ClientContext* ctx, double deadline_s = 30.0) const;

 private:
  std::string address_;
  std::string token_;
  std::string user_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::FillingService::Stub> stub_;
};

// "segfill: cannot reach segfilld at ADDR (REASON); is it running? (--server,
// SEGFILL_SERVER)"
std::string UnreachableLine(const std::string& address, const std::string& reason);

// Prints "segfill: server ADDR: CODE: message" (for UNAVAILABLE and
// DEADLINE_EXCEEDED, UnreachableLine) and returns kExitRuntime.
int ReportRpcError(const Connection& conn, const grpc::Status& status, std::ostream& err);

// "42" -> 42; false for anything else.
bool ParseJobId(const std::string& text, int64_t* id);

}  // namespace segfill::cli
