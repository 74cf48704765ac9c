// segfilld: `run` one scene here, `serve` the filling service, `backup` its
// database.
#include <cstdio>
#include <string>

#include "server/run_command.h"
#include "server/serve.h"

namespace {

const char* const kUsage = R"(usage: segfilld COMMAND [options]   (COMMAND --help for more)

  run SCENE.json --out DIR [--threads N]   one scene through the runner, here
  serve [--config FILE] [options]          the gRPC filling service
  backup --db PATH OUT.db                  a consistent copy of the database
)";

}  // namespace

int main(int argc, char** argv) {
  const std::string command = argc > 1 ? argv[1] : "";
  if (command == "run") return segfill::server::RunMain(argc - 2, argv + 2);
  if (command == "serve") return segfill::server::ServeMain(argc - 2, argv + 2);
  if (command == "backup") return segfill::server::BackupMain(argc - 2, argv + 2);
  if (command == "--help" || command == "-h" || command == "help") {
    std::fputs(kUsage, stdout);
    return 0;
  }
  std::fputs(kUsage, stderr);
  return 2;
}
