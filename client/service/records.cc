// segfill fetch, label and resubmit: a job's files, its labels and note, and
// a clone of its scene with changes.
#include <google/protobuf/util/json_util.h>

#include <filesystem>
#include <iostream>

#include "engine/scene_io.h"
#include "service/client_info.h"
#include "service/commands.h"
#include "service/connection.h"
#include "service/job_files.h"
#include "service/present.h"
#include "service/scene_paths.h"

namespace segfill::cli {
namespace {

namespace fs = std::filesystem;

bool JobArgument(const std::string& text, const std::string& command, std::ostream& err,
                 int64_t* id) {
  if (ParseJobId(text, id)) return true;
  err << "segfill " << command << ": JOB must be a job number, not '" << text << "'\n";
  return false;
}

}  // namespace

int RunFetch(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  const CommandSpec spec = WithConnection(
      {"fetch",
       "JOB [--out DIR] [--kind K]... [--path P]... [--list]",
       "Downloads the files of a job's run (bed.csv, scene.json, summary.json, and as the\n"
       "scene asked: bed.vtp, geometry.vtp, .pvd collections, snapshots/) into DIR\n"
       "(default job-JOB), each checked against the SHA-256 the daemon holds. A file\n"
       "already there with that checksum is not fetched again. Before the job completes\n"
       "there is only its scene.json.",
       {{"out", "DIR", "target folder (default job-JOB)"},
        {"kind", "K",
         "only files of this kind: bed, summary, scene, vtk, snapshot, collection, "
         "geometry, figure, log",
         true},
        {"path", "P", "only this file (as --list names it)", true},
        {"list", "", "list the files with sizes and SHA-256, fetch nothing"},
        {"json", "", "with --list: one JSON object per file (JSON Lines)"}},
       1,
       1});
  ParsedArgs parsed;
  int exit = kExitOk;
  if (!ParseOrExit(args, spec, out, err, &parsed, &exit)) return exit;
  int64_t id = 0;
  if (!JobArgument(parsed.positional[0], "fetch", err, &id)) return kExitUsage;
  Connection conn;
  if (const int code = conn.Connect(parsed, "fetch", err); code != kExitOk) return code;
  if (parsed.Has("list")) {
    v1::ListArtifactsResponse list;
    if (grpc::Status s = ListJobFiles(conn, id, &list); !s.ok())
      return ReportRpcError(conn, s, err);
    for (const v1::Artifact& a : list.artifacts()) {
      if (parsed.Has("json")) {
        out << ToJson(a) << "\n";
      } else {
        out << a.path() << "  " << a.kind() << "  " << a.size_bytes() << " B  " << a.sha256()
            << "\n";
      }
    }
    return kExitOk;
  }
  const auto& kinds = parsed.values["kind"];
  const auto& paths = parsed.values["path"];
  const fs::path dir = parsed.Get("out", "job-" + std::to_string(id));
  std::vector<v1::Artifact> fetched;
  std::string error;
  const grpc::Status s = FetchJobFiles(
      conn, id, dir,
      [&](const v1::Artifact& a) {
        const bool kind_ok =
            kinds.empty() || std::find(kinds.begin(), kinds.end(), a.kind()) != kinds.end();
        const bool path_ok =
            paths.empty() || std::find(paths.begin(), paths.end(), a.path()) != paths.end();
        return kind_ok && path_ok;
      },
      &fetched, &error, &err);
  if (!s.ok()) return ReportRpcError(conn, s, err);
  if (!error.empty()) {
    err << "segfill fetch: " << error << "\n";
    return kExitRuntime;
  }
  for (const std::string& p : paths) {
    if (std::none_of(fetched.begin(), fetched.end(),
                     [&](const v1::Artifact& a) { return a.path() == p; })) {
      err << "segfill fetch: job " << id << " has no file " << p << " (segfill fetch " << id
          << " --list)\n";
      return kExitRuntime;
    }
  }
  int64_t bytes = 0;
  for (const auto& a : fetched) bytes += a.size_bytes();
  out << "fetched " << fetched.size() << " files (" << bytes << " B) of job " << id << " into "
      << dir.string() << "\n";
  return kExitOk;
}

int RunLabel(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  const CommandSpec spec = WithConnection(
      {"label",
       "JOB [KEY=VALUE]... [--remove KEY]... [--note TEXT]",
       "Sets labels (KEY=VALUE, replacing a label of that key), removes labels and sets\n"
       "the free-text note of one of your jobs (an admin: any job). Prints the job.",
       {{"remove", "KEY", "remove the label KEY", true},
        {"note", "TEXT", "the job's note (\"\" clears it)"},
        {"json", "", "print the job as JSON"}},
       1,
       -1});
  ParsedArgs parsed;
  int exit = kExitOk;
  if (!ParseOrExit(args, spec, out, err, &parsed, &exit)) return exit;
  v1::UpdateJobRequest req;
  int64_t id = 0;
  if (!JobArgument(parsed.positional[0], "label", err, &id)) return kExitUsage;
  req.set_job_id(id);
  std::map<std::string, std::string> labels;
  const std::vector<std::string> pairs(parsed.positional.begin() + 1, parsed.positional.end());
  if (!ParseLabels(pairs, "label", err, &labels)) return kExitUsage;
  req.mutable_set_labels()->insert(labels.begin(), labels.end());
  for (const std::string& key : parsed.values["remove"]) req.add_remove_labels(key);
  if (parsed.Has("note")) req.set_note(parsed.Get("note"));
  if (labels.empty() && req.remove_labels().empty() && !req.has_note()) {
    err << "segfill label: nothing to change (KEY=VALUE, --remove KEY or --note TEXT)\n";
    return kExitUsage;
  }
  Connection conn;
  if (const int code = conn.Connect(parsed, "label", err); code != kExitOk) return code;
  grpc::ClientContext ctx;
  conn.Prepare(&ctx);
  v1::Job job;
  if (grpc::Status s = conn.stub()->UpdateJob(&ctx, req, &job); !s.ok())
    return ReportRpcError(conn, s, err);
  if (parsed.Has("json")) {
    out << ToJson(job) << "\n";
  } else {
    PrintJobDetails(job, out);
  }
  return kExitOk;
}

int RunResubmit(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  const CommandSpec spec = WithConnection(
      {"resubmit",
       "JOB [--set PATH=VALUE]... [--name N] [--label K=V]... [--force] [--json]",
       "Submits a copy of a job's scene (as the daemon stored it, defaults resolved) with\n"
       "changes: PATH names a scene field as sweeps do (chute.feed_velocity,\n"
       "materials[0].rolling_alpha, numerics.seed), VALUE is JSON (2.5, true, \"glass\")\n"
       "or bare text. The new job keeps the old one's labels unless --label replaces them,\n"
       "and gets the label resubmitted_from=JOB.",
       {{"set", "PATH=VALUE", "change one scene field", true},
        {"name", "N", "the new job's name (default: the old one's)"},
        {"label", "K=V", "a label of the new job", true},
        {"force", "", "run even if an identical scene was computed"},
        {"json", "", "print the response as JSON"}},
       1,
       1});
  ParsedArgs parsed;
  int exit = kExitOk;
  if (!ParseOrExit(args, spec, out, err, &parsed, &exit)) return exit;
  int64_t id = 0;
  if (!JobArgument(parsed.positional[0], "resubmit", err, &id)) return kExitUsage;
  std::vector<std::pair<std::string, google::protobuf::Value>> changes;
  for (const std::string& set : parsed.values["set"]) {
    const size_t eq = set.find('=');
    if (eq == std::string::npos || eq == 0) {
      err << "segfill resubmit: --set expects PATH=VALUE, not '" << set << "'\n";
      return kExitUsage;
    }
    changes.emplace_back(set.substr(0, eq), ValueFromText(set.substr(eq + 1)));
  }
  std::map<std::string, std::string> labels;
  if (!ParseLabels(parsed.values["label"], "resubmit", err, &labels)) return kExitUsage;
  Connection conn;
  if (const int code = conn.Connect(parsed, "resubmit", err); code != kExitOk) return code;
  v1::Job old;
  {
    grpc::ClientContext ctx;
    conn.Prepare(&ctx);
    v1::GetJobRequest req;
    req.set_job_id(id);
    if (grpc::Status s = conn.stub()->GetJob(&ctx, req, &old); !s.ok())
      return ReportRpcError(conn, s, err);
  }
  // the stored scene: the run's scene.json, or the daemon's copy before it ran
  const fs::path cache = JobCacheDir(conn, old.result_job_id() ? old.result_job_id() : id);
  v1::ListArtifactsResponse list;
  if (grpc::Status s = ListJobFiles(conn, id, &list); !s.ok()) return ReportRpcError(conn, s, err);
  const auto scene_file =
      std::find_if(list.artifacts().begin(), list.artifacts().end(),
                   [](const v1::Artifact& a) { return a.path() == "scene.json"; });
  if (scene_file == list.artifacts().end()) {
    err << "segfill resubmit: job " << id << " has no scene.json\n";
    return kExitRuntime;
  }
  std::string error;
  if (grpc::Status s = FetchJobFile(conn, id, *scene_file, cache / "scene.json", &error); !s.ok())
    return ReportRpcError(conn, s, err);
  if (!error.empty()) {
    err << "segfill resubmit: " << error << "\n";
    return kExitRuntime;
  }
  v1::Scene scene;
  if (!LoadSceneFile(cache / "scene.json", &scene, &error)) {
    err << "segfill resubmit: job " << id << "'s scene: " << error << "\n";
    return kExitRuntime;
  }
  google::protobuf::Value root;
  if (!ParseJson(SceneToJson(scene), &root, &error)) {
    err << "segfill resubmit: " << error << "\n";
    return kExitRuntime;
  }
  for (const auto& [path, value] : changes) {
    if (!SetPath(&root, path, value, &error)) {
      err << "segfill resubmit: --set " << error << "\n";
      return kExitUsage;
    }
  }
  v1::SubmitJobRequest req;
  // read back strictly: a misspelt path is an unknown field with a suggestion
  if (!ParseSceneJson(JsonOf(root), req.mutable_scene(), &error)) {
    err << "segfill resubmit: " << error << "\n";
    return kExitUsage;
  }
  req.set_name(parsed.Has("name") ? parsed.Get("name") : old.name());
  if (labels.empty()) labels.insert(old.labels().begin(), old.labels().end());
  labels["resubmitted_from"] = std::to_string(id);
  for (const auto& [path, value] : changes) labels[path] = ValueText(value);
  req.mutable_labels()->insert(labels.begin(), labels.end());
  req.set_priority(old.priority());
  req.set_force(parsed.Has("force"));
  *req.mutable_client() = ThisClient();
  grpc::ClientContext ctx;
  conn.Prepare(&ctx);
  v1::SubmitJobResponse resp;
  if (grpc::Status s = conn.stub()->SubmitJob(&ctx, req, &resp); !s.ok())
    return ReportRpcError(conn, s, err);
  if (parsed.Has("json")) {
    out << ToJson(resp) << "\n";
    return kExitOk;
  }
  out << "job " << resp.job().id() << " " << StateText(resp.job().state()) << "  "
      << resp.job().name() << "  (from job " << id << ")";
  if (resp.cached()) out << "  (cached: identical scene, job " << resp.job().result_job_id() << ")";
  out << "\n";
  if (resp.has_estimate()) PrintEstimate(resp.estimate(), err);
  return kExitOk;
}

}  // namespace segfill::cli
