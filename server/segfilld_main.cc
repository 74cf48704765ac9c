// segfilld: `run` one scene here, `serve` the filling service, `backup` its
// database.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "server/run_command.h"
#include "server/serve.h"

namespace {

// Turns an idle engine thread spins before it sleeps, with the passive policy.
constexpr const char* kPassiveSpinCount = "1000";

const char* const kUsage = R"(usage: segfilld COMMAND [options]   (COMMAND --help for more)

  run SCENE.json --out DIR [--threads N]   one scene through the runner, here
  serve [--config FILE] [options]          the gRPC filling service
  backup --db PATH OUT.db                  a consistent copy of the database
)";

// OpenMP's default lets an idle engine thread spin at each barrier for
// milliseconds before it sleeps. On a machine with anything else running
// (another job, a build, a second segfilld) a spinning thread holds a core
// the thread it waits for needs: the same 2-thread filling at the same point
// (3,640 particles) ran 31 steps/s spinning and about 500 passive beside one
// other busy process. Unless the user chose a policy, segfilld re-executes
// itself once with OMP_WAIT_POLICY=PASSIVE (the OpenMP runtime reads it when
// it loads, before main) and, unless GOMP_SPINCOUNT is set, a bounded spin of
// 1,000 turns (libgomp's estimate: 10 us) before a thread sleeps. Sleeping at
// once costs a wake-up per parallel region, 1.9x the time of a small demo
// filling; the short spin takes that back and costs nothing measurable beside
// one busy process, where 10,000 turns cost 14 % (bench/run_wait_policy.sh,
// bench/RESULTS.md). If the exec fails, it runs as it is.
void PreferPassiveOpenMPWaits(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  if (setenv("OMP_WAIT_POLICY", "PASSIVE", 1) != 0) return;
  if (setenv("GOMP_SPINCOUNT", kPassiveSpinCount, 0) != 0) return;
  execv("/proc/self/exe", argv);
}

}  // namespace

int main(int argc, char** argv) {
  PreferPassiveOpenMPWaits(argv);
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
