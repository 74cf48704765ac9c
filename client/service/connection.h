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

class Connection {
 public:
  // Resolves the settings; false with *error (e.g. an unreadable CA file).
  bool Open(const ParsedArgs& args, std::string* error);
  v1::FillingService::Stub* stub() const { return stub_.get(); }
  const std::string& address() const { return address_; }
  // Token, user name and a deadline (0 = none) on a new call.
  void Prepare(grpc::ClientContext* ctx, double deadline_s = 30.0) const;

 private:
  std::string address_;
  std::string token_;
  std::string user_;
  std::unique_ptr<v1::FillingService::Stub> stub_;
};

// Prints "segfill: server ADDR: CODE: message" and returns kExitRuntime.
int ReportRpcError(const Connection& conn, const grpc::Status& status, std::ostream& err);

// "42" -> 42; false for anything else.
bool ParseJobId(const std::string& text, int64_t* id);

}  // namespace segfill::cli
