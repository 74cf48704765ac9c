#include "analysis/segregation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace segfill::analysis {
namespace {

// the paper's classes Dp1..Dp5: 4 mm intervals over 0-20 mm
constexpr double kDefaultEdges[] = {0.000, 0.004, 0.008, 0.012, 0.016, 0.020};  // m

std::string RangeText(int first, int last) {
  return std::to_string(first) + "-" + std::to_string(last);
}

// 0-based section of value v in [lo, hi] split into n equal parts; v == hi
// goes to the last section.
int SectionOf(double v, double lo, double hi, int n) {
  if (hi <= lo) return 0;
  const int k = static_cast<int>(std::floor((v - lo) * n / (hi - lo)));
  return std::clamp(k, 0, n - 1);
}

// Cbar_i(x) (%) and rows used, from one class's counts, by the settings'
// normalisation. Empty when the class has no particle.
std::vector<double> MeanConcentration(const v1::SizeClass& c, int nx, int nz,
                                      v1::Normalization normalization, int* rows_used) {
  std::vector<int64_t> row_total(nz, 0);
  for (int x = 0; x < nx; ++x) {
    for (int z = 0; z < nz; ++z) row_total[z] += c.counts(CountIndex(x, z, nz));
  }
  *rows_used = static_cast<int>(
      std::count_if(row_total.begin(), row_total.end(), [](int64_t n) { return n > 0; }));
  if (c.count() == 0) return {};
  std::vector<double> cbar(nx, 0.0);
  for (int x = 0; x < nx; ++x) {
    double sum = 0.0;
    for (int z = 0; z < nz; ++z) {
      const double n = static_cast<double>(c.counts(CountIndex(x, z, nz)));
      if (normalization == v1::NORMALIZATION_TOTAL) {
        // C_i(x,z) = 100 z_max n_i(x,z) / N_i, averaged over all z_max rows
        sum += 100.0 * nz * n / static_cast<double>(c.count()) / nz;
      } else if (row_total[z] > 0) {
        // C_i(x,z) = 100 n_i(x,z) / sum_x n_i(x,z), averaged over used rows
        sum += 100.0 * n / static_cast<double>(row_total[z]) / *rows_used;
      }
    }
    cbar[x] = sum;
  }
  return cbar;
}

// I_seg(i) = (1/x_max) sum_x |Cbar_i(x) - 100/x_max|, % (Eq. 3)
double SegregationIndex(std::span<const double> cbar) {
  const double n = static_cast<double>(cbar.size());
  double sum = 0.0;
  for (double c : cbar) sum += std::abs(c - 100.0 / n);
  return sum / n;
}

}  // namespace

Settings DefaultSettings(double x_min, double x_max, double z_bottom) {
  Settings s;
  s.class_edges.assign(std::begin(kDefaultEdges), std::end(kDefaultEdges));
  s.x_min = x_min;
  s.x_max = x_max;
  s.z_bottom = z_bottom;
  return s;
}

Settings SettingsFromScene(const v1::Analysis& analysis, double container_width, double z_bottom) {
  Settings s = DefaultSettings(analysis.has_x_min() ? analysis.x_min() : 0.0,
                               analysis.has_x_max() ? analysis.x_max() : container_width, z_bottom);
  if (analysis.class_edges_size() > 0) {
    s.class_edges.assign(analysis.class_edges().begin(), analysis.class_edges().end());
  }
  if (analysis.x_sections() != 0) s.x_sections = analysis.x_sections();
  if (analysis.z_sections() != 0) s.z_sections = analysis.z_sections();
  if (analysis.ranges_size() > 0) {
    s.ranges.clear();
    for (const auto& r : analysis.ranges()) s.ranges.emplace_back(r.first(), r.last());
  }
  if (analysis.normalization() != v1::NORMALIZATION_UNSPECIFIED) {
    s.normalization = analysis.normalization();
  }
  return s;
}

std::vector<std::string> CheckSettings(const Settings& settings) {
  std::vector<std::string> problems;
  const auto& edges = settings.class_edges;
  if (edges.size() < 2) {
    problems.push_back("class_edges: need at least two edges (one class)");
  } else {
    if (!(edges.front() >= 0.0)) problems.push_back("class_edges: first edge must be >= 0 m");
    for (size_t k = 1; k < edges.size(); ++k) {
      if (!(edges[k] > edges[k - 1])) {
        problems.push_back("class_edges: must be strictly ascending (edge " + std::to_string(k) +
                           ")");
        break;
      }
    }
  }
  if (settings.x_sections < 1) problems.push_back("x_sections: must be >= 1");
  if (settings.z_sections < 1) problems.push_back("z_sections: must be >= 1");
  if (!(settings.x_max > settings.x_min)) problems.push_back("x_max: must be greater than x_min");
  if (!std::isfinite(settings.z_bottom)) problems.push_back("z_bottom: must be finite");
  for (size_t k = 0; k < settings.ranges.size(); ++k) {
    const auto [first, last] = settings.ranges[k];
    if (first < 1 || last > settings.x_sections || first >= last) {
      problems.push_back("ranges[" + std::to_string(k) + "]: " + RangeText(first, last) +
                         " must satisfy 1 <= first < last <= x_sections (" +
                         std::to_string(settings.x_sections) + ")");
    }
  }
  if (settings.normalization != v1::NORMALIZATION_UNSPECIFIED &&
      settings.normalization != v1::NORMALIZATION_ROW &&
      settings.normalization != v1::NORMALIZATION_TOTAL) {
    problems.push_back("normalization: unknown value");
  }
  return problems;
}

int ClassOf(double d, std::span<const double> edges) {
  if (edges.size() < 2 || !(d >= edges.front()) || !(d <= edges.back())) return -1;
  if (d == edges.back()) return static_cast<int>(edges.size()) - 2;
  const auto it = std::upper_bound(edges.begin(), edges.end(), d);
  return static_cast<int>(it - edges.begin()) - 1;
}

RatioFit FitLogRatio(std::span<const double> cbar_i, std::span<const double> cbar_j, int first,
                     int last) {
  RatioFit fit;
  const int n_max = static_cast<int>(std::min(cbar_i.size(), cbar_j.size()));
  for (int n = std::max(first, 1); n <= std::min(last, n_max); ++n) {
    const double ci = cbar_i[n - 1];
    const double cj = cbar_j[n - 1];
    if (ci > 0.0 && cj > 0.0) {
      fit.positions.push_back(n);
      fit.log_ratio.push_back(std::log10(ci / cj));
    }
  }
  const size_t m = fit.positions.size();
  if (m < 2) {
    fit.reason = "fewer than two positions in " + RangeText(first, last) +
                 " with both classes present (" + std::to_string(m) + ")";
    return fit;
  }
  // ordinary least squares y = intercept + slope n
  double mean_n = 0.0;
  double mean_y = 0.0;
  for (size_t k = 0; k < m; ++k) {
    mean_n += fit.positions[k];
    mean_y += fit.log_ratio[k];
  }
  mean_n /= static_cast<double>(m);
  mean_y /= static_cast<double>(m);
  double sxy = 0.0;
  double sxx = 0.0;
  for (size_t k = 0; k < m; ++k) {
    const double dn = fit.positions[k] - mean_n;
    sxy += dn * (fit.log_ratio[k] - mean_y);
    sxx += dn * dn;
  }
  fit.ok = true;
  fit.slope = sxy / sxx;
  fit.intercept = mean_y - fit.slope * mean_n;
  return fit;
}

v1::Segregation Analyze(std::span<const BedParticle> bed, const Settings& settings) {
  const int nx = settings.x_sections;
  const int nz = settings.z_sections;
  const auto& edges = settings.class_edges;
  const int n_classes = static_cast<int>(edges.size()) - 1;
  const v1::Normalization normalization = settings.normalization == v1::NORMALIZATION_TOTAL
                                              ? v1::NORMALIZATION_TOTAL
                                              : v1::NORMALIZATION_ROW;

  // the analysed bed: centre in [x_min, x_max], at or above the floor, in a class
  std::vector<std::pair<int, const BedParticle*>> kept;
  kept.reserve(bed.size());
  double z_top = settings.z_bottom;
  for (const BedParticle& p : bed) {
    if (!(p.x >= settings.x_min && p.x <= settings.x_max && p.z >= settings.z_bottom)) continue;
    const int c = ClassOf(p.d, edges);
    if (c < 0) continue;
    kept.emplace_back(c, &p);
    z_top = std::max(z_top, p.z);
  }

  v1::Segregation out;
  out.set_x_sections(nx);
  out.set_z_sections(nz);
  out.set_x_min(settings.x_min);
  out.set_x_max(settings.x_max);
  out.set_z_bottom(settings.z_bottom);
  out.set_z_top(z_top);
  out.set_normalization(v1::Normalization_Name(normalization));
  out.set_min_class_count(settings.min_class_count);
  for (int c = 0; c < n_classes; ++c) {
    v1::SizeClass* sc = out.add_classes();
    sc->set_d_low(edges[c]);
    sc->set_d_high(edges[c + 1]);
    sc->mutable_counts()->Resize(nx * nz, 0);
  }

  // n_i(x, z): bin by centre; the highest centre lies in the top row
  for (const auto& [c, p] : kept) {
    const int x = SectionOf(p->x, settings.x_min, settings.x_max, nx);
    const int z = SectionOf(p->z, settings.z_bottom, z_top, nz);
    v1::SizeClass* sc = out.mutable_classes(c);
    sc->set_count(sc->count() + 1);
    const int k = CountIndex(x, z, nz);
    sc->set_counts(k, sc->counts(k) + 1);
  }

  // Cbar_i(x) and I_seg(i)
  std::vector<std::vector<double>> cbar(n_classes);
  for (int c = 0; c < n_classes; ++c) {
    v1::SizeClass* sc = out.mutable_classes(c);
    int rows_used = 0;
    cbar[c] = MeanConcentration(*sc, nx, nz, normalization, &rows_used);
    sc->set_rows_used(rows_used);
    sc->mutable_mean_concentration()->Add(cbar[c].begin(), cbar[c].end());
    if (!cbar[c].empty()) sc->set_segregation_index(SegregationIndex(cbar[c]));
    sc->set_low_count(sc->count() < settings.min_class_count);
  }

  // a_ij for every range and every pair i < j (Eq. 4)
  for (const auto& [first, last] : settings.ranges) {
    for (int i = 0; i < n_classes; ++i) {
      for (int j = i + 1; j < n_classes; ++j) {
        v1::PercolationIndex* pi = out.add_percolation();
        pi->set_i(i + 1);
        pi->set_j(j + 1);
        pi->set_first(first);
        pi->set_last(last);
        pi->set_low_count(out.classes(i).low_count() || out.classes(j).low_count());
        if (cbar[i].empty() || cbar[j].empty()) {
          pi->set_reason("class " + std::to_string(cbar[i].empty() ? i + 1 : j + 1) +
                         " has no particles");
          continue;
        }
        const RatioFit fit = FitLogRatio(cbar[i], cbar[j], first, last);
        pi->set_points(static_cast<int>(fit.positions.size()));
        if (fit.ok) {
          pi->set_a(-fit.slope);
        } else {
          pi->set_reason(fit.reason);
        }
      }
    }
  }
  return out;
}

}  // namespace segfill::analysis
