// What the service commands print: jobs, progress, results; and the watch
// loop that submit --wait, watch and sweep share.
#pragma once

#include <ostream>
#include <string>

#include "segfill/v1/service.pb.h"
#include "service/connection.h"

namespace segfill::cli {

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
// long format: quantity,i,j,first,last,d_low,d_high,count,value
void PrintResultCsv(const v1::Result& result, std::ostream& out);
// protobuf JSON, proto field names
std::string ToJson(const google::protobuf::Message& message);

// Follows the job until it ends: a progress bar on a terminal, plain lines
// otherwise. Returns the final state, or UNSPECIFIED after printing an RPC
// error (the server went away, no such job, ...).
v1::JobState WatchUntilDone(const Connection& conn, int64_t job_id, bool quiet, std::ostream& out,
                            std::ostream& err);

}  // namespace segfill::cli
