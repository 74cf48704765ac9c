// The files a completed run keeps: DATA_DIR/results/job-N/ holds everything
// the run wrote (bed.csv, scene.json, summary.json, and as the scene asks
// bed.vtp, geometry.vtp, .pvd collections, snapshots/), listed in the
// artifacts table with their sizes and SHA-256, and streamed to clients in
// chunks (FetchArtifact).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "segfill/v1/service.pb.h"
#include "server/status.h"

namespace segfill::server {

// The largest chunk FetchArtifact sends, bytes.
inline constexpr int64_t kArtifactChunkBytes = 1 << 20;

// The folder of job `run_job_id`'s kept files.
std::filesystem::path ArtifactDir(const std::filesystem::path& data_dir, int64_t run_job_id);

// "bed", "summary", "scene", "vtk", "snapshot", "collection", "geometry",
// "figure" or "log", and the content type, from a relative path.
void ClassifyArtifact(const std::string& path, v1::Artifact* artifact);

// Moves (or, across file systems, copies) every regular file under from into
// a new folder dest (replacing one left by an earlier attempt) and lists
// them, sorted by path, with sizes and SHA-256. The folder appears whole or
// not at all: the files go to dest's sibling ".tmp" first, then one rename.
Status KeepRunFiles(const std::filesystem::path& from, const std::filesystem::path& dest,
                    std::vector<v1::Artifact>* artifacts);

// A path a client may ask for: relative, "/"-separated, no "..", no
// leading "/", no empty or "." parts.
bool IsSafeArtifactPath(const std::string& path);

}  // namespace segfill::server
