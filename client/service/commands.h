// The service commands of segfill: they talk to a segfilld (see connection.h
// for where the address and token come from).
#pragma once

#include <ostream>

#include "offline/cli.h"
#include "segfill/v1/service.pb.h"

namespace segfill::cli {

// segfill submit SCENE.json... [--wait] [--name N] [--label K=V]... [--force]
int RunSubmit(std::span<const std::string> args, std::ostream& out, std::ostream& err);
// segfill watch JOB
int RunWatch(std::span<const std::string> args, std::ostream& out, std::ostream& err);
// segfill status [JOB]
int RunStatus(std::span<const std::string> args, std::ostream& out, std::ostream& err);
// segfill list [--state S]... [--label K=V]... [--name N] [--owner U]
int RunList(std::span<const std::string> args, std::ostream& out, std::ostream& err);
// segfill result JOB [--json|--csv]
int RunResult(std::span<const std::string> args, std::ostream& out, std::ostream& err);
// segfill cancel JOB...
int RunCancel(std::span<const std::string> args, std::ostream& out, std::ostream& err);
// segfill estimate SCENE.json... [--json]
int RunEstimate(std::span<const std::string> args, std::ostream& out, std::ostream& err);
// the lines of an estimate (estimate, submit)
void PrintEstimate(const v1::JobEstimate& estimate, std::ostream& out);
// segfill sweep SWEEP.json [--json]
int RunSweep(std::span<const std::string> args, std::ostream& out, std::ostream& err);
// segfill calibrate [SCENE.json] --angle DEG [--fit alpha|friction] [--range LO,HI] ...
int RunCalibrate(std::span<const std::string> args, std::ostream& out, std::ostream& err);

// segfill fetch JOB [--out DIR] [--kind K]... [--path P]... [--list]
int RunFetch(std::span<const std::string> args, std::ostream& out, std::ostream& err);
// segfill label JOB [K=V]... [--remove K]... [--note TEXT]
int RunLabel(std::span<const std::string> args, std::ostream& out, std::ostream& err);
// segfill resubmit JOB [--set PATH=VALUE]...
int RunResubmit(std::span<const std::string> args, std::ostream& out, std::ostream& err);
// segfill table [--label K=V]... [--group-by FIELD]...
int RunTable(std::span<const std::string> args, std::ostream& out, std::ostream& err);
// segfill analyze and report on files, or on a daemon's jobs (fetched)
int RunAnalyzeAnywhere(std::span<const std::string> args, std::ostream& out, std::ostream& err);
int RunReportAnywhere(std::span<const std::string> args, std::ostream& out, std::ostream& err);
int RunTraceAnywhere(std::span<const std::string> args, std::ostream& out, std::ostream& err);

}  // namespace segfill::cli
