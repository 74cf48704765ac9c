#include "service/job_files.h"

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "server/sha256.h"
#include "service/scene_paths.h"

namespace segfill::cli {
namespace {

namespace fs = std::filesystem;

}  // namespace

grpc::Status ListJobFiles(const Connection& conn, int64_t job_id, v1::ListArtifactsResponse* out) {
  grpc::ClientContext ctx;
  conn.Prepare(&ctx);
  v1::ListArtifactsRequest req;
  req.set_job_id(job_id);
  return conn.stub()->ListArtifacts(&ctx, req, out);
}

grpc::Status FetchJobFile(const Connection& conn, int64_t job_id, const v1::Artifact& artifact,
                          const fs::path& target, std::string* error) {
  error->clear();
  std::error_code ec;
  if (fs::exists(target, ec) && server::Sha256FileHex(target) == artifact.sha256())
    return grpc::Status::OK;
  fs::create_directories(target.parent_path(), ec);
  const fs::path part = target.string() + ".part";
  std::ofstream file(part, std::ios::binary | std::ios::trunc);
  if (!file) {
    *error = "cannot write " + part.string() + ": " + std::strerror(errno);
    return grpc::Status::OK;
  }
  grpc::ClientContext ctx;
  conn.Prepare(&ctx, 0);  // a large file takes as long as it takes
  v1::FetchArtifactRequest req;
  req.set_job_id(job_id);
  req.set_path(artifact.path());
  auto reader = conn.stub()->FetchArtifact(&ctx, req);
  v1::ArtifactChunk chunk;
  std::string expected_sha = artifact.sha256();
  int64_t written = 0;
  while (reader->Read(&chunk)) {
    if (chunk.has_artifact()) expected_sha = chunk.artifact().sha256();
    if (chunk.offset() != written) {
      *error = artifact.path() + ": chunk at byte " + std::to_string(chunk.offset()) +
               ", expected " + std::to_string(written);
      ctx.TryCancel();
      break;
    }
    file.write(chunk.data().data(), static_cast<std::streamsize>(chunk.data().size()));
    written += static_cast<int64_t>(chunk.data().size());
  }
  const grpc::Status status = reader->Finish();
  file.close();
  if (!status.ok() || !error->empty()) {
    fs::remove(part, ec);
    return status;
  }
  if (!file) {
    *error = "cannot write " + part.string() + ": " + std::strerror(errno);
    fs::remove(part, ec);
    return grpc::Status::OK;
  }
  const auto got = server::Sha256FileHex(part);
  if (!got || *got != expected_sha) {
    *error = artifact.path() + ": SHA-256 " + got.value_or("?") + " does not match the server's " +
             expected_sha + "; not kept";
    fs::remove(part, ec);
    return grpc::Status::OK;
  }
  fs::rename(part, target, ec);
  if (ec) *error = "cannot rename " + part.string() + ": " + ec.message();
  return grpc::Status::OK;
}

grpc::Status FetchJobFiles(const Connection& conn, int64_t job_id, const fs::path& dir,
                           const std::function<bool(const v1::Artifact&)>& want,
                           std::vector<v1::Artifact>* fetched, std::string* error,
                           std::ostream* progress) {
  fetched->clear();
  error->clear();
  v1::ListArtifactsResponse list;
  if (grpc::Status s = ListJobFiles(conn, job_id, &list); !s.ok()) return s;
  for (const v1::Artifact& a : list.artifacts()) {
    if (want && !want(a)) continue;
    if (grpc::Status s = FetchJobFile(conn, job_id, a, dir / a.path(), error); !s.ok()) return s;
    if (!error->empty()) return grpc::Status::OK;
    fetched->push_back(a);
    if (progress)
      *progress << "  " << (dir / a.path()).string() << "  (" << a.size_bytes() << " B, "
                << a.kind() << ")\n";
  }
  return grpc::Status::OK;
}

fs::path JobCacheDir(const Connection& conn, int64_t run_job_id) {
  fs::path root;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) {
    root = xdg;
  } else if (const char* home = std::getenv("HOME"); home && *home) {
    root = fs::path(home) / ".cache";
  } else {
    root = fs::temp_directory_path();
  }
  std::string server = conn.address();
  for (char& c : server) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-') c = '_';
  }
  return root / "segfill" / server / ("job-" + std::to_string(run_job_id));
}

grpc::Status FetchCompletedJobFiles(const Connection& conn, int64_t job_id,
                                    const std::function<bool(const std::string&)>& want,
                                    const std::string& what, fs::path* dir, std::string* error) {
  v1::Job job;
  {
    grpc::ClientContext ctx;
    conn.Prepare(&ctx);
    v1::GetJobRequest req;
    req.set_job_id(job_id);
    if (grpc::Status s = conn.stub()->GetJob(&ctx, req, &job); !s.ok()) return s;
  }
  if (job.state() != v1::JOB_STATE_COMPLETED) {
    *error = "job " + std::to_string(job_id) + " has not completed (" +
             v1::JobState_Name(job.state()).substr(10) + "); " + what + " does not exist yet";
    return grpc::Status::OK;
  }
  const int64_t run = job.result_job_id() ? job.result_job_id() : job_id;
  *dir = JobCacheDir(conn, run);
  std::vector<v1::Artifact> fetched;
  return FetchJobFiles(
      conn, job_id, *dir, [&](const v1::Artifact& a) { return want(a.path()); }, &fetched, error,
      nullptr);
}

grpc::Status FetchResultFiles(const Connection& conn, int64_t job_id, fs::path* dir,
                              std::string* error) {
  return FetchCompletedJobFiles(
      conn, job_id,
      [](const std::string& path) {
        return path == "bed.csv" || path == "scene.json" || path == "summary.json";
      },
      "its bed", dir, error);
}

bool NamesJob(const std::string& arg, int64_t* job_id) {
  std::error_code ec;
  return !fs::exists(arg, ec) && ParseJobId(arg, job_id);
}

std::string JobFieldValue(const Connection& conn, const v1::Job& job, const std::string& field,
                          std::map<int64_t, google::protobuf::Value>* scenes) {
  if (const auto it = job.labels().find(field); it != job.labels().end()) return it->second;
  if (field == "name") return job.name();
  if (field == "owner") return job.owner();
  if (!scenes->contains(job.id())) {
    google::protobuf::Value& scene = (*scenes)[job.id()];
    fs::path dir;
    std::string error;
    if (FetchResultFiles(conn, job.id(), &dir, &error).ok() && error.empty()) {
      std::ifstream in(dir / "scene.json");
      std::stringstream text;
      text << in.rdbuf();
      (void)ParseJson(text.str(), &scene, &error);
    }
  }
  const google::protobuf::Value* v = GetPath(scenes->at(job.id()), field);
  return v ? ValueText(*v) : "-";
}

}  // namespace segfill::cli
