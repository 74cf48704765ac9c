#include "service/connection.h"

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

namespace segfill::cli {
namespace {

constexpr const char* kDefaultServer = "localhost:50051";
constexpr int kMaxMessageBytes = 64 << 20;

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::map<std::string, std::string> ReadUserConfig() {
  std::map<std::string, std::string> values;
  std::string path;
  if (const char* xdg = std::getenv("XDG_CONFIG_HOME"); xdg && *xdg) {
    path = std::string(xdg) + "/segfill/config";
  } else if (const char* home = std::getenv("HOME"); home && *home) {
    path = std::string(home) + "/.config/segfill/config";
  }
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    const auto eq = line.find('=');
    if (eq != std::string::npos) values[Trim(line.substr(0, eq))] = Trim(line.substr(eq + 1));
  }
  return values;
}

// flag, then environment, then config file
std::string Setting(const ParsedArgs& args, const std::string& flag, const char* env,
                    const std::map<std::string, std::string>& config, const std::string& key) {
  if (args.Has(flag)) return args.Get(flag);
  if (const char* v = std::getenv(env); v && *v) return v;
  const auto it = config.find(key);
  return it == config.end() ? "" : it->second;
}

}  // namespace

CommandSpec WithConnection(CommandSpec spec) {
  spec.options.insert(
      spec.options.end(),
      {
          {"server", "HOST:PORT",
           "segfilld address (else $SEGFILL_SERVER, config, localhost:50051)"},
          {"token", "TOKEN", "bearer token (else $SEGFILL_TOKEN, config file)"},
          {"ca", "FILE", "PEM root certificate: use TLS (else $SEGFILL_CA, config file)"},
      });
  return spec;
}

bool ParseLabels(const std::vector<std::string>& values, const std::string& command,
                 std::ostream& err, std::map<std::string, std::string>* labels) {
  for (const auto& kv : values) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) {
      err << "segfill " << command << ": --label wants KEY=VALUE, not " << kv << "\n";
      return false;
    }
    (*labels)[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  return true;
}

bool Connection::Open(const ParsedArgs& args, std::string* error) {
  const auto config = ReadUserConfig();
  address_ = Setting(args, "server", "SEGFILL_SERVER", config, "server");
  if (address_.empty()) address_ = kDefaultServer;
  token_ = Setting(args, "token", "SEGFILL_TOKEN", config, "token");
  const std::string ca = Setting(args, "ca", "SEGFILL_CA", config, "ca");
  if (const char* u = std::getenv("USER"); u && *u) user_ = u;
  std::shared_ptr<grpc::ChannelCredentials> creds;
  if (ca.empty()) {
    creds = grpc::InsecureChannelCredentials();
  } else {
    std::ifstream in(ca);
    if (!in) {
      *error = "cannot read CA file " + ca;
      return false;
    }
    std::stringstream pem;
    pem << in.rdbuf();
    grpc::SslCredentialsOptions options;
    options.pem_root_certs = pem.str();
    creds = grpc::SslCredentials(options);
  }
  grpc::ChannelArguments channel_args;
  channel_args.SetMaxReceiveMessageSize(kMaxMessageBytes);
  channel_args.SetMaxSendMessageSize(kMaxMessageBytes);
  channel_args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 60000);  // server permits >= 10 s
  stub_ = v1::FillingService::NewStub(grpc::CreateCustomChannel(address_, creds, channel_args));
  return true;
}

void Connection::Prepare(grpc::ClientContext* ctx, double deadline_s) const {
  if (!token_.empty()) ctx->AddMetadata("authorization", "Bearer " + token_);
  if (!user_.empty()) ctx->AddMetadata("x-segfill-user", user_);
  if (deadline_s > 0) {
    ctx->set_deadline(std::chrono::system_clock::now() +
                      std::chrono::milliseconds(static_cast<int64_t>(deadline_s * 1000)));
  }
}

int ReportRpcError(const Connection& conn, const grpc::Status& status, std::ostream& err) {
  static const char* const kNames[] = {"OK",
                                       "CANCELLED",
                                       "UNKNOWN",
                                       "INVALID_ARGUMENT",
                                       "DEADLINE_EXCEEDED",
                                       "NOT_FOUND",
                                       "ALREADY_EXISTS",
                                       "PERMISSION_DENIED",
                                       "RESOURCE_EXHAUSTED",
                                       "FAILED_PRECONDITION",
                                       "ABORTED",
                                       "OUT_OF_RANGE",
                                       "UNIMPLEMENTED",
                                       "INTERNAL",
                                       "UNAVAILABLE",
                                       "DATA_LOSS",
                                       "UNAUTHENTICATED"};
  const int code = status.error_code();
  err << "segfill: server " << conn.address() << ": "
      << (code >= 0 && code <= 16 ? kNames[code] : "ERROR") << ": " << status.error_message()
      << "\n";
  return kExitRuntime;
}

bool ParseJobId(const std::string& text, int64_t* id) {
  if (text.empty()) return false;
  char* end = nullptr;
  *id = std::strtoll(text.c_str(), &end, 10);
  return *end == '\0' && *id > 0;
}

}  // namespace segfill::cli
