// segfill status, list, result and cancel.
#include <ctime>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "service/commands.h"
#include "service/connection.h"
#include "service/present.h"

namespace segfill::cli {
namespace {

// Parses args, reaches segfilld; false with *exit set when it cannot.
bool Begin(std::span<const std::string> args, const CommandSpec& spec, std::ostream& out,
           std::ostream& err, ParsedArgs* parsed, Connection* conn, int* exit) {
  if (!ParseOrExit(args, spec, out, err, parsed, exit)) return false;
  *exit = conn->Connect(*parsed, spec.name, err);
  return *exit == kExitOk;
}

bool JobArg(const std::string& text, const std::string& command, std::ostream& err, int64_t* id) {
  if (ParseJobId(text, id)) return true;
  err << "segfill " << command << ": JOB must be a job number, not " << text << "\n";
  return false;
}

std::string Age(int64_t ms) {
  if (ms <= 0) return "-";
  const std::time_t secs = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  localtime_r(&secs, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  return buf;
}

}  // namespace

int RunStatus(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  const CommandSpec spec =
      WithConnection({"status",
                      "[JOB] [--json]",
                      "Without JOB: the server (version, workers, queue). With JOB: that job.",
                      {{"json", "", "print as JSON"}},
                      0,
                      1});
  ParsedArgs parsed;
  Connection conn;
  int exit = kExitOk;
  if (!Begin(args, spec, out, err, &parsed, &conn, &exit)) return exit;
  grpc::ClientContext ctx;
  conn.Prepare(&ctx);
  if (parsed.positional.empty()) {
    v1::ServerInfo info;
    const grpc::Status s = conn.stub()->GetServerInfo(&ctx, {}, &info);
    if (!s.ok()) return ReportRpcError(conn, s, err);
    if (parsed.Has("json")) {
      out << ToJson(info) << "\n";
      return kExitOk;
    }
    out << "server:     " << conn.address() << " (segfilld " << info.version() << ", engine "
        << info.engine_version() << ")\n"
        << "workers:    " << info.workers() << " x " << info.threads_per_job()
        << " threads per job (0 = cores / workers)\n"
        << "jobs:       " << info.queued() << " queued, " << info.running() << " running, "
        << info.completed() << " completed, " << info.failed() << " failed, " << info.cancelled()
        << " cancelled\n"
        << "limits:     per job " << info.limits().max_particles() << " particles, "
        << info.limits().max_simulated_time() << " s simulated, " << info.limits().max_steps()
        << " steps, " << info.limits().max_particle_steps() << " particle-steps, "
        << info.limits().max_memory_bytes() / (1 << 20) << " MiB of memory, "
        << info.limits().max_output_files() << " output files, "
        << info.limits().max_output_bytes() / (1 << 20) << " MiB of files\n"
        << "            per call " << info.limits().max_batch_jobs() << " jobs, "
        << info.limits().max_message_bytes() / (1 << 20) << " MiB\n"
        << "you:        " << info.user() << " (" << info.role() << ")\n";
    return kExitOk;
  }
  v1::GetJobRequest req;
  int64_t id = 0;
  if (!JobArg(parsed.positional[0], "status", err, &id)) return kExitUsage;
  req.set_job_id(id);
  v1::Job job;
  const grpc::Status s = conn.stub()->GetJob(&ctx, req, &job);
  if (!s.ok()) return ReportRpcError(conn, s, err);
  if (parsed.Has("json")) {
    out << ToJson(job) << "\n";
  } else {
    PrintJobDetails(job, out);
  }
  return kExitOk;
}

int RunList(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  const CommandSpec spec =
      WithConnection({"list",
                      "[options]",
                      "Jobs, newest first.",
                      {{"state", "STATE", "queued, running, completed, failed or cancelled", true},
                       {"label", "KEY=VALUE", "only jobs with this label", true},
                       {"name", "NAME", "only jobs of this name"},
                       {"owner", "USER", "only jobs of this owner"},
                       {"limit", "N", "at most N jobs (default 50)"},
                       {"all", "", "every matching job (pages through)"},
                       {"json", "", "one JSON object per job and line (JSON Lines)"}},
                      0,
                      0});
  ParsedArgs parsed;
  Connection conn;
  int exit = kExitOk;
  if (!Begin(args, spec, out, err, &parsed, &conn, &exit)) return exit;
  v1::ListJobsRequest req;
  for (const auto& name : parsed.values["state"]) {
    v1::JobState state = v1::JOB_STATE_UNSPECIFIED;
    for (int k = v1::JOB_STATE_QUEUED; k <= v1::JOB_STATE_CANCELLED; ++k) {
      if (StateText(static_cast<v1::JobState>(k)) == name) state = static_cast<v1::JobState>(k);
    }
    if (state == v1::JOB_STATE_UNSPECIFIED) {
      err << "segfill list: unknown state " << name << "\n";
      return kExitUsage;
    }
    req.add_states(state);
  }
  std::map<std::string, std::string> labels;
  if (!ParseLabels(parsed.values["label"], "list", err, &labels)) return kExitUsage;
  req.mutable_labels()->insert(labels.begin(), labels.end());
  req.set_name(parsed.Get("name"));
  req.set_owner(parsed.Get("owner"));
  int limit = 50;
  if (parsed.Has("limit") && (!ParseInt(parsed.Get("limit"), &limit) || limit <= 0)) {
    err << "segfill list: --limit must be a positive integer\n";
    return kExitUsage;
  }
  const bool all = parsed.Has("all");
  const bool json = parsed.Has("json");
  bool header = json;  // printed once the first page arrived
  const auto print_header = [&] {
    if (header) return;
    header = true;
    out << std::left << std::setw(7) << "JOB" << std::setw(11) << "STATE" << std::setw(7) << "PRI"
        << std::setw(12) << "OWNER" << std::setw(8) << "DONE" << std::setw(21) << "SUBMITTED"
        << "NAME\n";
  };
  int shown = 0;
  while (all || shown < limit) {
    req.set_page_size(all ? 1000 : std::min(1000, limit - shown));
    grpc::ClientContext ctx;
    conn.Prepare(&ctx);
    v1::ListJobsResponse resp;
    const grpc::Status s = conn.stub()->ListJobs(&ctx, req, &resp);
    if (!s.ok()) return ReportRpcError(conn, s, err);
    print_header();
    for (const v1::Job& job : resp.jobs()) {
      ++shown;
      if (json) {
        out << ToJson(job) << "\n";
        continue;
      }
      std::ostringstream done;
      done << std::fixed << std::setprecision(0) << 100.0 * job.progress().fraction() << "%";
      out << std::left << std::setw(7) << job.id() << std::setw(11) << StateText(job.state())
          << std::setw(7) << job.priority() << std::setw(12) << job.owner() << std::setw(8)
          << done.str() << std::setw(21) << Age(job.submitted_at_ms()) << job.name() << "\n";
    }
    if (resp.next_page_token().empty()) break;
    req.set_page_token(resp.next_page_token());
  }
  return kExitOk;
}

int RunResult(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  const CommandSpec spec = WithConnection(
      {"result",
       "JOB [--json|--csv]",
       "The segregation result of a completed job: I_seg per size class, the\n"
       "percolation indices a_ij and the run statistics.",
       {{"json", "", "the whole result (indices, maps, statistics) as JSON"},
        {"csv", "", "key,quantity,i,j,first,last,d_low,d_high,count,low_count,value rows"}},
       1,
       1});
  ParsedArgs parsed;
  Connection conn;
  int exit = kExitOk;
  if (!Begin(args, spec, out, err, &parsed, &conn, &exit)) return exit;
  if (parsed.Has("json") && parsed.Has("csv")) {
    err << "segfill result: --json or --csv, not both\n";
    return kExitUsage;
  }
  v1::GetResultRequest req;
  int64_t id = 0;
  if (!JobArg(parsed.positional[0], "result", err, &id)) return kExitUsage;
  req.set_job_id(id);
  grpc::ClientContext ctx;
  conn.Prepare(&ctx);
  v1::Result result;
  const grpc::Status s = conn.stub()->GetResult(&ctx, req, &result);
  if (!s.ok()) return ReportRpcError(conn, s, err);
  if (parsed.Has("json")) {
    out << ToJson(result) << "\n";
  } else if (parsed.Has("csv")) {
    PrintResultCsv(result, out);
  } else {
    PrintResult(result, out);
  }
  return kExitOk;
}

int RunCancel(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  const CommandSpec spec =
      WithConnection({"cancel",
                      "JOB...",
                      "Cancels queued or running jobs (your own; an admin: any). A running job\n"
                      "stops within about a second.",
                      {},
                      1,
                      -1});
  ParsedArgs parsed;
  Connection conn;
  int exit = kExitOk;
  if (!Begin(args, spec, out, err, &parsed, &conn, &exit)) return exit;
  std::vector<int64_t> ids;
  for (const auto& text : parsed.positional) {
    if (!JobArg(text, "cancel", err, &ids.emplace_back())) return kExitUsage;
  }
  for (int64_t id : ids) {
    grpc::ClientContext ctx;
    conn.Prepare(&ctx);
    v1::CancelJobRequest req;
    req.set_job_id(id);
    v1::Job job;
    const grpc::Status s = conn.stub()->CancelJob(&ctx, req, &job);
    if (!s.ok()) {
      exit = ReportRpcError(conn, s, err);
      continue;
    }
    PrintJobLine(job, out);
  }
  return exit;
}

}  // namespace segfill::cli
