// A job's files from segfilld (ListArtifacts, FetchArtifact): streamed in
// chunks, checked against their SHA-256, written under a temporary name and
// renamed, so a file on disk is always whole. The commands that read a
// remote job's bed (analyze JOB, report JOB) keep what they fetch in a cache
// per server and run: ~/.cache/segfill/HOST_PORT/job-N/.
#pragma once

#include <google/protobuf/struct.pb.h>

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "segfill/v1/service.pb.h"
#include "service/connection.h"

namespace segfill::cli {

// The files of a job's run (or, before it completed, its scene).
grpc::Status ListJobFiles(const Connection& conn, int64_t job_id, v1::ListArtifactsResponse* out);

// One file into target; a target that already has the artifact's SHA-256 is
// kept as it is. *error is set (and the status OK) when the bytes do not
// check out or cannot be written.
grpc::Status FetchJobFile(const Connection& conn, int64_t job_id, const v1::Artifact& artifact,
                          const std::filesystem::path& target, std::string* error);

// Every listed file for which want(artifact) holds, into dir/PATH. On
// progress, a line per file to progress (nullptr: quiet).
grpc::Status FetchJobFiles(const Connection& conn, int64_t job_id, const std::filesystem::path& dir,
                           const std::function<bool(const v1::Artifact&)>& want,
                           std::vector<v1::Artifact>* fetched, std::string* error,
                           std::ostream* progress);

// ~/.cache/segfill/ADDRESS/job-N ($XDG_CACHE_HOME when set).
std::filesystem::path JobCacheDir(const Connection& conn, int64_t run_job_id);

// Fetches the files of a completed job for which want(path) holds into its
// cache folder; *dir is that folder. A job that has not completed is an
// error naming its state (what says which files it has not written yet).
grpc::Status FetchCompletedJobFiles(const Connection& conn, int64_t job_id,
                                    const std::function<bool(const std::string&)>& want,
                                    const std::string& what, std::filesystem::path* dir,
                                    std::string* error);

// Fetches bed.csv, scene.json and summary.json of a completed job into its
// cache folder (FetchCompletedJobFiles).
grpc::Status FetchResultFiles(const Connection& conn, int64_t job_id, std::filesystem::path* dir,
                              std::string* error);

// A job's value of a grouping field (segfill table --group-by, segfill
// report --group-by): a label of that key, else its name or owner, else the
// field of its resolved scene, fetched once into *scenes (by job) from the
// cache; "-" where the scene has no such field.
std::string JobFieldValue(const Connection& conn, const v1::Job& job, const std::string& field,
                          std::map<int64_t, google::protobuf::Value>* scenes);

// "42" names a job unless a file or folder of that name exists here.
bool NamesJob(const std::string& arg, int64_t* job_id);

}  // namespace segfill::cli
