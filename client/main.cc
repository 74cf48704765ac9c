// segfill: the command-line client. main only dispatches to a subcommand;
// add a command with one line in kCommands.
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

#include "offline/cli.h"
#include "offline/commands.h"
#include "service/client_info.h"
#include "service/commands.h"

namespace {

using segfill::cli::CommandFn;

struct Command {
  std::string_view name;
  std::string_view summary;
  CommandFn run;
};

constexpr Command kCommands[] = {
    {"analyze", "segregation analysis of a particle file (CSV or LAMMPS dump) or a job's bed",
     &segfill::cli::RunAnalyzeAnywhere},
    {"report", "SVG figures and an HTML page for results, files or jobs",
     &segfill::cli::RunReportAnywhere},
    {"trace", "contact traces of a run or job: peak overlap and force, duration, restitution",
     &segfill::cli::RunTraceAnywhere},
    {"submit", "queue scenes on segfilld [--wait for the result]", &segfill::cli::RunSubmit},
    {"watch", "follow a job's progress", &segfill::cli::RunWatch},
    {"status", "the server, or one job", &segfill::cli::RunStatus},
    {"list", "jobs, filtered by state, label, name, owner", &segfill::cli::RunList},
    {"result", "a job's segregation result [--json|--csv]", &segfill::cli::RunResult},
    {"cancel", "cancel queued or running jobs", &segfill::cli::RunCancel},
    {"sweep", "a parameter grid over a scene: submit, wait, tabulate", &segfill::cli::RunSweep},
    {"calibrate", "fit alpha (or the sliding friction) to a measured angle of repose",
     &segfill::cli::RunCalibrate},
    {"estimate", "steps, particle-steps, wall time and accuracy of a scene on segfilld",
     &segfill::cli::RunEstimate},
    {"fetch", "download a job's files (bed, summary, scene, VTK, snapshots), checked",
     &segfill::cli::RunFetch},
    {"label", "set or remove a job's labels and its note", &segfill::cli::RunLabel},
    {"resubmit", "submit a copy of a job's scene with --set changes", &segfill::cli::RunResubmit},
    {"table", "mean, sd and count of I_seg and a_ij over jobs, grouped", &segfill::cli::RunTable},
};

void PrintUsage(std::ostream& os) {
  os << "usage: segfill COMMAND [options]   (segfill COMMAND --help for its options)\n\n"
        "commands:\n";
  for (const Command& c : kCommands) {
    os << "  " << c.name << std::string(12 - std::min<size_t>(c.name.size(), 11), ' ') << c.summary
       << "\n";
  }
  os << "\nexit codes: 0 ok, 1 runtime or server error, 2 usage error, 3 job failed\n";
}

}  // namespace

int main(int argc, char** argv) {
  segfill::cli::RecordCommandLine(argc, argv);
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    PrintUsage(std::cerr);
    return segfill::cli::kExitUsage;
  }
  if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    PrintUsage(std::cout);
    return segfill::cli::kExitOk;
  }
  for (const Command& c : kCommands) {
    if (args[0] == c.name) {
      return c.run(std::span<const std::string>(args).subspan(1), std::cout, std::cerr);
    }
  }
  std::cerr << "segfill: unknown command '" << args[0] << "'\n\n";
  PrintUsage(std::cerr);
  return segfill::cli::kExitUsage;
}
