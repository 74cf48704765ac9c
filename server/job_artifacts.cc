// The core's calls on a job's records and files: labels and note, the
// artifacts of its run.
#include "server/artifacts.h"
#include "server/job_manager.h"
#include "server/sha256.h"

namespace segfill::server {
namespace {

constexpr size_t kMaxLabelKey = 128;
constexpr size_t kMaxLabelValue = 1024;
constexpr size_t kMaxNote = 64 * 1024;

}  // namespace

Status JobManager::UpdateJob(const v1::UpdateJobRequest& request, const Caller& caller,
                             v1::Job* job) {
  const int64_t id = request.job_id();
  if (Status s = store_->GetJob(id, job); !s.ok()) return s;
  if (!MayModify(caller, job->owner())) {
    return {ErrorCode::kPermissionDenied, "job " + std::to_string(id) + " belongs to " +
                                              job->owner() +
                                              "; only they or an admin may change it"};
  }
  std::vector<FieldError> issues;
  for (const auto& [key, value] : request.set_labels()) {
    if (key.empty()) issues.push_back({"set_labels", "a label key must not be empty"});
    if (key.size() > kMaxLabelKey)
      issues.push_back({"set_labels[" + key.substr(0, 32) + "...]", "key longer than 128 bytes"});
    if (value.size() > kMaxLabelValue)
      issues.push_back({"set_labels[" + key + "]", "value longer than 1024 bytes"});
  }
  for (const std::string& key : request.remove_labels()) {
    if (request.set_labels().contains(key))
      issues.push_back({"remove_labels", "'" + key + "' is also set in the same call"});
  }
  if (request.has_note() && request.note().size() > kMaxNote)
    issues.push_back({"note", "longer than 64 KiB"});
  if (!issues.empty())
    return InvalidArgument("invalid update of job " + std::to_string(id), issues);
  const std::map<std::string, std::string> set(request.set_labels().begin(),
                                               request.set_labels().end());
  const std::vector<std::string> remove(request.remove_labels().begin(),
                                        request.remove_labels().end());
  if (Status s = store_->UpdateJob(id, set, remove, request.has_note() ? &request.note() : nullptr);
      !s.ok())
    return s;
  {
    std::lock_guard lock(mu_);
    Bump();
  }
  return GetJob(id, job);
}

Status JobManager::ListArtifacts(int64_t id, v1::ListArtifactsResponse* out) {
  v1::Job job;
  if (Status s = store_->GetJob(id, &job); !s.ok()) return s;
  const int64_t run_id = RunJobId(job);
  out->Clear();
  out->set_job_id(id);
  out->set_run_job_id(run_id);
  std::vector<v1::Artifact> artifacts;
  if (Status s = store_->ListArtifacts(run_id, &artifacts); !s.ok()) return s;
  if (artifacts.empty()) {
    // no run kept files yet: the stored scene is all there is
    ArtifactSource scene;
    if (Status s = OpenArtifact(id, "scene.json", &scene); !s.ok()) return s;
    artifacts.push_back(scene.artifact);
  }
  for (v1::Artifact& a : artifacts) *out->add_artifacts() = std::move(a);
  return OkStatus();
}

Status JobManager::OpenArtifact(int64_t id, const std::string& path, ArtifactSource* source) {
  if (!IsSafeArtifactPath(path))
    return InvalidArgument("invalid artifact path",
                           {{"path", "'" + path + "' is not a file of a job"}});
  v1::Job job;
  if (Status s = store_->GetJob(id, &job); !s.ok()) return s;
  const int64_t run_id = RunJobId(job);
  std::vector<v1::Artifact> artifacts;
  if (Status s = store_->ListArtifacts(run_id, &artifacts); !s.ok()) return s;
  *source = ArtifactSource();
  for (const v1::Artifact& a : artifacts) {
    if (a.path() != path) continue;
    source->artifact = a;
    source->file = ArtifactDir(options_.data_dir, run_id) / path;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(source->file, ec)) {
      return Internal("job " + std::to_string(run_id) + "'s " + path +
                      " is listed but missing from the data dir");
    }
    return OkStatus();
  }
  if (artifacts.empty() && path == "scene.json") {
    if (Status s = store_->GetSceneJson(id, &source->content); !s.ok()) return s;
    ClassifyArtifact(path, &source->artifact);
    source->artifact.set_size_bytes(static_cast<int64_t>(source->content.size()));
    source->artifact.set_sha256(Sha256Hex(source->content));
    return OkStatus();
  }
  return NotFound("job " + std::to_string(id) + " has no file " + path +
                  (artifacts.empty() ? " (its run has kept no files yet)" : ""));
}

}  // namespace segfill::server
