// segfill table: the results of many jobs (a label, a sweep, a name) grouped
// by fields, with mean, standard deviation and count of every index.
#include <fstream>
#include <iostream>
#include <sstream>

#include "service/commands.h"
#include "service/connection.h"
#include "service/group_stats.h"
#include "service/job_files.h"
#include "service/present.h"
#include "service/scene_paths.h"

namespace segfill::cli {
int RunTable(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  const CommandSpec spec = WithConnection(
      {"table",
       "[--label K=V]... [--name N] [--owner U] [--group-by FIELD]... [--json|--csv]",
       "The completed jobs that match, grouped by the values of FIELDs, with mean ± sample\n"
       "standard deviation and count of every I_seg and a_ij per group (for repeated seeds:\n"
       "group by every field but the seed). FIELD is a label key (a sweep labels each job\n"
       "with the scene paths it varies), name, owner, or else a path of the job's resolved\n"
       "scene (chute.material, numerics.seed; fetched into the cache). Without --group-by,\n"
       "all the jobs form one group.",
       {{"label", "K=V", "only jobs with this label", true},
        {"name", "N", "only jobs of this name"},
        {"owner", "U", "only jobs of this owner"},
        {"group-by", "FIELD", "a grouping field", true},
        {"json", "", "one JSON object per group (JSON Lines)"},
        {"csv", "", "long CSV: group fields, jobs, key, n, mean, sd, low_count"}},
       0,
       0});
  ParsedArgs parsed;
  int exit = kExitOk;
  if (!ParseOrExit(args, spec, out, err, &parsed, &exit)) return exit;
  if (parsed.Has("json") && parsed.Has("csv")) {
    err << "segfill table: --json and --csv exclude each other\n";
    return kExitUsage;
  }
  v1::ListJobsRequest req;
  std::map<std::string, std::string> labels;
  if (!ParseLabels(parsed.values["label"], "table", err, &labels)) return kExitUsage;
  req.mutable_labels()->insert(labels.begin(), labels.end());
  req.set_name(parsed.Get("name"));
  req.set_owner(parsed.Get("owner"));
  req.add_states(v1::JOB_STATE_COMPLETED);
  req.set_page_size(1000);
  Connection conn;
  if (const int code = conn.Connect(parsed, "table", err); code != kExitOk) return code;
  std::vector<v1::Job> jobs;
  while (true) {
    grpc::ClientContext ctx;
    conn.Prepare(&ctx);
    v1::ListJobsResponse page;
    if (grpc::Status s = conn.stub()->ListJobs(&ctx, req, &page); !s.ok())
      return ReportRpcError(conn, s, err);
    jobs.insert(jobs.end(), page.jobs().begin(), page.jobs().end());
    if (page.next_page_token().empty()) break;
    req.set_page_token(page.next_page_token());
  }
  std::reverse(jobs.begin(), jobs.end());  // oldest first
  if (jobs.empty()) {
    err << "segfill table: no completed job matches\n";
    return kExitRuntime;
  }
  const auto& fields = parsed.values["group-by"];
  std::vector<v1::Result> results(jobs.size());
  std::vector<const v1::Result*> pointers;
  std::vector<std::vector<std::string>> values;
  std::vector<std::string> keys;
  std::map<int64_t, google::protobuf::Value> scenes;  // by job, when a field is the scene's
  for (size_t k = 0; k < jobs.size(); ++k) {
    grpc::ClientContext ctx;
    conn.Prepare(&ctx);
    v1::GetResultRequest r;
    r.set_job_id(jobs[k].id());
    if (grpc::Status s = conn.stub()->GetResult(&ctx, r, &results[k]); !s.ok())
      return ReportRpcError(conn, s, err);
    pointers.push_back(&results[k]);
    auto& v = values.emplace_back();
    for (const std::string& f : fields) v.push_back(JobFieldValue(conn, jobs[k], f, &scenes));
    for (const std::string& key : IndexKeys(results[k].segregation())) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
    }
  }
  const auto groups = GroupResults(values, pointers);
  PrintGroups(fields, groups, keys,
              parsed.Has("json")  ? "json"
              : parsed.Has("csv") ? "csv"
                                  : "text",
              out);
  return kExitOk;
}

}  // namespace segfill::cli
