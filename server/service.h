// The gRPC face of the core: authenticate, convert, call, map the status.
// Synchronous handlers; WatchJob loops in its handler thread and ends when
// the job does, the client leaves or the server shuts down.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>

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
  grpc::Status EstimateJob(grpc::ServerContext* ctx, const v1::EstimateJobRequest* req,
                           v1::JobEstimate* resp) override;
  grpc::Status ListArtifacts(grpc::ServerContext* ctx, const v1::ListArtifactsRequest* req,
                             v1::ListArtifactsResponse* resp) override;
  grpc::Status FetchArtifact(grpc::ServerContext* ctx, const v1::FetchArtifactRequest* req,
                             grpc::ServerWriter<v1::ArtifactChunk>* writer) override;
  grpc::Status UpdateJob(grpc::ServerContext* ctx, const v1::UpdateJobRequest* req,
                         v1::Job* resp) override;

  // Waits until no handler runs (after JobManager::BeginShutdown they all
  // end within about a second); false on timeout. grpc::Server::Shutdown
  // then need not wait out its deadline for idle client connections.
  bool WaitIdle(std::chrono::milliseconds timeout);

 private:
  // counts a handler while it runs
  class InFlight {
   public:
    explicit InFlight(FillingServiceImpl* s);
    ~InFlight();
    InFlight(const InFlight&) = delete;
    InFlight& operator=(const InFlight&) = delete;

   private:
    FillingServiceImpl* s_;
  };

  Status Authenticate(grpc::ServerContext* ctx, Caller* caller) const;
  // counted, authenticated, body(caller), status mapped
  template <typename Body>
  grpc::Status Handle(grpc::ServerContext* ctx, Body&& body);

  JobManager* core_;
  const Authenticator* auth_;
  std::mutex mu_;
  std::condition_variable idle_;
  int in_flight_ = 0;
};

}  // namespace segfill::server
