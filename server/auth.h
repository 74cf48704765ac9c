// Who is calling. On loopback without a tokens file every caller is trusted
// and named by the x-segfill-user header (default "local"); with a tokens
// file (required for any non-loopback listen, with TLS) every call needs
// "authorization: Bearer TOKEN" naming a user and role in that file.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "server/status.h"

namespace segfill::server {

struct Caller {
  std::string user;
  bool admin = false;
};

// True for unix sockets and for a host:port whose host resolves (numerically,
// else through /etc/hosts or DNS) only to 127.0.0.0/8, ::1 or ::ffff:127.x.y.z.
// "127.0.0.1.example:1" is a name, and loopback only if it resolves so.
bool IsLoopbackAddress(const std::string& listen);

// "tokens file PATH is readable by others (mode 0644); chmod 600 PATH" when
// the file's mode grants group or others any access; empty otherwise.
std::string TokensFileWarning(const std::filesystem::path& path);

class Authenticator {
 public:
  // No tokens: the loopback mode.
  Authenticator() = default;
  // Reads "TOKEN USER [ROLE]" lines (role "user" or "admin"; '#' comments).
  static Status FromTokensFile(const std::string& path, Authenticator* out);

  bool requires_tokens() const { return !tokens_.empty(); }
  // authorization: the header's value, if sent; user_hint: x-segfill-user.
  Status Authenticate(const std::optional<std::string>& authorization,
                      const std::optional<std::string>& user_hint, Caller* caller) const;

 private:
  std::map<std::string, Caller> tokens_;  // sha256(token) -> caller
};

// A user may act on their own jobs; an admin on any.
bool MayModify(const Caller& caller, const std::string& owner);

}  // namespace segfill::server
