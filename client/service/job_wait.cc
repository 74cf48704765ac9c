#include "service/job_wait.h"

#include <chrono>
#include <thread>

#include "service/present.h"

namespace segfill::cli {
namespace {

constexpr auto kPollInterval = std::chrono::milliseconds(500);

}  // namespace

grpc::Status WaitForJobs(const Connection& conn, std::vector<v1::Job>* jobs,
                         const std::string& what, bool progress, std::ostream& err) {
  while (true) {
    size_t done = 0;
    for (v1::Job& job : *jobs) {
      if (!IsFinalState(job.state())) {
        grpc::ClientContext ctx;
        conn.Prepare(&ctx);
        v1::GetJobRequest req;
        req.set_job_id(job.id());
        const grpc::Status s = conn.stub()->GetJob(&ctx, req, &job);
        if (!s.ok()) return s;
      }
      done += IsFinalState(job.state()) ? 1 : 0;
    }
    if (progress) err << "\r\033[K" << what << ": " << done << "/" << jobs->size() << " done";
    if (done == jobs->size()) break;
    std::this_thread::sleep_for(kPollInterval);
  }
  if (progress) err << "\n";
  return grpc::Status::OK;
}

}  // namespace segfill::cli
