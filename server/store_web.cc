// The web page's jobs table: filters, sort and paging in one SQL query over
// jobs, their scene, estimate and result (indexes of schema 5).
#include <algorithm>
#include <map>

#include "server/store.h"
#include "server/store_internal.h"

namespace segfill::server {

using store_internal::Stmt;

namespace {

// The run whose numbers a row shows: a cache hit's job, else the job itself.
constexpr const char* kScenes = " JOIN scenes s ON s.sha256 = j.scene_sha256";
constexpr const char* kEstimates =
    " LEFT JOIN estimates e ON e.job_id = COALESCE(j.result_job_id, j.id)";
constexpr const char* kResults =
    " LEFT JOIN results r ON r.job_id = COALESCE(j.result_job_id, j.id)";

struct SortColumn {
  const char* expression;
  bool scenes, estimates, results;  // the joins it needs
};

SortColumn SortOf(const std::string& column) {
  static const std::map<std::string, SortColumn> kColumns = {
      {"id", {"j.id", false, false, false}},
      {"name", {"j.name", false, false, false}},
      {"state", {"j.state", false, false, false}},
      {"progress", {"j.fraction", false, false, false}},
      {"material", {"s.material", true, false, false}},
      {"particles", {"COALESCE(r.particles, e.particles)", false, true, true}},
      {"accuracy", {"e.accuracy", false, true, false}},
      {"owner", {"j.owner", false, false, false}},
      // by the first label in key order
      {"labels",
       {"(SELECT min(l.key || '=' || l.value) FROM labels l WHERE l.job_id = j.id)", false, false,
        false}},
      {"estimate", {"e.wall_time", false, true, false}},
      {"actual", {"COALESCE(e.actual_wall_time, r.wall_time)", false, true, true}},
      {"submitted", {"j.submitted_at", false, false, false}},
  };
  const auto it = kColumns.find(column);
  return it == kColumns.end() ? kColumns.at("id") : it->second;
}

}  // namespace

Status Store::BrowseJobs(const WebJobQuery& query, std::vector<WebJobRow>* rows, int64_t* total) {
  std::string where = " WHERE 1";
  std::vector<std::string> binds;
  if (!query.states.empty()) {
    where += " AND j.state IN (";
    for (size_t k = 0; k < query.states.size(); ++k) {
      where += k ? ",?" : "?";
      binds.push_back(query.states[k]);
    }
    where += ")";
  }
  if (!query.owner.empty()) {
    where += " AND j.owner = ?";
    binds.push_back(query.owner);
  }
  if (!query.material.empty()) {
    where += " AND s.material = ?";
    binds.push_back(query.material);
  }
  for (const auto& [key, value] : query.labels) {
    where += " AND j.id IN (SELECT l.job_id FROM labels l WHERE l.key = ?";  // labels_by_key_value
    binds.push_back(key);
    if (!value.empty()) {
      where += " AND l.value = ?";
      binds.push_back(value);
    }
    where += ")";
  }
  const int page_size = std::clamp(query.page_size, 1, 1000);
  const int64_t offset = static_cast<int64_t>(std::max(query.page, 0)) * page_size;
  const std::string order = query.descending ? " DESC" : " ASC";
  const SortColumn sort = SortOf(query.sort);
  const bool scenes = sort.scenes || !query.material.empty();

  std::lock_guard lock(read_mu_);
  {
    Stmt q(reader_, std::string("SELECT count(*) FROM jobs j") + (scenes ? kScenes : "") + where);
    for (size_t k = 0; k < binds.size(); ++k) q.Bind(static_cast<int>(k + 1), binds[k]);
    *total = q.Step() ? q.Int(0) : 0;
    if (!q.status().ok()) return q.status();
  }
  // the page's ids first, with only the joins the filter and sort need; then
  // their rows
  const std::string page_ids = std::string("SELECT j.id FROM jobs j") + (scenes ? kScenes : "") +
                               (sort.estimates ? kEstimates : "") + (sort.results ? kResults : "") +
                               where + " ORDER BY " + sort.expression + order +
                               " NULLS LAST, j.id" + order + " LIMIT ? OFFSET ?";
  Stmt q(reader_,
         "WITH page(id, k) AS (SELECT id, row_number() OVER () FROM (" + page_ids +
             ")) SELECT j.id, j.name, j.state, j.owner, s.material, e.accuracy, j.submitted_at, "
             "j.result_job_id, COALESCE(r.particles, e.particles), j.fraction, e.wall_time, "
             "COALESCE(e.actual_wall_time, r.wall_time) FROM page JOIN jobs j ON j.id = page.id" +
             kScenes + kEstimates + kResults + " ORDER BY page.k");
  int b = 1;
  for (const auto& v : binds) q.Bind(b++, v);
  q.Bind(b, static_cast<int64_t>(page_size));
  q.Bind(b + 1, offset);
  rows->clear();
  while (q.Step()) {
    WebJobRow row;
    row.id = q.Int(0);
    row.name = q.Text(1);
    row.state = q.Text(2);
    row.owner = q.Text(3);
    row.material = q.Text(4);
    row.accuracy = q.Text(5);
    row.submitted_at = q.Text(6);
    row.result_job_id = q.IsNull(7) ? 0 : q.Int(7);
    row.particles = q.IsNull(8) ? -1 : q.Int(8);
    row.fraction = q.Double(9);
    row.estimate_wall_s = q.IsNull(10) ? -1.0 : q.Double(10);
    row.actual_wall_s = q.IsNull(11) ? -1.0 : q.Double(11);
    rows->push_back(std::move(row));
  }
  if (!q.status().ok()) return q.status();
  if (rows->empty()) return OkStatus();
  std::string ids;
  for (const auto& row : *rows) {
    if (!ids.empty()) ids += ',';
    ids += std::to_string(row.id);
  }
  Stmt l(reader_, "SELECT job_id, key, value FROM labels WHERE job_id IN (" + ids + ")");
  std::map<int64_t, WebJobRow*> by_id;
  for (auto& row : *rows) by_id[row.id] = &row;
  while (l.Step()) by_id[l.Int(0)]->labels[l.Text(1)] = l.Text(2);
  return l.status();
}

Status Store::BrowseFacets(WebFacets* facets) {
  std::lock_guard lock(read_mu_);
  const auto column = [&](const char* sql, std::vector<std::string>* out) {
    Stmt q(reader_, sql);
    while (q.Step()) out->push_back(q.Text(0));
    return q.status();
  };
  if (Status s = column("SELECT DISTINCT owner FROM jobs ORDER BY owner", &facets->owners);
      !s.ok()) {
    return s;
  }
  if (Status s = column(
          "SELECT DISTINCT material FROM scenes WHERE material IS NOT NULL ORDER BY material",
          &facets->materials);
      !s.ok()) {
    return s;
  }
  return column("SELECT DISTINCT key FROM labels ORDER BY key", &facets->label_keys);
}

}  // namespace segfill::server
