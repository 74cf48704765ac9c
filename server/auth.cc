#include "server/auth.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "server/log.h"
#include "server/sha256.h"

namespace segfill::server {
namespace {

constexpr size_t kMinTokenLength = 16;

// The host part of a listen address: "[::1]:port", "host:port", a bare host
// or IPv6 address; gRPC's "ipv4:", "ipv6:" and "dns:[//authority/]" schemes.
std::string HostOf(std::string listen) {
  for (const std::string_view scheme : {"ipv4:", "ipv6:", "dns:"}) {
    if (listen.starts_with(scheme)) {
      listen.erase(0, scheme.size());
      if (listen.starts_with("//")) {
        const auto slash = listen.find('/', 2);
        listen.erase(0, slash == std::string::npos ? listen.size() : slash + 1);
      }
      break;
    }
  }
  if (listen.starts_with("[")) {
    const auto close = listen.find(']');
    return close == std::string::npos ? "" : listen.substr(1, close - 1);
  }
  const auto colon = listen.rfind(':');
  if (colon == std::string::npos) return listen;
  if (listen.find(':') != colon) return listen;  // a bare IPv6 address
  return listen.substr(0, colon);
}

bool IsLoopbackSockaddr(const addrinfo& a) {
  if (a.ai_family == AF_INET && a.ai_addrlen >= sizeof(sockaddr_in)) {
    sockaddr_in in{};
    std::memcpy(&in, a.ai_addr, sizeof in);
    return (ntohl(in.sin_addr.s_addr) >> 24) == 127;
  }
  if (a.ai_family == AF_INET6 && a.ai_addrlen >= sizeof(sockaddr_in6)) {
    sockaddr_in6 in6{};
    std::memcpy(&in6, a.ai_addr, sizeof in6);
    if (IN6_IS_ADDR_LOOPBACK(&in6.sin6_addr)) return true;
    return IN6_IS_ADDR_V4MAPPED(&in6.sin6_addr) && in6.sin6_addr.s6_addr[12] == 127;
  }
  return false;
}

// Every address host resolves to is loopback; false when it does not resolve.
bool ResolvesToLoopbackOnly(const std::string& host) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICHOST;
  addrinfo* found = nullptr;
  int rc = getaddrinfo(host.c_str(), nullptr, &hints, &found);
  if (rc == EAI_NONAME) {
    hints.ai_flags = 0;  // a name: /etc/hosts, then DNS
    rc = getaddrinfo(host.c_str(), nullptr, &hints, &found);
  }
  if (rc != 0 || found == nullptr) return false;
  bool loopback = true;
  for (const addrinfo* a = found; a != nullptr; a = a->ai_next) {
    if (!IsLoopbackSockaddr(*a)) loopback = false;
  }
  freeaddrinfo(found);
  return loopback;
}

}  // namespace

bool IsLoopbackAddress(const std::string& listen) {
  if (listen.starts_with("unix:") || listen.starts_with("unix-abstract:")) return true;
  const std::string host = HostOf(listen);
  return !host.empty() && ResolvesToLoopbackOnly(host);
}

std::string TokensFileWarning(const std::filesystem::path& path) {
  struct stat st {};
  // group bits stay: the lab install gives the daemon's group read access (docs/operations.md)
  if (stat(path.c_str(), &st) != 0 || (st.st_mode & 007) == 0) return "";
  char mode[8];
  std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
  return "tokens file " + path.string() + " is open to every user (mode " + mode +
         "); chmod o-rwx " + path.string();
}

Status Authenticator::FromTokensFile(const std::string& path, Authenticator* out) {
  std::ifstream in(path);
  if (!in)
    return FailedPrecondition("cannot read tokens file " + path + ": " + std::strerror(errno));
  if (const std::string warning = TokensFileWarning(path); !warning.empty()) {
    LogWarning(warning);
  }
  Authenticator auth;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::string token, user, role = "user", extra;
    if (!(words >> token)) continue;
    const std::string where = path + ":" + std::to_string(number) + ": ";
    if (!(words >> user)) return FailedPrecondition(where + "expected TOKEN USER [ROLE]");
    words >> role;
    if (words >> extra) return FailedPrecondition(where + "expected TOKEN USER [ROLE]");
    if (role != "user" && role != "admin") {
      return FailedPrecondition(where + "role must be user or admin, not " + role);
    }
    if (token.size() < kMinTokenLength) {
      return FailedPrecondition(where + "token shorter than " + std::to_string(kMinTokenLength) +
                                " characters");
    }
    auth.tokens_[Sha256Hex(token)] = Caller{user, role == "admin"};
  }
  if (auth.tokens_.empty()) return FailedPrecondition("tokens file " + path + " has no tokens");
  *out = std::move(auth);
  return OkStatus();
}

Status Authenticator::Authenticate(const std::optional<std::string>& authorization,
                                   const std::optional<std::string>& user_hint,
                                   Caller* caller) const {
  if (!requires_tokens()) {
    *caller = Caller{user_hint && !user_hint->empty() ? *user_hint : "local", false};
    return OkStatus();
  }
  if (!authorization) {
    return {ErrorCode::kUnauthenticated, "missing bearer token: pass --token or set SEGFILL_TOKEN"};
  }
  constexpr std::string_view kBearer = "Bearer ";
  if (!authorization->starts_with(kBearer)) {
    return {ErrorCode::kUnauthenticated, "authorization must be \"Bearer TOKEN\""};
  }
  // looked up by digest: no early exit on a common prefix of a stored token
  const auto it = tokens_.find(Sha256Hex(authorization->substr(kBearer.size())));
  if (it == tokens_.end()) return {ErrorCode::kUnauthenticated, "unknown token"};
  *caller = it->second;
  return OkStatus();
}

bool MayModify(const Caller& caller, const std::string& owner) {
  return caller.admin || caller.user == owner;
}

}  // namespace segfill::server
