#include "analysis/trace_summary.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>

#include "analysis/bed_readers.h"
#include "analysis/json_report.h"

namespace segfill::analysis {
namespace {

constexpr double kUndefined = std::numeric_limits<double>::quiet_NaN();

// the columns a summary reads, by name
struct Columns {
  int time = -1, step = -1, i = -1, j = -1, wall = -1, overlap = -1, normal_force = -1,
      tangential_force = -1, normal_velocity = -1, vt[3] = {-1, -1, -1};
};

bool FindColumns(const std::vector<std::string_view>& names, Columns* c, std::string* missing) {
  const auto find = [&](std::string_view name, int* index) {
    const auto it = std::find(names.begin(), names.end(), name);
    *index = it == names.end() ? -1 : static_cast<int>(it - names.begin());
    if (*index >= 0) return;
    if (!missing->empty()) *missing += ", ";
    *missing += name;
  };
  find("time", &c->time);
  find("step", &c->step);
  find("i", &c->i);
  find("j", &c->j);
  find("wall", &c->wall);
  find("overlap", &c->overlap);
  find("normal_force", &c->normal_force);
  find("tangential_force", &c->tangential_force);
  find("normal_velocity", &c->normal_velocity);
  find("vt_x", &c->vt[0]);
  find("vt_y", &c->vt[1]);
  find("vt_z", &c->vt[2]);
  return missing->empty();
}

double Dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

using ContactKey = std::tuple<int64_t, int64_t, std::string>;

ContactKey KeyOf(const TraceRow& r) { return {r.i, r.j, r.wall}; }

// the smallest step gap between two rows of one contact (rows sorted by
// contact, then step); 1 when no contact has two rows
int64_t TraceInterval(const std::vector<const TraceRow*>& sorted) {
  int64_t interval = std::numeric_limits<int64_t>::max();
  for (size_t k = 1; k < sorted.size(); ++k) {
    const int64_t gap = sorted[k]->step - sorted[k - 1]->step;
    if (KeyOf(*sorted[k]) == KeyOf(*sorted[k - 1]) && gap > 0) interval = std::min(interval, gap);
  }
  return interval == std::numeric_limits<int64_t>::max() ? 1 : interval;
}

// s per step: time = step dt for every row
double StepDuration(const std::vector<TraceRow>& rows) {
  for (const TraceRow& r : rows)
    if (r.step > 0) return r.time / static_cast<double>(r.step);
  return 0.0;
}

// One contact's rows [first, last] (of one key, a trace interval apart).
ContactSummary Summarize(const TraceRow* const* first, const TraceRow* const* last,
                         int64_t interval, double dt) {
  const TraceRow& in = **first;
  const TraceRow& out = **last;
  ContactSummary c;
  c.i = in.i, c.j = in.j, c.wall = in.wall;
  c.first_step = in.step, c.last_step = out.step;
  c.rows = last - first + 1;
  c.start_time = in.time;
  c.duration = static_cast<double>(out.step - in.step + interval) * dt;
  for (const TraceRow* const* r = first; r <= last; ++r) {
    c.peak_overlap = std::max(c.peak_overlap, (*r)->overlap);
    c.peak_normal_force = std::max(c.peak_normal_force, (*r)->normal_force);
    if ((*r)->normal_force > 0.0)
      c.max_friction_ratio =
          std::max(c.max_friction_ratio, (*r)->tangential_force / (*r)->normal_force);
  }
  c.normal_velocity_in = in.normal_velocity;
  c.normal_velocity_out = out.normal_velocity;
  c.tangential_velocity_in = std::sqrt(Dot3(in.tangential_velocity, in.tangential_velocity));
  c.tangential_velocity_out =
      c.tangential_velocity_in > 0.0
          ? Dot3(out.tangential_velocity, in.tangential_velocity) / c.tangential_velocity_in
          : kUndefined;
  c.restitution_normal =
      c.normal_velocity_in > 0.0 ? -c.normal_velocity_out / c.normal_velocity_in : kUndefined;
  c.restitution_tangential = c.tangential_velocity_in > 0.0
                                 ? c.tangential_velocity_out / c.tangential_velocity_in
                                 : kUndefined;
  return c;
}

}  // namespace

bool ParseTraceCsv(std::string_view text, std::vector<TraceRow>* rows, std::string* error) {
  size_t pos = 0;
  int line_no = 0;
  std::string_view line;
  Columns c;
  bool header = false;
  while (NextLine(text, &pos, &line)) {
    ++line_no;
    const std::vector<std::string_view> fields = CsvFields(line);
    if (fields.size() == 1 && fields[0].empty()) continue;
    if (!header) {
      std::string missing;
      if (!FindColumns(fields, &c, &missing)) {
        *error = "line " + std::to_string(line_no) + ": the header has no column " + missing +
                 " (a traces.csv of segfilld run, docs/outputs.md)";
        return false;
      }
      header = true;
      continue;
    }
    const auto field = [&](int index) {
      return static_cast<size_t>(index) < fields.size() ? fields[static_cast<size_t>(index)]
                                                        : std::string_view();
    };
    const auto number = [&](int index, double* v) {
      const auto parsed = FieldNumber(field(index));
      if (parsed) *v = *parsed;
      return parsed.has_value();
    };
    TraceRow r;
    double step = 0.0, i = 0.0, j = -1.0;
    const bool pair = !field(c.j).empty();
    bool ok = number(c.time, &r.time) && number(c.step, &step) && number(c.i, &i) &&
              (!pair || number(c.j, &j)) && number(c.overlap, &r.overlap) &&
              number(c.normal_force, &r.normal_force) &&
              number(c.tangential_force, &r.tangential_force) &&
              number(c.normal_velocity, &r.normal_velocity);
    for (int a = 0; a < 3; ++a) ok = ok && number(c.vt[a], &r.tangential_velocity[a]);
    if (!ok) {
      *error = "line " + std::to_string(line_no) + ": a column is not a number";
      return false;
    }
    r.step = static_cast<int64_t>(step), r.i = static_cast<int64_t>(i);
    r.j = static_cast<int64_t>(j);
    r.wall = std::string(field(c.wall));
    if (pair == !r.wall.empty()) {
      *error = "line " + std::to_string(line_no) + ": a row names either j or a wall";
      return false;
    }
    rows->push_back(std::move(r));
  }
  if (!header) {
    *error = "empty file, expected the header " + std::string(kTraceCsvHeader);
    return false;
  }
  return true;
}

std::string ContactLabel(int64_t i, int64_t j, const std::string& wall) {
  return std::to_string(i) + "-" + (wall.empty() ? std::to_string(j) : wall);
}

std::vector<ContactSummary> SummarizeContacts(const std::vector<TraceRow>& rows) {
  std::vector<const TraceRow*> sorted;
  sorted.reserve(rows.size());
  for (const TraceRow& r : rows) sorted.push_back(&r);
  std::stable_sort(sorted.begin(), sorted.end(), [](const TraceRow* a, const TraceRow* b) {
    return std::tie(a->i, a->j, a->wall, a->step) < std::tie(b->i, b->j, b->wall, b->step);
  });
  const int64_t interval = TraceInterval(sorted);
  const double dt = StepDuration(rows);
  std::vector<ContactSummary> contacts;
  size_t begin = 0;
  for (size_t k = 1; k <= sorted.size(); ++k) {
    const bool ends = k == sorted.size() || KeyOf(*sorted[k]) != KeyOf(*sorted[k - 1]) ||
                      sorted[k]->step - sorted[k - 1]->step > interval;
    if (!ends) continue;
    contacts.push_back(Summarize(&sorted[begin], &sorted[k - 1], interval, dt));
    begin = k;
  }
  return contacts;
}

std::string ContactSummariesJson(const std::vector<ContactSummary>& contacts) {
  std::string out = "{\"contacts\":[";
  // ,"name":value
  const auto field = [&out](const char* name, const std::string& value) {
    out += ",\"";
    out += name;
    out += "\":";
    out += value;
  };
  for (size_t k = 0; k < contacts.size(); ++k) {
    const ContactSummary& c = contacts[k];
    out += k > 0 ? ",{" : "{";
    out += "\"contact\":";
    out += JsonString(ContactLabel(c.i, c.j, c.wall));
    field("i", std::to_string(c.i));
    field("j", c.wall.empty() ? std::to_string(c.j) : "null");
    field("wall", c.wall.empty() ? "null" : JsonString(c.wall));
    field("first_step", std::to_string(c.first_step));
    field("last_step", std::to_string(c.last_step));
    field("rows", std::to_string(c.rows));
    field("start_time", JsonNumber(c.start_time));
    field("duration", JsonNumber(c.duration));
    field("peak_overlap", JsonNumber(c.peak_overlap));
    field("peak_normal_force", JsonNumber(c.peak_normal_force));
    field("max_friction_ratio", JsonNumber(c.max_friction_ratio));
    field("normal_velocity_in", JsonNumber(c.normal_velocity_in));
    field("normal_velocity_out", JsonNumber(c.normal_velocity_out));
    field("tangential_velocity_in", JsonNumber(c.tangential_velocity_in));
    field("tangential_velocity_out", JsonNumber(c.tangential_velocity_out));
    field("restitution_normal", JsonNumber(c.restitution_normal));
    field("restitution_tangential", JsonNumber(c.restitution_tangential));
    out += '}';
  }
  out += "]}";
  return out;
}

}  // namespace segfill::analysis
