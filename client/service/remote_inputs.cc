// segfill analyze JOB, segfill report JOB... | --label K=V [--group-by F] and segfill trace
// summarize JOB: the offline commands on a daemon's jobs. The job's files
// are fetched into the cache (job_files.h) and the offline command runs on
// them, with the job's own analysis settings unless the command line gives
// others.
#include <algorithm>
#include <charconv>
#include <iostream>
#include <map>

#include "engine/scene_io.h"
#include "offline/commands.h"
#include "service/commands.h"
#include "service/connection.h"
#include "service/job_files.h"
#include "service/present.h"

namespace segfill::cli {
namespace {

namespace fs = std::filesystem;

std::string Shortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

bool HasOption(std::span<const std::string> args, const std::string& name) {
  return std::any_of(args.begin(), args.end(), [&](const std::string& a) {
    return a == "--" + name || a.rfind("--" + name + "=", 0) == 0;
  });
}

// The connection options of args, to open a Connection with.
bool ConnectFrom(std::span<const std::string> args, const std::string& command, std::ostream& err,
                 Connection* conn) {
  CommandSpec spec = WithConnection({command, "", "", {}, 0, -1});
  std::vector<std::string> conn_args;
  for (size_t k = 0; k < args.size(); ++k) {
    for (const char* name : {"server", "token", "ca"}) {
      const std::string flag = std::string("--") + name;
      if (args[k] == flag && k + 1 < args.size()) {
        conn_args.insert(conn_args.end(), {args[k], args[k + 1]});
      } else if (args[k].rfind(flag + "=", 0) == 0) {
        conn_args.push_back(args[k]);
      }
    }
  }
  ParsedArgs parsed;
  std::string error;
  if (!ParseArgs(conn_args, spec, &parsed, &error)) {
    err << "segfill " << command << ": " << error << "\n";
    return false;
  }
  return conn->Connect(parsed, command, err) == kExitOk;
}

// The analysis flags a job's scene implies (only those the user did not give).
std::vector<std::string> SceneAnalysisArgs(const v1::Scene& scene,
                                           std::span<const std::string> given) {
  const v1::Analysis& an = scene.analysis();
  std::vector<std::string> out;
  auto add = [&](const std::string& name, const std::string& value) {
    if (!HasOption(given, name)) out.insert(out.end(), {"--" + name, value});
  };
  add("x-range", Shortest(an.has_x_min() ? an.x_min() : 0.0) + "," +
                     Shortest(an.has_x_max() ? an.x_max() : scene.container().width()));
  if (an.class_edges_size() > 0) {
    std::string edges;
    for (double e : an.class_edges()) {
      if (!edges.empty()) edges += ',';
      edges += Shortest(e * 1e3);
    }
    add("classes-mm", edges);
  }
  if (an.x_sections() > 0) add("x-sections", std::to_string(an.x_sections()));
  if (an.z_sections() > 0) add("z-sections", std::to_string(an.z_sections()));
  if (an.ranges_size() > 0) {
    std::string ranges;
    for (const auto& r : an.ranges()) {
      if (!ranges.empty()) ranges += ',';
      ranges += std::to_string(r.first());
      ranges += '-';
      ranges += std::to_string(r.last());
    }
    add("ranges", ranges);
  }
  if (an.normalization() == v1::NORMALIZATION_TOTAL) add("normalization", "total");
  return out;
}

// Drops the connection options (the offline commands do not take them).
std::vector<std::string> WithoutConnection(std::span<const std::string> args) {
  std::vector<std::string> out;
  for (size_t k = 0; k < args.size(); ++k) {
    if (args[k] == "--server" || args[k] == "--token" || args[k] == "--ca") {
      ++k;
      continue;
    }
    if (args[k].rfind("--server=", 0) == 0 || args[k].rfind("--token=", 0) == 0 ||
        args[k].rfind("--ca=", 0) == 0)
      continue;
    out.push_back(args[k]);
  }
  return out;
}

// A placeholder for the k-th fetched job among report's inputs.
std::string InputMark(size_t k) {
  std::string mark(1, '\x01');
  mark += std::to_string(k);
  return mark;
}

// The first argument that is not an option or an option's value.
int FirstPositional(std::span<const std::string> args) {
  static const std::vector<std::string> flags = {"--json", "--help", "-h"};
  for (size_t k = 0; k < args.size(); ++k) {
    if (args[k].rfind("--", 0) != 0) return static_cast<int>(k);
    if (args[k].find('=') == std::string::npos &&
        std::find(flags.begin(), flags.end(), args[k]) == flags.end())
      ++k;  // its value
  }
  return -1;
}

}  // namespace

int RunAnalyzeAnywhere(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  const int at = FirstPositional(args);
  int64_t id = 0;
  if (at < 0 || !NamesJob(args[at], &id)) return RunAnalyze(WithoutConnection(args), out, err);
  Connection conn;
  if (!ConnectFrom(args, "analyze", err, &conn)) return kExitRuntime;
  fs::path dir;
  std::string error;
  if (grpc::Status s = FetchResultFiles(conn, id, &dir, &error); !s.ok())
    return ReportRpcError(conn, s, err);
  if (!error.empty()) {
    err << "segfill analyze: " << error << "\n";
    return kExitRuntime;
  }
  v1::Scene scene;
  if (!LoadSceneFile(dir / "scene.json", &scene, &error)) {
    err << "segfill analyze: job " << id << "'s scene: " << error << "\n";
    return kExitRuntime;
  }
  std::vector<std::string> local = WithoutConnection(args);
  const int pos = FirstPositional(local);
  local[static_cast<size_t>(pos)] = (dir / "bed.csv").string();
  const auto implied = SceneAnalysisArgs(scene, local);
  local.insert(local.end(), implied.begin(), implied.end());
  return RunAnalyze(local, out, err);
}

int RunTraceAnywhere(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  // segfill trace summarize JOB: the job's traces.csv, fetched
  const bool summarize = !args.empty() && args[0] == "summarize";
  const int at = summarize ? FirstPositional(args.subspan(1)) : -1;
  int64_t id = 0;
  if (at < 0 || !NamesJob(args[static_cast<size_t>(at) + 1], &id))
    return RunTrace(WithoutConnection(args), out, err);
  Connection conn;
  if (!ConnectFrom(args, "trace", err, &conn)) return kExitRuntime;
  fs::path dir;
  std::string error;
  const auto traces = [](const std::string& path) { return path == "traces.csv"; };
  if (grpc::Status s = FetchCompletedJobFiles(conn, id, traces, "its traces", &dir, &error);
      !s.ok())
    return ReportRpcError(conn, s, err);
  if (!error.empty()) {
    err << "segfill trace: " << error << "\n";
    return kExitRuntime;
  }
  if (!fs::exists(dir / "traces.csv")) {
    err << "segfill trace: job " << id
        << " kept no traces.csv: its scene traces no contact (output.traces, docs/outputs.md)\n";
    return kExitRuntime;
  }
  std::vector<std::string> local = WithoutConnection(args);
  const int pos = FirstPositional(std::span<const std::string>(local).subspan(1));
  local[static_cast<size_t>(pos) + 1] = (dir / "traces.csv").string();
  return RunTrace(local, out, err);
}

int RunReportAnywhere(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  // job numbers and --label K=V (jobs of the daemon) become fetched result
  // folders; with --group-by the jobs with the same values of the fields are
  // one material, named by the plain --label NAMEs in the groups' order
  std::map<std::string, std::string> select;
  std::vector<int64_t> jobs;
  std::vector<std::string> rest;
  std::vector<std::string> group_by;
  std::vector<std::string> names;  // plain --label NAME, in order
  bool remote = false;
  bool local_input = false;
  for (size_t k = 0; k < args.size(); ++k) {
    const std::string& a = args[k];
    const bool label = a == "--label" && k + 1 < args.size();
    if (label && args[k + 1].find('=') != std::string::npos) {
      const std::string& kv = args[++k];
      select[kv.substr(0, kv.find('='))] = kv.substr(kv.find('=') + 1);
      remote = true;
      continue;
    }
    if (a == "--group-by" && k + 1 < args.size()) {
      group_by.push_back(args[++k]);
      continue;
    }
    if (label) names.push_back(args[k + 1]);
    if (a.rfind("--", 0) == 0) {
      rest.push_back(a);
      const bool takes_value = a.find('=') == std::string::npos && a != "--help" && a != "-h";
      if (takes_value && k + 1 < args.size()) rest.push_back(args[++k]);
      continue;
    }
    int64_t id = 0;
    if (NamesJob(a, &id)) {
      jobs.push_back(id);
      remote = true;
      rest.push_back(InputMark(jobs.size() - 1));  // its place among the inputs
      continue;
    }
    local_input = true;
    rest.push_back(a);
  }
  if (!group_by.empty() && (!remote || local_input)) {
    err << "segfill report: --group-by groups a daemon's jobs (job numbers or --label K=V), "
           "not files\n";
    return kExitUsage;
  }
  if (!remote) return RunReport(WithoutConnection(args), out, err);
  Connection conn;
  if (!ConnectFrom(args, "report", err, &conn)) return kExitRuntime;
  std::vector<v1::Job> listed;  // the jobs the labels select
  if (!select.empty()) {
    v1::ListJobsRequest req;
    req.mutable_labels()->insert(select.begin(), select.end());
    req.add_states(v1::JOB_STATE_COMPLETED);
    req.set_page_size(1000);
    grpc::ClientContext ctx;
    conn.Prepare(&ctx);
    v1::ListJobsResponse page;
    if (grpc::Status s = conn.stub()->ListJobs(&ctx, req, &page); !s.ok())
      return ReportRpcError(conn, s, err);
    if (page.jobs().empty()) {
      err << "segfill report: no completed job has those labels\n";
      return kExitRuntime;
    }
    for (auto it = page.jobs().rbegin(); it != page.jobs().rend(); ++it) {
      jobs.push_back(it->id());
      listed.push_back(*it);
      rest.push_back(InputMark(jobs.size() - 1));
    }
  }
  std::vector<fs::path> dirs(jobs.size());
  for (size_t k = 0; k < jobs.size(); ++k) {
    std::string error;
    if (grpc::Status s = FetchResultFiles(conn, jobs[k], &dirs[k], &error); !s.ok())
      return ReportRpcError(conn, s, err);
    if (!error.empty()) {
      err << "segfill report: " << error << "\n";
      return kExitRuntime;
    }
  }
  if (!group_by.empty()) {
    // the inputs in the groups' order, each labelled with its group's name
    const size_t given = jobs.size() - listed.size();
    std::vector<v1::Job> all(given);
    for (size_t k = 0; k < given; ++k) {
      grpc::ClientContext ctx;
      conn.Prepare(&ctx);
      v1::GetJobRequest req;
      req.set_job_id(jobs[k]);
      if (grpc::Status s = conn.stub()->GetJob(&ctx, req, &all[k]); !s.ok())
        return ReportRpcError(conn, s, err);
    }
    all.insert(all.end(), listed.begin(), listed.end());
    std::map<int64_t, google::protobuf::Value> scenes;
    std::vector<std::string> group_names;
    std::vector<std::vector<size_t>> members;
    for (size_t k = 0; k < all.size(); ++k) {
      std::string name;
      for (const std::string& f : group_by) {
        name += (name.empty() ? "" : ", ") + f + "=" + JobFieldValue(conn, all[k], f, &scenes);
      }
      const auto it = std::find(group_names.begin(), group_names.end(), name);
      if (it == group_names.end()) {
        group_names.push_back(name);
        members.push_back({k});
      } else {
        members[static_cast<size_t>(it - group_names.begin())].push_back(k);
      }
    }
    if (names.size() > group_names.size()) {
      err << "segfill report: " << names.size() << " labels for " << group_names.size()
          << " groups\n";
      return kExitUsage;
    }
    std::vector<std::string> grouped;
    for (size_t k = 0; k < rest.size(); ++k) {
      if (rest[k] == "--label") {
        ++k;  // the group names, given below
      } else if (rest[k].empty() || rest[k][0] != '\x01') {
        grouped.push_back(rest[k]);
      }
    }
    for (size_t g = 0; g < members.size(); ++g) {
      for (size_t k : members[g]) {
        grouped.push_back(dirs[k].string());
        grouped.insert(grouped.end(), {"--label", g < names.size() ? names[g] : group_names[g]});
      }
    }
    return RunReport(WithoutConnection(grouped), out, err);
  }
  for (std::string& a : rest) {
    if (!a.empty() && a[0] == '\x01') a = dirs[std::stoul(a.substr(1))].string();
  }
  return RunReport(WithoutConnection(rest), out, err);
}

}  // namespace segfill::cli
