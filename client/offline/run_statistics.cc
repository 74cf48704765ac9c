#include "offline/run_statistics.h"

#include <algorithm>
#include <cmath>

#include "analysis/json_report.h"

namespace segfill::cli {

using analysis::PercolationKey;
using analysis::SegregationKey;

namespace {

IndexStats StatsOf(const std::vector<double>& x, int low) {
  IndexStats st;
  st.n = static_cast<int>(x.size());
  st.low_count = low;
  for (double v : x) st.mean += v;
  st.mean /= st.n;
  if (st.n > 1) {
    double ss = 0.0;
    for (double v : x) ss += (v - st.mean) * (v - st.mean);
    st.sd = std::sqrt(ss / (st.n - 1));
  }
  return st;
}

// Why run b's analysis grid differs from a's; empty when it does not.
std::string GridDifference(const v1::Segregation& a, const v1::Segregation& b) {
  if (a.x_sections() != b.x_sections() || a.z_sections() != b.z_sections()) {
    return "its sections are " + std::to_string(b.x_sections()) + " x " +
           std::to_string(b.z_sections()) + ", the first run's " + std::to_string(a.x_sections()) +
           " x " + std::to_string(a.z_sections());
  }
  if (a.normalization() != b.normalization()) return "its normalization differs";
  if (a.classes_size() != b.classes_size()) {
    return "it has " + std::to_string(b.classes_size()) + " size classes, the first run " +
           std::to_string(a.classes_size());
  }
  for (int c = 0; c < a.classes_size(); ++c) {
    if (a.classes(c).d_low() != b.classes(c).d_low() ||
        a.classes(c).d_high() != b.classes(c).d_high()) {
      return "its size class " + std::to_string(c + 1) + " has other diameters";
    }
  }
  if (a.percolation_size() != b.percolation_size()) return "its percolation ranges differ";
  for (int p = 0; p < a.percolation_size(); ++p) {
    if (PercolationKey(a.percolation(p)) != PercolationKey(b.percolation(p))) {
      return "its percolation ranges differ";
    }
  }
  return {};
}

}  // namespace

RunStatistics IndexStatistics(std::span<const v1::Segregation* const> runs) {
  struct Values {
    std::vector<double> x;
    int low = 0;
  };
  std::map<std::string, Values> values;
  std::map<int, std::pair<double, int>> counts;
  for (const v1::Segregation* seg : runs) {
    for (int c = 0; c < seg->classes_size(); ++c) {
      const v1::SizeClass& cls = seg->classes(c);
      auto& [total, n] = counts[c + 1];
      total += static_cast<double>(cls.count());
      ++n;
      if (!cls.has_segregation_index()) continue;
      Values& v = values[SegregationKey(c + 1)];
      v.x.push_back(cls.segregation_index());
      v.low += cls.low_count() ? 1 : 0;
    }
    for (const auto& p : seg->percolation()) {
      if (!p.has_a()) continue;
      Values& v = values[PercolationKey(p)];
      v.x.push_back(p.a());
      v.low += p.low_count() ? 1 : 0;
    }
  }
  RunStatistics out;
  for (const auto& [key, v] : values) out.stats[key] = StatsOf(v.x, v.low);
  for (const auto& [c, tn] : counts) out.mean_counts[c] = tn.first / tn.second;
  return out;
}

bool MergeRuns(std::span<const Material> runs, Material* merged, std::string* error) {
  if (runs.empty()) {
    *error = "no runs to merge";
    return false;
  }
  const v1::Segregation& first = runs[0].seg;
  std::vector<const v1::Segregation*> segs;
  for (const Material& m : runs) {
    if (const std::string why = GridDifference(first, m.seg); !why.empty()) {
      *error = m.source + " cannot be merged with " + runs[0].source + " under the label '" +
               runs[0].label + "': " + why;
      return false;
    }
    segs.push_back(&m.seg);
  }
  const RunStatistics st = IndexStatistics(segs);
  const double n = static_cast<double>(runs.size());
  *merged = runs[0];
  merged->runs = 0;
  merged->sd.clear();
  merged->source.clear();
  merged->warnings.clear();
  for (const Material& m : runs) {
    merged->runs += m.runs;
    merged->source += (merged->source.empty() ? "" : ", ") + m.source;
    merged->warnings.insert(merged->warnings.end(), m.warnings.begin(), m.warnings.end());
  }
  v1::Segregation& seg = merged->seg;
  double z_top = 0.0;
  for (const v1::Segregation* s : segs) z_top += s->z_top() / n;
  seg.set_z_top(z_top);
  for (int c = 0; c < seg.classes_size(); ++c) {
    v1::SizeClass& cls = *seg.mutable_classes(c);
    int64_t count = 0;
    int rows_used = 0;
    bool low = false;
    std::vector<double> profile(static_cast<size_t>(cls.mean_concentration_size()), 0.0);
    std::vector<int64_t> counts(static_cast<size_t>(cls.counts_size()), 0);
    for (const v1::Segregation* s : segs) {
      const v1::SizeClass& other = s->classes(c);
      count += other.count();
      rows_used = std::max(rows_used, other.rows_used());
      low = low || other.low_count();
      for (size_t x = 0;
           x < profile.size() && x < static_cast<size_t>(other.mean_concentration_size()); ++x) {
        profile[x] += other.mean_concentration(static_cast<int>(x)) / n;
      }
      for (size_t k = 0; k < counts.size() && k < static_cast<size_t>(other.counts_size()); ++k) {
        counts[k] += other.counts(static_cast<int>(k));
      }
    }
    cls.set_count(count);
    cls.set_rows_used(rows_used);
    cls.set_low_count(low);
    for (size_t x = 0; x < profile.size(); ++x)
      cls.set_mean_concentration(static_cast<int>(x), profile[x]);
    for (size_t k = 0; k < counts.size(); ++k) cls.set_counts(static_cast<int>(k), counts[k]);
    cls.clear_segregation_index();
    if (const auto it = st.stats.find(SegregationKey(c + 1)); it != st.stats.end()) {
      cls.set_segregation_index(it->second.mean);
      merged->sd[it->first] = it->second.sd;
    }
  }
  for (int k = 0; k < seg.percolation_size(); ++k) {
    v1::PercolationIndex& p = *seg.mutable_percolation(k);
    int points = p.points();
    bool low = false;
    for (const v1::Segregation* s : segs) {
      points = std::min(points, s->percolation(k).points());
      low = low || s->percolation(k).low_count();
    }
    p.set_points(points);
    p.set_low_count(low);
    if (const auto it = st.stats.find(PercolationKey(p)); it != st.stats.end()) {
      p.set_a(it->second.mean);
      p.clear_reason();
      merged->sd[it->first] = it->second.sd;
    }
  }
  return true;
}

bool MergeSameLabels(std::span<const Material> inputs, std::vector<Material>* merged,
                     std::string* error) {
  std::vector<std::vector<Material>> groups;
  for (const Material& m : inputs) {
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const std::vector<Material>& g) { return g[0].label == m.label; });
    if (it == groups.end()) {
      groups.push_back({m});
    } else {
      it->push_back(m);
    }
  }
  merged->clear();
  for (const auto& g : groups) {
    if (g.size() == 1) {
      merged->push_back(g[0]);
      continue;
    }
    Material m;
    if (!MergeRuns(g, &m, error)) return false;
    merged->push_back(std::move(m));
  }
  return true;
}

}  // namespace segfill::cli
