// Who is calling. On loopback without a tokens file every caller is trusted
// and named by the x-segfill-user header (default "local"); with a tokens
// file (required for any non-loopback listen, with TLS) every call needs
// "authorization: Bearer TOKEN" naming a user and role in that file.
#pragma once

#include <map>
#include <optional>
#include <string>

#include "server/status.h"

namespace segfill::server {

struct Caller {
  std::string user;
  bool admin = false;
};

// true for localhost, 127.0.0.0/8, ::1 and unix sockets.
bool IsLoopbackAddress(const std::string& listen);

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
