// The offline commands: no server needed.
#pragma once

#include "offline/cli.h"

namespace segfill::cli {

// segfill analyze PARTICLES --x-range X0,X1 [...] [--json]
int RunAnalyze(std::span<const std::string> args, std::ostream& out, std::ostream& err);

// segfill report INPUT... [--label L]... [--out DIR]
int RunReport(std::span<const std::string> args, std::ostream& out, std::ostream& err);

// segfill trace summarize TRACES.csv [--json]
int RunTrace(std::span<const std::string> args, std::ostream& out, std::ostream& err);

}  // namespace segfill::cli
