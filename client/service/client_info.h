// How this client describes itself in a submission (ClientInfo): its
// version, the command as typed, the host and the operating-system user.
#pragma once

#include <string>

#include "segfill/v1/service.pb.h"

namespace segfill::cli {

// main() records its arguments once.
void RecordCommandLine(int argc, char** argv);
v1::ClientInfo ThisClient();
// The effective user's login name (the password database, else $USER, else "").
std::string OsUserName();

}  // namespace segfill::cli
