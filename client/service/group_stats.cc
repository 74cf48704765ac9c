#include "service/group_stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>

#include "analysis/json_report.h"
#include "service/proto_json.h"

namespace segfill::cli {

using analysis::PercolationKey;
using analysis::SegregationKey;

std::vector<std::string> IndexKeys(const v1::Segregation& seg) {
  std::vector<std::string> keys;
  for (int c = 0; c < seg.classes_size(); ++c) keys.push_back(SegregationKey(c + 1));
  for (const auto& p : seg.percolation()) keys.push_back(PercolationKey(p));
  return keys;
}

std::vector<ResultGroup> GroupResults(const std::vector<std::vector<std::string>>& values,
                                      const std::vector<const v1::Result*>& results) {
  std::vector<ResultGroup> groups;
  std::vector<std::vector<const v1::Segregation*>> runs;
  for (size_t k = 0; k < results.size(); ++k) {
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const ResultGroup& g) { return g.values == values[k]; });
    if (it == groups.end()) {
      groups.push_back({values[k], {}, {}, {}});
      runs.emplace_back();
      it = groups.end() - 1;
    }
    it->job_ids.push_back(results[k]->job_id());
    runs[static_cast<size_t>(it - groups.begin())].push_back(&results[k]->segregation());
  }
  for (size_t g = 0; g < groups.size(); ++g) {
    RunStatistics st = IndexStatistics(runs[g]);
    groups[g].stats = std::move(st.stats);
    groups[g].mean_counts = std::move(st.mean_counts);
  }
  return groups;
}

std::string MeanSdText(const IndexStats& s, int digits) {
  if (s.n == 0) return "-";
  char buf[96];
  if (s.n == 1) {
    std::snprintf(buf, sizeof buf, "%.*f", digits, s.mean);
  } else {
    std::snprintf(buf, sizeof buf, "%.*f ± %.*f", digits, s.mean, digits, s.sd);
  }
  return std::string(buf) + (s.low_count ? "*" : "");
}

namespace {

// display width of UTF-8 text (± is two bytes, one column)
size_t Columns(const std::string& s) {
  size_t n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80 ? 1 : 0;
  return n;
}

}  // namespace

void PrintGroups(const std::vector<std::string>& fields, const std::vector<ResultGroup>& groups,
                 const std::vector<std::string>& keys, const std::string& format,
                 std::ostream& out) {
  if (format == "json") {
    for (const ResultGroup& g : groups) {
      out << "{\"group\":{";
      for (size_t f = 0; f < fields.size(); ++f) {
        out << (f ? "," : "") << analysis::JsonString(fields[f]) << ":"
            << analysis::JsonString(g.values[f]);
      }
      out << "},\"jobs\":" << g.job_ids.size() << ",\"job_ids\":[";
      for (size_t k = 0; k < g.job_ids.size(); ++k) out << (k ? "," : "") << g.job_ids[k];
      out << "],\"counts\":{";
      bool first = true;
      for (const auto& [c, mean] : g.mean_counts) {
        out << (first ? "" : ",") << "\"n_" << c << "\":" << CsvNumber(mean);
        first = false;
      }
      out << "},\"stats\":{";
      first = true;
      for (const std::string& key : keys) {
        const auto it = g.stats.find(key);
        if (it == g.stats.end()) continue;
        const IndexStats& s = it->second;
        out << (first ? "" : ",") << analysis::JsonString(key) << ":{\"n\":" << s.n
            << ",\"mean\":" << CsvNumber(s.mean) << ",\"sd\":" << CsvNumber(s.sd)
            << ",\"low_count\":" << s.low_count << "}";
        first = false;
      }
      out << "}}\n";
    }
    return;
  }
  if (format == "csv") {
    for (const std::string& f : fields) out << f << ",";
    out << "jobs,key,n,mean,sd,low_count\n";
    for (const ResultGroup& g : groups) {
      for (const std::string& key : keys) {
        const auto it = g.stats.find(key);
        if (it == g.stats.end()) continue;
        for (const std::string& v : g.values) out << v << ",";
        out << g.job_ids.size() << "," << key << "," << it->second.n << ","
            << CsvNumber(it->second.mean) << "," << CsvNumber(it->second.sd) << ","
            << it->second.low_count << "\n";
      }
    }
    return;
  }
  std::vector<std::string> shown;
  for (const std::string& key : keys) {
    if (std::any_of(groups.begin(), groups.end(),
                    [&](const ResultGroup& g) { return g.stats.contains(key); }))
      shown.push_back(key);
  }
  std::vector<std::string> header = fields;
  header.push_back("jobs");
  header.insert(header.end(), shown.begin(), shown.end());
  std::vector<std::vector<std::string>> rows;
  bool any_low = false;
  for (const ResultGroup& g : groups) {
    auto& row = rows.emplace_back(g.values);
    row.push_back(std::to_string(g.job_ids.size()));
    for (const std::string& key : shown) {
      const auto it = g.stats.find(key);
      const bool percolation = key.rfind("a_", 0) == 0;
      row.push_back(it == g.stats.end() ? "-" : MeanSdText(it->second, percolation ? 3 : 2));
      any_low = any_low || (it != g.stats.end() && it->second.low_count > 0);
    }
  }
  std::vector<size_t> width(header.size());
  for (size_t c = 0; c < header.size(); ++c) width[c] = Columns(header[c]);
  for (const auto& row : rows) {
    for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], Columns(row[c]));
  }
  auto print = [&](const std::vector<std::string>& row) {
    for (size_t c = 0; c < row.size(); ++c) {
      out << row[c];
      if (c + 1 < row.size()) out << std::string(width[c] - Columns(row[c]) + 2, ' ');
    }
    out << "\n";
  };
  print(header);
  for (const auto& row : rows) print(row);
  out << "mean ± sample standard deviation over the jobs of each group\n";
  if (any_low) out << "* includes a class with too few particles for a meaningful index\n";
}

}  // namespace segfill::cli
