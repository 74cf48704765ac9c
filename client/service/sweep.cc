// segfill sweep: a parameter grid or list over scene fields, submitted as one
// batch, waited for, and summarised as one table of I_seg and a_ij.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "engine/scene_io.h"
#include "service/client_info.h"
#include "service/commands.h"
#include "service/connection.h"
#include "service/group_stats.h"
#include "service/job_wait.h"
#include "service/present.h"
#include "service/scene_input.h"
#include "service/scene_paths.h"

namespace segfill::cli {
namespace {

using google::protobuf::Value;
namespace fs = std::filesystem;

const char* const kDescription =
    "Runs a scene over a parameter grid or list and prints one table of I_seg\n"
    "per size class and a_ij per variant. SWEEP.json:\n"
    "  {\"name\": \"velocity-study\",\n"
    "   \"scene\": \"base.json\",            (a file next to SWEEP.json, or an object)\n"
    "   \"grid\": {\"chute.material\": [\"alumina\", \"glass\"],\n"
    "            \"chute.feed_velocity\": [0.5, 1.0, 2.0]},\n"
    "   \"list\": [{\"numerics.seed\": 1}, {\"numerics.seed\": 2}]}\n"
    "Paths use the scene's field names (snake_case) and [k] for list entries;\n"
    "every list entry is combined with every grid point. Each job gets the\n"
    "labels sweep=NAME and PATH=VALUE. The table leaves out indices without a\n"
    "value in any variant (empty classes); --json has them all.";

struct Variant {
  std::vector<std::pair<std::string, Value>> values;  // path -> value
  v1::Scene scene;
};

// The variants of the sweep file, scenes built; false with *error.
bool ExpandSweep(const fs::path& file, std::string* name, std::vector<Variant>* variants,
                 std::string* error) {
  std::ifstream in(file);
  if (!in) {
    *error = "cannot open sweep file " + file.string() + ": " + std::strerror(errno);
    return false;
  }
  std::stringstream text;
  text << in.rdbuf();
  Value sweep;
  if (!ParseJson(text.str(), &sweep, error) || sweep.kind_case() != Value::kStructValue) {
    *error = file.string() + ": not a JSON object" + (error->empty() ? "" : ": " + *error);
    return false;
  }
  const auto& top = sweep.struct_value().fields();
  for (const auto& [key, v] : top) {
    if (key != "name" && key != "scene" && key != "grid" && key != "list") {
      *error = file.string() + ": unknown key \"" + key + "\" (name, scene, grid, list)";
      return false;
    }
  }
  *name = top.contains("name") ? top.at("name").string_value() : file.stem().string();
  fs::path scene_dir = file.parent_path();
  Value base;
  if (!top.contains("scene")) {
    *error = file.string() + ": \"scene\" is required";
    return false;
  }
  if (top.at("scene").kind_case() == Value::kStringValue) {
    const fs::path scene_file = scene_dir / top.at("scene").string_value();
    v1::Scene scene;
    if (!LoadSceneFile(scene_file, &scene, error)) return false;
    scene_dir = scene_file.parent_path();
    if (!ParseJson(SceneToJson(scene), &base, error)) return false;
  } else {
    base = top.at("scene");
  }
  // list entries (or one empty entry) times the grid, keys in sorted order
  std::vector<std::vector<std::pair<std::string, Value>>> points(1);
  if (top.contains("list")) {
    points.clear();
    for (const Value& entry : top.at("list").list_value().values()) {
      auto& p = points.emplace_back();
      for (const auto& [path, v] : entry.struct_value().fields()) p.emplace_back(path, v);
      std::sort(p.begin(), p.end(), [](auto& a, auto& b) { return a.first < b.first; });
    }
  }
  if (top.contains("grid")) {
    std::vector<std::string> keys;
    for (const auto& [path, v] : top.at("grid").struct_value().fields()) keys.push_back(path);
    std::sort(keys.begin(), keys.end());
    for (const std::string& path : keys) {
      const Value& axis = top.at("grid").struct_value().fields().at(path);
      if (axis.kind_case() != Value::kListValue || axis.list_value().values_size() == 0) {
        *error = file.string() + ": grid." + path + " must be a non-empty list";
        return false;
      }
      std::vector<std::vector<std::pair<std::string, Value>>> next;
      for (const auto& p : points) {
        for (const Value& v : axis.list_value().values()) {
          next.push_back(p);
          next.back().emplace_back(path, v);
        }
      }
      points = std::move(next);
    }
  }
  for (size_t k = 0; k < points.size(); ++k) {
    Variant& variant = variants->emplace_back();
    variant.values = points[k];
    Value scene = base;
    for (const auto& [path, v] : points[k]) {
      if (!SetPath(&scene, path, v, error)) return false;
    }
    if (!ParseSceneJson(JsonOf(scene), &variant.scene, error) ||
        !InlineParticles(scene_dir, &variant.scene, error)) {
      *error = "variant " + std::to_string(k + 1) + ": " + *error;
      return false;
    }
  }
  return true;
}

// Variants that differ only in numerics.seed repeat one setting: their mean
// ± sd per setting, when any setting ran more than once.
void PrintSeedStatistics(const std::vector<Variant>& variants,
                         const std::vector<std::optional<v1::Result>>& results, std::ostream& out) {
  std::vector<std::string> fields;
  for (const auto& [path, v] : variants.front().values) {
    if (path != "numerics.seed") fields.push_back(path);
  }
  std::vector<std::vector<std::string>> values;
  std::vector<const v1::Result*> done;
  std::vector<std::string> keys;
  for (size_t k = 0; k < variants.size(); ++k) {
    if (!results[k]) continue;
    auto& v = values.emplace_back();
    for (const auto& [path, value] : variants[k].values) {
      if (path != "numerics.seed") v.push_back(ValueText(value));
    }
    done.push_back(&*results[k]);
    for (const std::string& key : IndexKeys(results[k]->segregation())) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
    }
  }
  const auto groups = GroupResults(values, done);
  if (std::none_of(groups.begin(), groups.end(),
                   [](const ResultGroup& g) { return g.job_ids.size() > 1; }))
    return;
  out << "\nover seeds:\n";
  PrintGroups(fields, groups, keys, "text", out);
}

std::string Number(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

}  // namespace

int RunSweep(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  CommandSpec spec{"sweep",
                   "SWEEP.json [options]",
                   kDescription,
                   {{"json", "", "one JSON object per variant (JSON Lines, for scripts)"},
                    {"force", "", "run even scenes computed before"},
                    {"priority", "P", "priority of every job (default 0)"},
                    {"no-wait", "", "submit and print the job numbers only"}},
                   1,
                   1};
  spec = WithConnection(spec);
  ParsedArgs parsed;
  int exit = kExitOk;
  if (!ParseOrExit(args, spec, out, err, &parsed, &exit)) return exit;
  int priority = 0;
  if (parsed.Has("priority") && !ParseInt(parsed.Get("priority"), &priority)) {
    err << "segfill sweep: --priority must be an integer\n";
    return kExitUsage;
  }
  std::string name, error;
  std::vector<Variant> variants;
  if (!ExpandSweep(parsed.positional[0], &name, &variants, &error)) {
    err << "segfill sweep: " << error << "\n";
    return kExitUsage;
  }
  Connection conn;
  if (const int code = conn.Connect(parsed, "sweep", err); code != kExitOk) return code;
  v1::SubmitJobsRequest batch;
  for (size_t k = 0; k < variants.size(); ++k) {
    v1::SubmitJobRequest& r = *batch.add_jobs();
    *r.mutable_scene() = variants[k].scene;
    *r.mutable_client() = ThisClient();
    r.set_name(name + "[" + std::to_string(k + 1) + "]");
    (*r.mutable_labels())["sweep"] = name;
    for (const auto& [path, v] : variants[k].values) (*r.mutable_labels())[path] = ValueText(v);
    r.set_priority(priority);
    r.set_force(parsed.Has("force"));
  }
  v1::SubmitJobsResponse submitted;
  {
    grpc::ClientContext ctx;
    conn.Prepare(&ctx, 120);
    const grpc::Status s = conn.stub()->SubmitJobs(&ctx, batch, &submitted);
    if (!s.ok()) return ReportRpcError(conn, s, err);
  }
  if (parsed.Has("no-wait")) {
    for (const auto& r : submitted.jobs()) PrintJobLine(r.job(), out);
    return kExitOk;
  }
  // wait for every job
  const bool tty = isatty(STDERR_FILENO) && !parsed.Has("json");
  std::vector<v1::Job> jobs;
  for (const auto& r : submitted.jobs()) jobs.push_back(r.job());
  if (grpc::Status s = WaitForJobs(conn, &jobs, "sweep " + name, tty, err); !s.ok()) {
    return ReportRpcError(conn, s, err);
  }
  std::vector<std::optional<v1::Result>> results(jobs.size());
  for (size_t k = 0; k < jobs.size(); ++k) {
    if (jobs[k].state() != v1::JOB_STATE_COMPLETED) {
      exit = kExitJobFailed;
      continue;
    }
    grpc::ClientContext ctx;
    conn.Prepare(&ctx);
    v1::GetResultRequest req;
    req.set_job_id(jobs[k].id());
    v1::Result result;
    const grpc::Status s = conn.stub()->GetResult(&ctx, req, &result);
    if (!s.ok()) return ReportRpcError(conn, s, err);
    results[k] = std::move(result);
  }

  if (parsed.Has("json")) {  // JSON Lines: one object per variant
    for (size_t k = 0; k < jobs.size(); ++k) {
      google::protobuf::Struct values;
      for (const auto& [path, v] : variants[k].values) (*values.mutable_fields())[path] = v;
      out << "{\"variant\":" << k + 1 << ",\"job_id\":" << jobs[k].id()
          << ",\"state\":" << analysis::JsonString(StateText(jobs[k].state()))
          << ",\"cached\":" << (submitted.jobs(static_cast<int>(k)).cached() ? "true" : "false")
          << ",\"values\":" << JsonOf(values);
      if (results[k]) {
        out << ",\"segregation\":" << analysis::SegregationJson(results[k]->segregation());
      } else if (jobs[k].state() == v1::JOB_STATE_FAILED) {
        out << ",\"error\":"
            << analysis::JsonString(jobs[k].error().code() + ": " + jobs[k].error().message());
      }
      out << "}\n";
    }
    return exit;
  }

  // the table: variant values, job, state, I_seg per class, a_ij per range
  std::vector<std::string> header = {"#"};
  for (const auto& [path, v] : variants.front().values) header.push_back(path);
  header.insert(header.end(), {"job", "state"});
  const v1::Result* first = nullptr;
  for (const auto& r : results) {
    if (r) first = &*r;
    if (first) break;
  }
  if (first) {
    for (int c = 0; c < first->segregation().classes_size(); ++c) {
      header.push_back(SegregationKey(c + 1));
    }
    for (const auto& p : first->segregation().percolation()) header.push_back(PercolationKey(p));
  }
  std::vector<std::vector<std::string>> cells;
  for (size_t k = 0; k < jobs.size(); ++k) {
    auto& row = cells.emplace_back();
    row.push_back(std::to_string(k + 1));
    for (const auto& [path, v] : variants[k].values) row.push_back(ValueText(v));
    row.push_back(std::to_string(jobs[k].id()));
    row.push_back(StateText(jobs[k].state()));
    if (!results[k]) continue;
    for (const auto& c : results[k]->segregation().classes()) {
      // a low-count class's index is noise: marked with '*'
      row.push_back(c.has_segregation_index()
                        ? Number(c.segregation_index(), 2) + (c.low_count() ? "*" : "")
                        : "-");
    }
    for (const auto& p : results[k]->segregation().percolation()) {
      row.push_back(p.has_a() ? Number(p.a(), 4) + (p.low_count() ? "*" : "") : "-");
    }
  }
  // leave out index columns without a single value (empty classes)
  const size_t fixed = 3 + variants.front().values.size();
  for (size_t c = header.size(); c-- > fixed;) {
    const bool empty = std::all_of(cells.begin(), cells.end(), [&](const auto& row) {
      return c >= row.size() || row[c] == "-";
    });
    if (!empty) continue;
    header.erase(header.begin() + static_cast<std::ptrdiff_t>(c));
    for (auto& row : cells) {
      if (c < row.size()) row.erase(row.begin() + static_cast<std::ptrdiff_t>(c));
    }
  }
  std::vector<size_t> width(header.size());
  for (size_t c = 0; c < header.size(); ++c) width[c] = header[c].size();
  for (const auto& row : cells) {
    for (size_t c = 0; c < row.size() && c < width.size(); ++c) {
      width[c] = std::max(width[c], row[c].size());
    }
  }
  auto print_row = [&](const std::vector<std::string>& row) {
    for (size_t c = 0; c < row.size() && c < width.size(); ++c) {
      out << std::left << std::setw(static_cast<int>(width[c]) + 2) << row[c];
    }
    out << "\n";
  };
  out << "sweep " << name << ": " << jobs.size() << " variants\n";
  print_row(header);
  for (const auto& row : cells) print_row(row);
  const bool any_low = std::any_of(results.begin(), results.end(), [](const auto& r) {
    return r && std::any_of(r->segregation().classes().begin(), r->segregation().classes().end(),
                            [](const v1::SizeClass& c) { return c.low_count(); });
  });
  if (any_low) out << "* low count: too few particles in the class for a meaningful index\n";
  PrintSeedStatistics(variants, results, out);
  for (size_t k = 0; k < jobs.size(); ++k) {
    if (jobs[k].state() == v1::JOB_STATE_FAILED) {
      err << "segfill: variant " << k + 1 << " (job " << jobs[k].id()
          << ") failed: " << jobs[k].error().code() << ": " << jobs[k].error().message() << "\n";
    }
  }
  return exit;
}

}  // namespace segfill::cli
