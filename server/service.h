// The gRPC face of the core: authenticate, convert, call, map the status.
// Synchronous handlers; WatchJob loops in its handler thread and ends when
// the job does, the client leaves or the server shuts down.
#pragma once

#include "segfill/v1/service.grpc.pb.h"
#include "server/auth.h"
#include "server/job_manager.h"

namespace segfill::server {

class FillingServiceImpl final : public v1::FillingService::Service {
 public:
  FillingServiceImpl(JobManager* core, const Authenticator* auth) : core_(core), auth_(auth) {}

  grpc::Status SubmitJob(grpc::ServerContext* ctx, const v1::SubmitJobRequest* req,
                         v1::SubmitJobResponse* resp) override;
  grpc::Status SubmitJobs(grpc::ServerContext* ctx, const v1::SubmitJobsRequest* req,
                          v1::SubmitJobsResponse* resp) override;
  grpc::Status GetJob(grpc::ServerContext* ctx, const v1::GetJobRequest* req,
                      v1::Job* resp) override;
  grpc::Status ListJobs(grpc::ServerContext* ctx, const v1::ListJobsRequest* req,
                        v1::ListJobsResponse* resp) override;
  grpc::Status WatchJob(grpc::ServerContext* ctx, const v1::WatchJobRequest* req,
                        grpc::ServerWriter<v1::JobProgress>* writer) override;
  grpc::Status CancelJob(grpc::ServerContext* ctx, const v1::CancelJobRequest* req,
                         v1::Job* resp) override;
  grpc::Status GetResult(grpc::ServerContext* ctx, const v1::GetResultRequest* req,
                         v1::Result* resp) override;
  grpc::Status GetServerInfo(grpc::ServerContext* ctx, const v1::GetServerInfoRequest* req,
                             v1::ServerInfo* resp) override;

 private:
  Status Authenticate(grpc::ServerContext* ctx, Caller* caller) const;

  JobManager* core_;
  const Authenticator* auth_;
};

}  // namespace segfill::server
