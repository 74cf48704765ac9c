#include "service/client_info.h"

#include <pwd.h>
#include <unistd.h>

#include <cstdlib>

#include "engine/runner.h"

namespace segfill::cli {
namespace {

std::string& CommandLine() {
  static std::string line;
  return line;
}

// an argument as a POSIX shell reads it back
std::string Quoted(const std::string& arg) {
  if (!arg.empty() && arg.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                            "0123456789-_./=:,+@%") == std::string::npos)
    return arg;
  std::string q = "'";
  for (char c : arg) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

void RecordCommandLine(int argc, char** argv) {
  std::string line;
  for (int k = 0; k < argc; ++k) {
    if (k > 0) line += ' ';
    line += Quoted(argv[k]);
  }
  CommandLine() = line;
}

std::string OsUserName() {
  if (const passwd* pw = getpwuid(geteuid()); pw && pw->pw_name) return pw->pw_name;
  if (const char* u = std::getenv("USER"); u && *u) return u;
  return "";
}

v1::ClientInfo ThisClient() {
  v1::ClientInfo info;
  info.set_version("segfill " + EngineVersion());
  info.set_command_line(CommandLine());
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) == 0) info.set_host(host);
  info.set_os_user(OsUserName());
  return info;
}

}  // namespace segfill::cli
