#include "server/auth.h"

#include <fstream>
#include <sstream>

#include "server/sha256.h"

namespace segfill::server {
namespace {

constexpr size_t kMinTokenLength = 16;

std::string HostOf(const std::string& listen) {
  if (listen.starts_with("[")) return listen.substr(1, listen.find(']') - 1);
  const auto colon = listen.rfind(':');
  return colon == std::string::npos ? listen : listen.substr(0, colon);
}

}  // namespace

bool IsLoopbackAddress(const std::string& listen) {
  if (listen.starts_with("unix:")) return true;
  std::string host = HostOf(listen);
  if (host.starts_with("ipv4:")) host = host.substr(5);
  return host == "localhost" || host == "::1" || host.starts_with("127.");
}

Status Authenticator::FromTokensFile(const std::string& path, Authenticator* out) {
  std::ifstream in(path);
  if (!in) return FailedPrecondition("cannot read tokens file " + path);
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
