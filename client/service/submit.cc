// segfill submit and segfill watch.
#include <iostream>

#include "service/commands.h"
#include "service/client_info.h"
#include "service/connection.h"
#include "service/present.h"
#include "service/scene_input.h"

namespace segfill::cli {
namespace {

CommandSpec SubmitSpec() {
  CommandSpec spec{"submit",
                   "SCENE.json... [options]",
                   "Queues scenes on segfilld and prints one line per job. An identical scene\n"
                   "already computed (or queued) is returned as cached unless --force.",
                   {{"name", "NAME", "job name (default: the scene's name)"},
                    {"label", "KEY=VALUE", "a label to filter on later", true},
                    {"priority", "P", "higher runs first (default 0)"},
                    {"force", "", "run even if an identical scene was computed"},
                    {"request-id", "ID", "idempotency key: a retry with it returns the same job"},
                    {"wait", "", "follow the jobs to the end and print their results"},
                    {"quiet", "", "with --wait: no progress output (progress goes to stderr)"},
                    {"json", "", "one JSON object per job and line (JSON Lines)"}},
                   1,
                   -1};
  return WithConnection(spec);
}

CommandSpec WatchSpec() {
  CommandSpec spec{"watch",
                   "JOB",
                   "Follows a job's progress until it ends, on stderr: a progress bar with\n"
                   "phase, rate and time left on a terminal, one line per update otherwise;\n"
                   "then \"job N STATE\" on stdout.\n"
                   "Exit 0 when it completed, 3 when it failed or was cancelled.",
                   {},
                   1,
                   1};
  return WithConnection(spec);
}

// Follows a job and prints how it ended: the result (with print_result), or
// the engine's error.
int FollowJob(const Connection& conn, int64_t id, bool quiet, bool print_result, std::ostream& out,
              std::ostream& err) {
  const v1::JobState state = WatchUntilDone(conn, id, quiet, out, err);
  if (state == v1::JOB_STATE_UNSPECIFIED) return kExitRuntime;
  if (state == v1::JOB_STATE_COMPLETED) {
    if (!print_result) return kExitOk;
    grpc::ClientContext ctx;
    conn.Prepare(&ctx);
    v1::GetResultRequest req;
    req.set_job_id(id);
    v1::Result result;
    if (grpc::Status s = conn.stub()->GetResult(&ctx, req, &result); !s.ok()) {
      return ReportRpcError(conn, s, err);
    }
    PrintResult(result, out);
    return kExitOk;
  }
  grpc::ClientContext ctx;
  conn.Prepare(&ctx);
  v1::GetJobRequest req;
  req.set_job_id(id);
  v1::Job job;
  if (conn.stub()->GetJob(&ctx, req, &job).ok() && state == v1::JOB_STATE_FAILED) {
    err << "segfill: job " << id << " failed: " << job.error().code() << ": "
        << job.error().message() << "\n";
  }
  return ExitForState(state);
}

}  // namespace

int RunSubmit(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  ParsedArgs parsed;
  int exit = kExitOk;
  if (!ParseOrExit(args, SubmitSpec(), out, err, &parsed, &exit)) return exit;
  v1::SubmitJobsRequest batch;
  int priority = 0;
  if (parsed.Has("priority") && !ParseInt(parsed.Get("priority"), &priority)) {
    err << "segfill submit: --priority must be an integer\n";
    return kExitUsage;
  }
  std::map<std::string, std::string> labels;
  if (!ParseLabels(parsed.values["label"], "submit", err, &labels)) return kExitUsage;
  for (size_t k = 0; k < parsed.positional.size(); ++k) {
    v1::SubmitJobRequest& r = *batch.add_jobs();
    std::string error;
    *r.mutable_client() = ThisClient();
    if (!LoadSceneForSubmit(parsed.positional[k], r.mutable_scene(), &error,
                            r.mutable_particles_sha256())) {
      err << "segfill submit: " << error << "\n";
      return kExitUsage;
    }
    r.set_name(parsed.Get("name"));
    r.mutable_labels()->insert(labels.begin(), labels.end());
    r.set_priority(priority);
    r.set_force(parsed.Has("force"));
    if (parsed.Has("request-id")) {
      std::string id = parsed.Get("request-id");
      if (parsed.positional.size() > 1) id.append("#").append(std::to_string(k));
      r.set_client_request_id(id);
    }
  }
  Connection conn;
  if (const int code = conn.Connect(parsed, "submit", err); code != kExitOk) return code;
  v1::SubmitJobsResponse responses;
  grpc::ClientContext ctx;
  conn.Prepare(&ctx);
  grpc::Status status;
  if (batch.jobs_size() == 1) {
    status = conn.stub()->SubmitJob(&ctx, batch.jobs(0), responses.add_jobs());
  } else {
    status = conn.stub()->SubmitJobs(&ctx, batch, &responses);
  }
  if (!status.ok()) return ReportRpcError(conn, status, err);
  for (const auto& r : responses.jobs()) {
    if (parsed.Has("json")) {
      out << ToJson(r) << "\n";
      continue;
    }
    out << "job " << r.job().id() << " " << StateText(r.job().state()) << "  " << r.job().name();
    if (r.cached()) out << "  (cached: identical scene)";
    if (r.duplicate_request()) out << "  (same request id as before)";
    out << "\n";
    if (r.has_estimate()) PrintEstimate(r.estimate(), err);
  }
  if (!parsed.Has("wait")) return kExitOk;
  int worst = kExitOk;
  for (const auto& r : responses.jobs()) {
    worst = std::max(worst, FollowJob(conn, r.job().id(), parsed.Has("quiet"), true, out, err));
  }
  return worst;
}

int RunWatch(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  ParsedArgs parsed;
  int exit = kExitOk;
  if (!ParseOrExit(args, WatchSpec(), out, err, &parsed, &exit)) return exit;
  int64_t id = 0;
  if (!ParseJobId(parsed.positional[0], &id)) {
    err << "segfill watch: JOB must be a job number, not " << parsed.positional[0] << "\n";
    return kExitUsage;
  }
  Connection conn;
  if (const int code = conn.Connect(parsed, "watch", err); code != kExitOk) return code;
  return FollowJob(conn, id, false, false, out, err);
}

}  // namespace segfill::cli
