#include "server/artifacts.h"

#include <algorithm>
#include <sstream>

#include "server/sha256.h"

namespace segfill::server {
namespace {

namespace fs = std::filesystem;

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

}  // namespace

fs::path ArtifactDir(const fs::path& data_dir, int64_t run_job_id) {
  return data_dir / "results" / ("job-" + std::to_string(run_job_id));
}

void ClassifyArtifact(const std::string& path, v1::Artifact* artifact) {
  const std::string name =
      path.substr(path.rfind('/') == std::string::npos ? 0 : path.rfind('/') + 1);
  std::string kind = "log", type = "text/plain";
  if (EndsWith(name, ".csv")) {
    kind = name == "bed.csv" ? "bed" : name == "traces.csv" ? "trace" : "log";
    type = "text/csv";
  } else if (EndsWith(name, ".json")) {
    kind = name == "summary.json" ? "summary" : name == "scene.json" ? "scene" : "log";
    type = "application/json";
  } else if (EndsWith(name, ".pvd")) {
    kind = "collection";
    type = "application/xml";
  } else if (EndsWith(name, ".vtp")) {
    kind = name == "geometry.vtp"             ? "geometry"
           : path.rfind("snapshots/", 0) == 0 ? "snapshot"
                                              : "vtk";
    type = "application/xml";
  } else if (EndsWith(name, ".svg")) {
    kind = "figure";
    type = "image/svg+xml";
  } else if (EndsWith(name, ".html")) {
    kind = "figure";
    type = "text/html";
  }
  artifact->set_path(path);
  artifact->set_kind(kind);
  artifact->set_content_type(type);
}

Status KeepRunFiles(const fs::path& from, const fs::path& dest,
                    std::vector<v1::Artifact>* artifacts) {
  artifacts->clear();
  std::error_code ec;
  const fs::path staging = dest.parent_path() / (dest.filename().string() + ".tmp");
  fs::remove_all(staging, ec);
  fs::create_directories(staging, ec);
  if (ec) return Internal("cannot create " + staging.string() + ": " + ec.message());
  for (auto it = fs::recursive_directory_iterator(from, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    const fs::path rel = fs::relative(it->path(), from, ec);
    if (ec) break;
    const fs::path target = staging / rel;
    fs::create_directories(target.parent_path(), ec);
    if (ec) break;
    fs::rename(it->path(), target, ec);
    if (ec) {
      ec.clear();
      fs::copy_file(it->path(), target, fs::copy_options::overwrite_existing, ec);
      if (ec) break;
    }
    v1::Artifact& a = artifacts->emplace_back();
    ClassifyArtifact(rel.generic_string(), &a);
    const auto hash = Sha256FileHex(target);
    if (!hash) return Internal("cannot read " + target.string());
    a.set_sha256(*hash);
    a.set_size_bytes(static_cast<int64_t>(fs::file_size(target, ec)));
    if (ec) break;
  }
  if (ec) return Internal("keeping the files of " + from.string() + ": " + ec.message());
  std::sort(artifacts->begin(), artifacts->end(),
            [](const v1::Artifact& a, const v1::Artifact& b) { return a.path() < b.path(); });
  fs::remove_all(dest, ec);
  fs::rename(staging, dest, ec);
  if (ec)
    return Internal("cannot move " + staging.string() + " to " + dest.string() + ": " +
                    ec.message());
  return OkStatus();
}

bool IsSafeArtifactPath(const std::string& path) {
  if (path.empty() || path.front() == '/' || path.find('\\') != std::string::npos ||
      path.find('\0') != std::string::npos)
    return false;
  std::stringstream parts(path);
  std::string part;
  while (std::getline(parts, part, '/')) {
    if (part.empty() || part == "." || part == "..") return false;
  }
  return path.back() != '/';
}

}  // namespace segfill::server
