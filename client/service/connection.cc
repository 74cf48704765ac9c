#include "service/connection.h"

#include "service/client_info.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <cstring>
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

// flag, then environment, then config file; *from names where it came from
std::string Setting(const ParsedArgs& args, const std::string& flag, const char* env,
                    const std::map<std::string, std::string>& config, const std::string& key,
                    std::string* from = nullptr) {
  std::string ignored;
  if (!from) from = &ignored;
  if (args.Has(flag)) {
    *from = "--" + flag;
    return args.Get(flag);
  }
  if (const char* v = std::getenv(env); v && *v) {
    *from = env;
    return v;
  }
  const auto it = config.find(key);
  *from = "the config file's " + key;
  return it == config.end() ? "" : it->second;
}

// Why a plain TCP connection to address fails ("connection refused", "no
// such host"), within timeout_ms; "" when it connects.
std::string TcpReason(const std::string& address, int timeout_ms) {
  const size_t colon = address.rfind(':');
  std::string host = address.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[') host = host.substr(1, host.size() - 2);
  const std::string port = address.substr(colon + 1);
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (const int rc = getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0) {
    return std::string("cannot resolve ") + host + ": " + gai_strerror(rc);
  }
  std::string reason = "no address";
  for (addrinfo* a = found; a; a = a->ai_next) {
    const int fd = socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK, a->ai_protocol);
    if (fd < 0) continue;
    int rc = connect(fd, a->ai_addr, a->ai_addrlen);
    int error = rc == 0 ? 0 : errno;
    if (error == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      if (poll(&p, 1, timeout_ms) == 1) {
        socklen_t len = sizeof error;
        getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &len);
      } else {
        error = ETIMEDOUT;
      }
    }
    close(fd);
    if (error == 0) {
      reason.clear();
      break;
    }
    reason = std::strerror(error);
    for (char& c : reason) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  freeaddrinfo(found);
  return reason;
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

bool CheckServerAddress(const std::string& address, std::string* error) {
  const size_t colon = address.rfind(':');
  bool ok = colon != std::string::npos && colon > 0;
  if (ok) {
    const std::string host = address.substr(0, colon);
    const std::string port = address.substr(colon + 1);
    int number = 0;
    const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), number);
    ok = !port.empty() && ec == std::errc() && end == port.data() + port.size() && number >= 1 &&
         number <= 65535;
    if (ok && host.front() == '[') {
      in6_addr v6{};
      ok = host.back() == ']' &&
           inet_pton(AF_INET6, host.substr(1, host.size() - 2).c_str(), &v6) == 1;
    } else if (ok) {
      // an IPv4 address or a host name: letters, digits, '-', '.'
      ok = host.find_first_not_of(
               "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
               "0123456789-.") == std::string::npos;
    }
  }
  if (!ok) {
    *error =
        "wants HOST:PORT (e.g. 127.0.0.1:50051, [::1]:50051 or segfill.lab:50051, port "
        "1-65535), not \"" +
        address + "\"";
  }
  return ok;
}

std::string UnreachableLine(const std::string& address, const std::string& reason) {
  return "segfill: cannot reach segfilld at " + address + " (" + reason +
         "); is it running? (--server, SEGFILL_SERVER)";
}

bool Connection::Open(const ParsedArgs& args, std::string* error) {
  const auto config = ReadUserConfig();
  std::string from;
  address_ = Setting(args, "server", "SEGFILL_SERVER", config, "server", &from);
  if (address_.empty()) address_ = kDefaultServer;
  if (std::string why; !CheckServerAddress(address_, &why)) {
    *error = from + " " + why;
    return false;
  }
  token_ = Setting(args, "token", "SEGFILL_TOKEN", config, "token");
  const std::string ca = Setting(args, "ca", "SEGFILL_CA", config, "ca");
  user_ = OsUserName();  // the owner of its jobs on a daemon without tokens
  std::shared_ptr<grpc::ChannelCredentials> creds;
  if (ca.empty()) {
    creds = grpc::InsecureChannelCredentials();
  } else {
    std::ifstream in(ca);
    if (!in) {
      *error = "cannot read CA file " + ca + ": " + std::strerror(errno);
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
  channel_ = grpc::CreateCustomChannel(address_, creds, channel_args);
  stub_ = v1::FillingService::NewStub(channel_);
  return true;
}

int Connection::Connect(const ParsedArgs& args, const std::string& command, std::ostream& err,
                        double deadline_s) {
  std::string error;
  if (!Open(args, &error)) {
    err << "segfill " << command << ": " << error << "\n";
    return kExitUsage;
  }
  const auto deadline = std::chrono::system_clock::now() +
                        std::chrono::milliseconds(static_cast<int64_t>(deadline_s * 1000));
  grpc_connectivity_state state = channel_->GetState(true);
  while (state != GRPC_CHANNEL_READY) {
    if (state == GRPC_CHANNEL_TRANSIENT_FAILURE || state == GRPC_CHANNEL_SHUTDOWN ||
        !channel_->WaitForStateChange(state, deadline)) {
      std::string reason = TcpReason(address_, 2000);
      if (reason.empty()) {
        reason = state == GRPC_CHANNEL_TRANSIENT_FAILURE
                     ? "it accepts connections but no gRPC (or TLS) handshake succeeds"
                     : "no answer within " + std::to_string(static_cast<int>(deadline_s)) + " s";
      }
      err << UnreachableLine(address_, reason) << "\n";
      return kExitRuntime;
    }
    state = channel_->GetState(true);
  }
  return kExitOk;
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
  if (code == grpc::StatusCode::UNAVAILABLE || code == grpc::StatusCode::DEADLINE_EXCEEDED) {
    std::string reason = TcpReason(conn.address(), 2000);
    if (reason.empty()) {
      reason = code == grpc::StatusCode::UNAVAILABLE ? "unavailable: " + status.error_message()
                                                     : "no answer in time";
    }
    err << UnreachableLine(conn.address(), reason) << "\n";
    return kExitRuntime;
  }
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
