// Waiting for a batch of jobs (sweep, calibrate): GetJob on each job that
// has not ended, every half second, until all have.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "segfill/v1/service.pb.h"
#include "service/connection.h"

namespace segfill::cli {

// Updates *jobs until every one is final. With progress, a line "WHAT: N/M
// done" is rewritten on err (a terminal's). The first failed RPC's status.
grpc::Status WaitForJobs(const Connection& conn, std::vector<v1::Job>* jobs,
                         const std::string& what, bool progress, std::ostream& err);

}  // namespace segfill::cli
