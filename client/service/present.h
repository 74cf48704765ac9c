// What the service commands print: jobs, progress, results; and the watch
// loop that submit --wait, watch and sweep share.
#pragma once

#include <ostream>
#include <string>

#include "analysis/json_report.h"
#include "segfill/v1/service.pb.h"
#include "service/connection.h"
#include "service/proto_json.h"

namespace segfill::cli {

// The names of the indices in tables, CSV headers and JSON "key" fields:
// "I_seg_3" (class 3), "a_1_2[1-7]" (classes 1 and 2 over positions 1..7).
using analysis::PercolationKey;
using analysis::SegregationKey;

std::string StateText(v1::JobState state);  // "queued", "running", ...
bool IsFinalState(v1::JobState state);
// exit code for a job that ended in state
int ExitForState(v1::JobState state);

// "job 12 completed  tiny  (cached)"
void PrintJobLine(const v1::Job& job, std::ostream& out);
// key: value lines
void PrintJobDetails(const v1::Job& job, std::ostream& out);
// the run statistics, I_seg per class and a_ij
void PrintResult(const v1::Result& result, std::ostream& out);
// long format: key,quantity,i,j,first,last,d_low,d_high,count,low_count,value
void PrintResultCsv(const v1::Result& result, std::ostream& out);
// ToJson, EnumWord, CsvNumber: service/proto_json.h

// "42.0 %  settling  t = 0.1200 s  ..." for a progress line
std::string ProgressText(const v1::JobProgress& p);

// Follows the job until it ends: progress on err (a bar on a terminal, plain
// lines otherwise), then "job N STATE" on out. Returns the final state, or
// UNSPECIFIED after printing an RPC error (the server went away, no such
// job, ...).
v1::JobState WatchUntilDone(const Connection& conn, int64_t job_id, bool quiet, std::ostream& out,
                            std::ostream& err);

}  // namespace segfill::cli
