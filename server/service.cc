#include "server/service.h"

#include <google/protobuf/util/message_differencer.h>

#include <fstream>

#include "server/artifacts.h"
#include "server/grpc_status.h"

namespace segfill::server {
namespace {

std::optional<std::string> Header(grpc::ServerContext* ctx, const std::string& key) {
  const auto& md = ctx->client_metadata();
  const auto it = md.find(key);
  if (it == md.end()) return std::nullopt;
  return std::string(it->second.data(), it->second.size());
}

}  // namespace

FillingServiceImpl::InFlight::InFlight(FillingServiceImpl* s) : s_(s) {
  std::lock_guard lock(s_->mu_);
  ++s_->in_flight_;
}

FillingServiceImpl::InFlight::~InFlight() {
  std::lock_guard lock(s_->mu_);
  if (--s_->in_flight_ == 0) s_->idle_.notify_all();
}

bool FillingServiceImpl::WaitIdle(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  return idle_.wait_for(lock, timeout, [&] { return in_flight_ == 0; });
}

Status FillingServiceImpl::Authenticate(grpc::ServerContext* ctx, Caller* caller) const {
  return auth_->Authenticate(Header(ctx, "authorization"), Header(ctx, "x-segfill-user"), caller);
}

template <typename Body>
grpc::Status FillingServiceImpl::Handle(grpc::ServerContext* ctx, Body&& body) {
  const InFlight counted(this);
  Caller caller;
  Status s = Authenticate(ctx, &caller);
  if (s.ok()) s = body(caller);
  return ToGrpcStatus(s);
}

grpc::Status FillingServiceImpl::SubmitJob(grpc::ServerContext* ctx,
                                           const v1::SubmitJobRequest* req,
                                           v1::SubmitJobResponse* resp) {
  return Handle(ctx, [&](const Caller& caller) {
    std::vector<v1::SubmitJobResponse> out;
    Status s = core_->Submit({*req}, false, caller, &out);
    if (s.ok()) *resp = std::move(out.front());
    return s;
  });
}

grpc::Status FillingServiceImpl::SubmitJobs(grpc::ServerContext* ctx,
                                            const v1::SubmitJobsRequest* req,
                                            v1::SubmitJobsResponse* resp) {
  return Handle(ctx, [&](const Caller& caller) {
    std::vector<v1::SubmitJobResponse> out;
    Status s = core_->Submit({req->jobs().begin(), req->jobs().end()}, true, caller, &out);
    for (auto& r : out) *resp->add_jobs() = std::move(r);
    return s;
  });
}

grpc::Status FillingServiceImpl::GetJob(grpc::ServerContext* ctx, const v1::GetJobRequest* req,
                                        v1::Job* resp) {
  return Handle(ctx, [&](const Caller&) { return core_->GetJob(req->job_id(), resp); });
}

grpc::Status FillingServiceImpl::ListJobs(grpc::ServerContext* ctx, const v1::ListJobsRequest* req,
                                          v1::ListJobsResponse* resp) {
  return Handle(ctx, [&](const Caller&) { return core_->ListJobs(*req, resp); });
}

grpc::Status FillingServiceImpl::WatchJob(grpc::ServerContext* ctx, const v1::WatchJobRequest* req,
                                          grpc::ServerWriter<v1::JobProgress>* writer) {
  const InFlight counted(this);
  Caller caller;
  if (Status s = Authenticate(ctx, &caller); !s.ok()) return ToGrpcStatus(s);
  uint64_t version = 0;
  v1::JobProgress last;
  bool first = true;
  while (true) {
    v1::JobProgress now;
    // a short first wait answers at once; later ones wake on any change
    const auto wait = first ? std::chrono::milliseconds(0) : std::chrono::milliseconds(1000);
    if (Status s = core_->WaitProgress(req->job_id(), &version, wait, &now); !s.ok()) {
      return ToGrpcStatus(s);
    }
    if (ctx->IsCancelled()) return grpc::Status::CANCELLED;
    if (first || !google::protobuf::util::MessageDifferencer::Equals(now, last)) {
      if (!writer->Write(now)) return grpc::Status::CANCELLED;
      last = now;
      first = false;
    }
    if (IsFinal(now.state())) return grpc::Status::OK;
    if (core_->stopping()) {
      return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                          "segfilld is shutting down; the job resumes when it restarts");
    }
  }
}

grpc::Status FillingServiceImpl::CancelJob(grpc::ServerContext* ctx,
                                           const v1::CancelJobRequest* req, v1::Job* resp) {
  return Handle(ctx,
                [&](const Caller& caller) { return core_->Cancel(req->job_id(), caller, resp); });
}

grpc::Status FillingServiceImpl::GetResult(grpc::ServerContext* ctx,
                                           const v1::GetResultRequest* req, v1::Result* resp) {
  return Handle(ctx, [&](const Caller&) { return core_->GetResult(req->job_id(), resp); });
}

grpc::Status FillingServiceImpl::GetServerInfo(grpc::ServerContext* ctx,
                                               const v1::GetServerInfoRequest*,
                                               v1::ServerInfo* resp) {
  return Handle(ctx, [&](const Caller& caller) { return core_->Info(caller, resp); });
}

grpc::Status FillingServiceImpl::EstimateJob(grpc::ServerContext* ctx,
                                             const v1::EstimateJobRequest* req,
                                             v1::JobEstimate* resp) {
  return Handle(ctx, [&](const Caller&) {
    v1::SubmitJobRequest as_job;
    *as_job.mutable_scene() = req->scene();
    ResourceNeeds needs;
    std::vector<FieldError> issues = core_->CheckRequest(as_job, "", &needs);
    if (!issues.empty()) return InvalidArgument("invalid scene", std::move(issues));
    return core_->Estimate(req->scene(), resp);
  });
}

grpc::Status FillingServiceImpl::ListArtifacts(grpc::ServerContext* ctx,
                                               const v1::ListArtifactsRequest* req,
                                               v1::ListArtifactsResponse* resp) {
  return Handle(ctx, [&](const Caller&) { return core_->ListArtifacts(req->job_id(), resp); });
}

grpc::Status FillingServiceImpl::FetchArtifact(grpc::ServerContext* ctx,
                                               const v1::FetchArtifactRequest* req,
                                               grpc::ServerWriter<v1::ArtifactChunk>* writer) {
  const InFlight counted(this);
  Caller caller;
  if (Status s = Authenticate(ctx, &caller); !s.ok()) return ToGrpcStatus(s);
  ArtifactSource source;
  if (Status s = core_->OpenArtifact(req->job_id(), req->path(), &source); !s.ok())
    return ToGrpcStatus(s);
  const int64_t size = source.artifact.size_bytes();
  if (req->offset() < 0 || req->offset() > size) {
    return ToGrpcStatus(InvalidArgument(
        "invalid offset", {{"offset", std::to_string(req->offset()) + " is outside the file's " +
                                          std::to_string(size) + " bytes"}}));
  }
  std::ifstream file;
  if (!source.file.empty()) {
    file.open(source.file, std::ios::binary);
    if (!file) return ToGrpcStatus(Internal("cannot open " + source.file.string()));
    file.seekg(req->offset());
  }
  // chunks of at most kArtifactChunkBytes; the first names the file, even when empty
  int64_t offset = req->offset();
  bool first = true;
  std::string buffer;
  while (first || offset < size) {
    if (ctx->IsCancelled()) return grpc::Status::CANCELLED;
    const int64_t n = std::min<int64_t>(kArtifactChunkBytes, size - offset);
    v1::ArtifactChunk chunk;
    if (first) *chunk.mutable_artifact() = source.artifact;
    chunk.set_offset(offset);
    if (source.file.empty()) {
      chunk.set_data(source.content.substr(static_cast<size_t>(offset), static_cast<size_t>(n)));
    } else {
      buffer.resize(static_cast<size_t>(n));
      if (n > 0 && !file.read(buffer.data(), n)) {
        return ToGrpcStatus(Internal(source.file.string() + " ended early (changed on disk?)"));
      }
      chunk.set_data(buffer);
    }
    if (!writer->Write(chunk)) return grpc::Status::CANCELLED;
    offset += n;
    first = false;
  }
  return grpc::Status::OK;
}

grpc::Status FillingServiceImpl::UpdateJob(grpc::ServerContext* ctx,
                                           const v1::UpdateJobRequest* req, v1::Job* resp) {
  return Handle(ctx, [&](const Caller& caller) { return core_->UpdateJob(*req, caller, resp); });
}

}  // namespace segfill::server
