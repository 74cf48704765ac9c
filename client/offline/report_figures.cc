#include "offline/report_figures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "analysis/json_report.h"
#include "analysis/segregation.h"
#include "offline/svg.h"

namespace segfill::cli {
namespace {

using svg::Canvas;
using svg::Frame;
using svg::Num;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

std::string Fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

// prefix followed by n, e.g. "x3" (built by appending: g++ 12 warns
// falsely on "literal" + std::string&&)
std::string Numbered(const char* prefix, int n) {
  return std::string(prefix).append(std::to_string(n));
}

std::string ClassName(int c) { return Numbered("Dp", c + 1); }

std::string ClassRange(const v1::SizeClass& sc) {
  return Num(sc.d_low() * 1e3) + "–" + Num(sc.d_high() * 1e3) + " mm";
}

std::string RangeName(int first, int last) {
  return std::to_string(first) + "–" + std::to_string(last);
}

// the classes the materials share (the smallest count)
int SharedClasses(std::span<const Material> ms) {
  int n = std::numeric_limits<int>::max();
  for (const Material& m : ms) n = std::min(n, m.seg.classes_size());
  return ms.empty() ? 0 : n;
}

int SharedColumns(std::span<const Material> ms) {
  int n = std::numeric_limits<int>::max();
  for (const Material& m : ms) n = std::min(n, m.seg.x_sections());
  return ms.empty() ? 0 : n;
}

double MeanConc(const Material& m, int c, int x) {
  const auto& mc = m.seg.classes(c).mean_concentration();
  return x < mc.size() ? mc[x] : kNan;
}

// the (first, last) ranges in the order the percolation list holds them
std::vector<std::pair<int, int>> Ranges(const v1::Segregation& seg) {
  std::vector<std::pair<int, int>> r;
  for (const auto& p : seg.percolation()) {
    const std::pair<int, int> fl{p.first(), p.last()};
    if (std::find(r.begin(), r.end(), fl) == r.end()) r.push_back(fl);
  }
  return r;
}

const v1::PercolationIndex* FindIndex(const v1::Segregation& seg, int i, int j, int first,
                                      int last) {
  for (const auto& p : seg.percolation()) {
    if (p.i() == i && p.j() == j && p.first() == first && p.last() == last) return &p;
  }
  return nullptr;
}

// "a¹", "a²", ... for the k-th range (0-based), as the paper names them
std::string RangeSymbol(size_t k) {
  static const char* kSup[] = {"¹", "²", "³", "⁴", "⁵", "⁶", "⁷", "⁸", "⁹"};
  return std::string("a") + (k < 9 ? kSup[k] : "(" + std::to_string(k + 1) + ")");
}

svg::Ticks PositionTicks(int nx) {
  svg::Ticks t;
  for (int n = 1; n <= nx; ++n) t.emplace_back(n, std::to_string(n));
  return t;
}

std::vector<svg::LegendItem> MaterialLegend(std::span<const Material> ms, bool bars) {
  std::vector<svg::LegendItem> items;
  for (size_t k = 0; k < ms.size(); ++k) {
    const std::string runs = ms[k].runs > 1 ? " (" + std::to_string(ms[k].runs) + " runs)" : "";
    items.push_back({ms[k].label + runs, svg::SeriesColor(static_cast<int>(k)),
                     bars ? -1 : static_cast<int>(k), bars ? "" : "-"});
  }
  return items;
}

std::string Td(const std::string& s) { return "<td>" + svg::Escape(s) + "</td>"; }
std::string Th(const std::string& s) { return "<th>" + svg::Escape(s) + "</th>"; }

}  // namespace

std::string CountMapsSvg(const Material& m) {
  const v1::Segregation& seg = m.seg;
  const int nc = seg.classes_size();
  const int nx = seg.x_sections();
  const int nz = seg.z_sections();
  const int cols = std::max(1, std::min(nc, 3));
  const int rows = (nc + cols - 1) / cols;
  const double x_span = seg.x_max() - seg.x_min();
  const double z_span = std::max(seg.z_top() - seg.z_bottom(), 1e-9);
  const double pw = 300;
  const double ph = std::clamp(pw * z_span / x_span, 120.0, 320.0);
  const double cell_w = 64 + pw + 78;
  const double cell_h = 30 + ph + 52;
  Canvas c(cols * cell_w + 10, 44 + rows * cell_h);
  c.Text(12, 24,
         "Particles per section n_i(x, z) — " + m.label + " (" + std::to_string(nx) + " × " +
             std::to_string(nz) + " sections, bin by centre)",
         15, "start", 0, "#222", true);
  const auto x_ticks = svg::NumberTicks(svg::NiceTicks(seg.x_min(), seg.x_max(), 4));
  svg::Ticks z_ticks;
  for (double t : svg::NiceTicks(seg.z_bottom(), seg.z_top(), 4)) {
    if (t >= seg.z_bottom() - 1e-12 && t <= seg.z_top() + 1e-12) z_ticks.emplace_back(t, Num(t, 4));
  }
  for (int k = 0; k < nc; ++k) {
    const v1::SizeClass& sc = seg.classes(k);
    const double ox = (k % cols) * cell_w;
    const double oy = 44 + (k / cols) * cell_h;
    const Frame f{ox + 64,
                  oy + 30,
                  pw,
                  ph,
                  seg.x_min(),
                  seg.x_max(),
                  seg.z_bottom(),
                  seg.z_bottom() + z_span};
    int64_t max_n = 0;
    for (int64_t n : sc.counts()) max_n = std::max(max_n, n);
    c.Text(f.left, oy + 20,
           ClassName(k) + " (" + ClassRange(sc) + "), N = " + std::to_string(sc.count()), 13,
           "start", 0, "#222", true);
    const double dx = x_span / nx;
    const double dz = z_span / nz;
    const double px_w = pw / nx;
    const double px_h = ph / nz;
    for (int x = 0; x < nx; ++x) {
      for (int z = 0; z < nz; ++z) {
        const int idx = analysis::CountIndex(x, z, nz);
        const int64_t n = idx < sc.counts_size() ? sc.counts(idx) : 0;
        const double t = max_n > 0 ? static_cast<double>(n) / static_cast<double>(max_n) : 0.0;
        const double x0 = f.X(seg.x_min() + x * dx);
        const double y0 = f.Y(seg.z_bottom() + (z + 1) * dz);
        c.Rect(x0, y0, px_w, px_h, n == 0 ? "#f2f2f2" : svg::Viridis(t), "white", 0.5);
        if (px_w >= 18 && px_h >= 11) {
          c.Text(x0 + px_w / 2, y0 + px_h / 2 + std::min(10.0, px_h * 0.6) * 0.35,
                 std::to_string(n), std::min(10.0, px_h * 0.6), "middle", 0,
                 n == 0 ? "#999" : (t > 0.6 ? "#222" : "white"));
        }
      }
    }
    svg::DrawFrame(c, f, x_ticks, z_ticks, "x (m)", "z (m)", false);
    // colour bar: 1 .. max count of this class
    const double bx = f.left + pw + 14;
    const int steps = 24;
    for (int s = 0; s < steps; ++s) {
      c.Rect(bx, f.top + ph - (s + 1) * ph / steps, 12, ph / steps + 0.3,
             svg::Viridis((s + 0.5) / steps), "none");
    }
    c.Rect(bx, f.top, 12, ph, "none", "#222", 0.6);
    c.Text(bx + 16, f.top + 9, std::to_string(max_n), 10);
    c.Text(bx + 16, f.top + ph, max_n > 0 ? "1" : "0", 10);
    c.Text(bx + 16, f.top + ph / 2 + 4, "count", 10);
  }
  return c.Finish();
}

std::string ConcentrationSvg(std::span<const Material> ms, std::span<const int> classes) {
  const int nx = SharedColumns(ms);
  const int nc = SharedClasses(ms);
  std::vector<int> shown;
  for (int k : classes) {
    if (k >= 1 && k <= nc) shown.push_back(k - 1);
  }
  const double pw = 330;
  const double ph = 240;
  const double cell_w = 80 + pw + 16;
  Canvas c(std::max<size_t>(shown.size(), 1) * cell_w + 230, 40 + 30 + ph + 56);
  c.Text(12, 24, "Mean concentration over the rows against position (cf. Fig. 4)", 15, "start", 0,
         "#222", true);
  double y_max = 100.0 / std::max(nx, 1);
  for (const Material& m : ms) {
    for (int k : shown) {
      for (int x = 0; x < nx; ++x) {
        if (std::isfinite(MeanConc(m, k, x))) y_max = std::max(y_max, MeanConc(m, k, x));
      }
    }
  }
  const auto [lo, hi] = svg::NiceRange(0.0, y_max * 1.05);
  for (size_t p = 0; p < shown.size(); ++p) {
    const int k = shown[p];
    const Frame f{p * cell_w + 80, 70, pw, ph, 0.5, nx + 0.5, lo, hi};
    c.Text(f.left, 60, ClassName(k) + " (" + ClassRange(ms[0].seg.classes(k)) + ")", 13, "start", 0,
           "#222", true);
    svg::DrawFrame(c, f, PositionTicks(nx), svg::NumberTicks(svg::NiceTicks(lo, hi, 5)),
                   "position x_n (1 = left end)", "mean concentration (%)");
    const double level = 100.0 / nx;
    c.Line(f.left, f.Y(level), f.left + pw, f.Y(level), "#555", 1.2, "6,4");
    for (size_t s = 0; s < ms.size(); ++s) {
      const std::string color = svg::SeriesColor(static_cast<int>(s));
      std::vector<std::pair<double, double>> pts;
      for (int x = 0; x < nx; ++x) {
        const double v = MeanConc(ms[s], k, x);
        if (std::isfinite(v)) pts.emplace_back(f.X(x + 1), f.Y(v));
      }
      c.Polyline(pts, color, 1.6);
      for (const auto& [px, py] : pts) c.Marker(static_cast<int>(s), px, py, 4, color);
      if (pts.empty()) c.Text(f.left + pw / 2, f.top + ph / 2, "no particles", 12, "middle");
    }
  }
  auto legend = MaterialLegend(ms, false);
  legend.push_back(
      {"no segregation, 100/" + std::to_string(nx) + " = " + Fixed(100.0 / nx, 1) + " %", "#555",
       -2, "6,4"});
  svg::DrawLegend(c, shown.size() * cell_w + 4, 70, legend);
  return c.Finish();
}

namespace {

using svg::Whisker;

// The ± sd of an index of m (0 when it has none).
double SdOf(const Material& m, const std::string& key) {
  const auto it = m.sd.find(key);
  return it == m.sd.end() ? 0.0 : it->second;
}

// An index of m as text, "mean ± sd" where m merges runs.
std::string WithSd(const Material& m, const std::string& key, double value, int digits) {
  return Fixed(value, digits) + (m.runs > 1 ? " ± " + Fixed(SdOf(m, key), digits) : "");
}

}  // namespace

std::string SegregationIndexSvg(std::span<const Material> ms) {
  const int nc = SharedClasses(ms);
  const double nm = static_cast<double>(ms.size());
  const double bar = 22;
  const double group = nm * bar + 26;
  const double pw = std::max(360.0, nc * group);
  const double ph = 240;
  Canvas c(80 + pw + 30 + 170, 40 + 30 + ph + 62);
  c.Text(12, 24, "Segregation index I_seg per size class (Eq. 3, cf. Fig. 5)", 15, "start", 0,
         "#222", true);
  double y_max = 1.0;
  for (const Material& m : ms) {
    for (int k = 0; k < nc; ++k) {
      if (m.seg.classes(k).has_segregation_index()) {
        y_max = std::max(
            y_max, m.seg.classes(k).segregation_index() + SdOf(m, analysis::SegregationKey(k + 1)));
      }
    }
  }
  const auto [lo, hi] = svg::NiceRange(0.0, y_max * 1.12);
  const Frame f{80, 60, pw, ph, 0, static_cast<double>(std::max(nc, 1)), lo, hi};
  svg::DrawFrame(c, f, {}, svg::NumberTicks(svg::NiceTicks(lo, hi, 5)), "", "I_seg (%)");
  const double slot = pw / std::max(nc, 1);
  bool any_low = false;
  for (int k = 0; k < nc; ++k) {
    const double gx = f.left + k * slot + (slot - nm * bar) / 2;
    for (size_t s = 0; s < ms.size(); ++s) {
      const double x = gx + s * bar;
      const v1::SizeClass& sc = ms[s].seg.classes(k);
      if (!sc.has_segregation_index()) {
        c.Text(x + bar / 2, f.Y(0) - 4, "n/a", 9, "middle", 0, "#777");
        continue;
      }
      const double v = sc.segregation_index();
      // a low-count class's bar is hatched-pale and its value starred: noise, not segregation
      c.Rect(x + 1, f.Y(v), bar - 2, f.Y(0) - f.Y(v),
             sc.low_count() ? "#dddddd" : svg::SeriesColor(static_cast<int>(s)), "#222", 0.6);
      const double sd = SdOf(ms[s], analysis::SegregationKey(k + 1));
      Whisker(c, f, x + bar / 2, v, sd);
      c.Text(x + bar / 2, f.Y(v + sd) - 4, Fixed(v, 1) + (sc.low_count() ? "*" : ""), 9, "middle");
      any_low = any_low || sc.low_count();
    }
    c.Text(f.left + (k + 0.5) * slot, f.top + ph + 17, ClassName(k), 12, "middle");
    c.Text(f.left + (k + 0.5) * slot, f.top + ph + 32, ClassRange(ms[0].seg.classes(k)), 10,
           "middle", 0, "#555");
  }
  c.Text(f.left + pw / 2, f.top + ph + 52, "size class", 12, "middle");
  svg::DrawLegend(c, f.left + pw + 16, f.top, MaterialLegend(ms, true));
  if (any_low) {
    c.Text(f.left + pw + 16, f.top + ph - 10,
           "* grey: fewer than " + std::to_string(ms[0].seg.min_class_count()) + " particles", 10,
           "start", 0, "#555");
  }
  return c.Finish();
}

std::string LogRatioSvg(std::span<const Material> ms, int i, int j) {
  const int nx = SharedColumns(ms);
  const double pw = 420;
  const double ph = 260;
  const auto ranges = ms.empty() ? std::vector<std::pair<int, int>>{} : Ranges(ms[0].seg);
  // every point and every fitted line end, for the y range
  std::vector<std::vector<analysis::RatioFit>> fits(ms.size());
  double y_lo = 0.0;
  double y_hi = 0.0;
  for (size_t s = 0; s < ms.size(); ++s) {
    const auto& seg = ms[s].seg;
    if (i > seg.classes_size() || j > seg.classes_size()) continue;
    const auto& ci = seg.classes(i - 1).mean_concentration();
    const auto& cj = seg.classes(j - 1).mean_concentration();
    const std::vector<double> vi(ci.begin(), ci.end());
    const std::vector<double> vj(cj.begin(), cj.end());
    const auto all = analysis::FitLogRatio(vi, vj, 1, nx);
    for (double y : all.log_ratio) {
      y_lo = std::min(y_lo, y);
      y_hi = std::max(y_hi, y);
    }
    for (const auto& [first, last] : ranges) {
      fits[s].push_back(analysis::FitLogRatio(vi, vj, first, last));
      if (fits[s].back().ok) {
        for (int n : {first, last}) {
          const double y = fits[s].back().intercept + fits[s].back().slope * n;
          y_lo = std::min(y_lo, y);
          y_hi = std::max(y_hi, y);
        }
      }
    }
  }
  const double pad = 0.08 * std::max(y_hi - y_lo, 0.5);
  const auto [lo, hi] = svg::NiceRange(y_lo - pad, y_hi + pad);
  std::vector<svg::LegendItem> legend;
  for (size_t s = 0; s < ms.size(); ++s) {
    std::string label = ms[s].label + ":";
    for (size_t r = 0; r < ranges.size(); ++r) {
      const auto* p = FindIndex(ms[s].seg, i, j, ranges[r].first, ranges[r].second);
      label.append(r == 0 ? " " : ", ").append(RangeSymbol(r)).append(" = ");
      label.append(p && p->has_a() ? Fixed(p->a(), 3) : std::string("–"));
    }
    legend.push_back({label, svg::SeriesColor(static_cast<int>(s)), static_cast<int>(s), "-"});
  }
  size_t longest = 0;
  for (const auto& it : legend) longest = std::max(longest, it.label.size());
  Canvas c(80 + pw + 24 + 40 + 6.6 * static_cast<double>(longest), 40 + 40 + ph + 56);
  c.Text(12, 24,
         "log₁₀ ratio of mean concentrations Dp" + std::to_string(i) + " / Dp" + std::to_string(j) +
             " against position (Eq. 4, cf. Figs. 6–7)",
         15, "start", 0, "#222", true);
  const Frame f{80, 70, pw, ph, 0.5, nx + 0.5, lo, hi};
  // shaded fit ranges, labelled with their symbol
  static const char* kBands[] = {"#eef3fa", "#fbf0e6", "#eef8f1", "#f7eef5"};
  for (size_t r = 0; r < ranges.size(); ++r) {
    const double x0 = f.X(std::max(0.5, ranges[r].first - (r == 0 ? 0.5 : 0.0)));
    const double x1 =
        f.X(std::min(nx + 0.5, ranges[r].second + (r + 1 == ranges.size() ? 0.5 : 0.0)));
    c.Rect(x0, f.top, x1 - x0, ph, kBands[r % 4]);
    c.Text((x0 + x1) / 2, f.top - 6,
           RangeSymbol(r) + ": positions " + RangeName(ranges[r].first, ranges[r].second), 11,
           "middle", 0, "#444");
  }
  svg::DrawFrame(c, f, PositionTicks(nx), svg::NumberTicks(svg::NiceTicks(lo, hi, 6)),
                 "position x_n (1 = left end)",
                 "log₁₀(C̄" + std::to_string(i) + " / C̄" + std::to_string(j) + ")");
  if (lo < 0 && hi > 0) c.Line(f.left, f.Y(0), f.left + pw, f.Y(0), "#888", 1.0);
  static const char* kDash[] = {"", "7,4", "2,3", "9,3,2,3"};
  for (size_t s = 0; s < ms.size(); ++s) {
    const std::string color = svg::SeriesColor(static_cast<int>(s));
    for (size_t r = 0; r < fits[s].size(); ++r) {
      const auto& fit = fits[s][r];
      if (!fit.ok) continue;
      const double n0 = ranges[r].first;
      const double n1 = ranges[r].second;
      c.Line(f.X(n0), f.Y(fit.intercept + fit.slope * n0), f.X(n1),
             f.Y(fit.intercept + fit.slope * n1), color, 1.8, kDash[r % 4]);
    }
    const auto& seg = ms[s].seg;
    if (i > seg.classes_size() || j > seg.classes_size()) continue;
    for (int x = 0; x < nx; ++x) {
      const double a = MeanConc(ms[s], i - 1, x);
      const double b = MeanConc(ms[s], j - 1, x);
      if (a > 0 && b > 0) {
        c.Marker(static_cast<int>(s), f.X(x + 1), f.Y(std::log10(a / b)), 4, color);
      }
    }
  }
  svg::DrawLegend(c, f.left + pw + 16, f.top, legend);
  c.Text(f.left + pw + 16, f.top + legend.size() * 17 + 28, "lines: least-squares fits", 10,
         "start", 0, "#555");
  c.Text(f.left + pw + 16, f.top + legend.size() * 17 + 42, "over each range; a = −slope", 10,
         "start", 0, "#555");
  return c.Finish();
}

std::string PercolationSvg(std::span<const Material> ms) {
  const auto ranges = ms.empty() ? std::vector<std::pair<int, int>>{} : Ranges(ms[0].seg);
  std::vector<std::pair<int, int>> pairs;
  if (!ms.empty()) {
    for (const auto& p : ms[0].seg.percolation()) {
      if (std::find(pairs.begin(), pairs.end(), std::pair{p.i(), p.j()}) == pairs.end()) {
        pairs.emplace_back(p.i(), p.j());
      }
    }
  }
  double a_lo = 0.0;
  double a_hi = 0.1;
  for (const Material& m : ms) {
    for (const auto& p : m.seg.percolation()) {
      if (p.has_a()) {
        const double sd = SdOf(m, analysis::PercolationKey(p));
        a_lo = std::min(a_lo, p.a() - sd);
        a_hi = std::max(a_hi, p.a() + sd);
      }
    }
  }
  const auto [lo, hi] = svg::NiceRange(a_lo - 0.05 * (a_hi - a_lo), a_hi * 1.1);
  const double nm = static_cast<double>(ms.size());
  const double bar = 14;
  const double slot = nm * bar + 14;
  const double pw = std::max(360.0, pairs.size() * slot);
  const double ph = 200;
  const double cell_h = 36 + ph + 50;
  Canvas c(80 + pw + 30 + 170, 40 + std::max<size_t>(ranges.size(), 1) * cell_h);
  c.Text(12, 24, "Percolation index a_ij per pair of classes (Eq. 4, cf. Fig. 8)", 15, "start", 0,
         "#222", true);
  for (size_t r = 0; r < ranges.size(); ++r) {
    const double oy = 40 + r * cell_h;
    const Frame f{80, oy + 30, pw, ph, 0, static_cast<double>(pairs.size()), lo, hi};
    c.Text(f.left, oy + 20,
           RangeSymbol(r) + ": fit over positions " + RangeName(ranges[r].first, ranges[r].second),
           13, "start", 0, "#222", true);
    svg::DrawFrame(c, f, {}, svg::NumberTicks(svg::NiceTicks(lo, hi, 5)), "",
                   RangeSymbol(r) + "_ij (-)");
    if (lo < 0) c.Line(f.left, f.Y(0), f.left + pw, f.Y(0), "#444", 1.0);
    const double w = pw / std::max<size_t>(pairs.size(), 1);
    for (size_t q = 0; q < pairs.size(); ++q) {
      const double gx = f.left + q * w + (w - nm * bar) / 2;
      for (size_t s = 0; s < ms.size(); ++s) {
        const auto* p = FindIndex(ms[s].seg, pairs[q].first, pairs[q].second, ranges[r].first,
                                  ranges[r].second);
        const double x = gx + s * bar;
        if (!p || !p->has_a()) {
          c.Text(x + bar / 2, f.Y(0) - 3, "×", 10, "middle", 0, "#777");
          continue;
        }
        const double y0 = f.Y(0);
        const double y1 = f.Y(p->a());
        c.Rect(x + 1, std::min(y0, y1), bar - 2, std::abs(y1 - y0),
               svg::SeriesColor(static_cast<int>(s)), "#222", 0.5);
        Whisker(c, f, x + bar / 2, p->a(), SdOf(ms[s], analysis::PercolationKey(*p)));
      }
      c.Text(f.left + (q + 0.5) * w, f.top + ph + 17,
             std::to_string(pairs[q].first) + "," + std::to_string(pairs[q].second), 11, "middle");
    }
    c.Text(f.left + pw / 2, f.top + ph + 36, "pair i,j (Dp_i finer, Dp_j coarser)", 12, "middle");
    if (r == 0) {
      const double h = svg::DrawLegend(c, f.left + pw + 16, f.top, MaterialLegend(ms, true));
      c.Text(f.left + pw + 16, f.top + h + 16, "× = no value", 10, "start", 0, "#555");
      c.Text(f.left + pw + 16, f.top + h + 30, "(fewer than 2 points)", 10, "start", 0, "#555");
    }
  }
  return c.Finish();
}

std::vector<int> DefaultProfileClasses(int nc) {
  if (nc <= 0) return {};
  if (nc == 1) return {1};
  return {1, nc};
}

std::vector<std::pair<int, int>> DefaultRatioPairs(int nc) {
  std::vector<std::pair<int, int>> pairs;
  if (nc >= 2) pairs = {{1, 2}};
  if (nc >= 4) pairs.emplace_back(nc - 1, nc);
  return pairs;
}

std::vector<Figure> ReportFigures(std::span<const Material> ms,
                                  std::span<const int> profile_classes,
                                  std::span<const std::pair<int, int>> ratio_pairs) {
  std::vector<Figure> figs;
  const int nx = SharedColumns(ms);
  const int nc = SharedClasses(ms);
  for (size_t s = 0; s < ms.size(); ++s) {
    const Material& m = ms[s];
    const int nz = m.seg.z_sections();
    std::string t;
    for (int k = 0; k < m.seg.classes_size(); ++k) {
      const v1::SizeClass& sc = m.seg.classes(k);
      t += "<details><summary>" + svg::Escape(ClassName(k) + " (" + ClassRange(sc) + ")") +
           ": counts n(x, z), top row first</summary><table><tr>" + Th("row z");
      for (int x = 0; x < m.seg.x_sections(); ++x) t += Th(Numbered("x", x + 1));
      t += "</tr>";
      for (int z = nz - 1; z >= 0; --z) {
        t += "<tr>" + Td(std::to_string(z + 1));
        for (int x = 0; x < m.seg.x_sections(); ++x) {
          const int idx = analysis::CountIndex(x, z, nz);
          t += Td(std::to_string(idx < sc.counts_size() ? sc.counts(idx) : 0));
        }
        t += "</tr>";
      }
      t += "</table></details>";
    }
    figs.push_back({"fig3_counts_" + std::to_string(s + 1) + ".svg",
                    "Fig. 3 — particles per section: " + m.label, CountMapsSvg(m), t});
  }
  {
    std::string t = "<table><tr>" + Th("class") + Th("material") + Th("rows used");
    for (int x = 0; x < nx; ++x) t += Th(Numbered("x", x + 1) + " (%)");
    t += "</tr>";
    for (int k : profile_classes) {
      if (k < 1 || k > nc) continue;
      for (const Material& m : ms) {
        t += "<tr>" + Td(ClassName(k - 1)) + Td(m.label) +
             Td(std::to_string(m.seg.classes(k - 1).rows_used()));
        for (int x = 0; x < nx; ++x) t += Td(Fixed(MeanConc(m, k - 1, x), 2));
        t += "</tr>";
      }
    }
    figs.push_back({"fig4_concentration.svg", "Fig. 4 — mean concentration against position",
                    ConcentrationSvg(ms, profile_classes), t + "</table>"});
  }
  {
    std::string t = "<table><tr>" + Th("class") + Th("d");
    for (const Material& m : ms) t += Th(m.label + ": N") + Th(m.label + ": I_seg (%)");
    t += "</tr>";
    for (int k = 0; k < nc; ++k) {
      t += "<tr>" + Td(ClassName(k)) + Td(ClassRange(ms[0].seg.classes(k)));
      for (const Material& m : ms) {
        const v1::SizeClass& sc = m.seg.classes(k);
        t += Td(std::to_string(sc.count()) + (sc.low_count() ? " (low)" : "")) +
             Td(sc.has_segregation_index()
                    ? WithSd(m, analysis::SegregationKey(k + 1), sc.segregation_index(), 2) +
                          (sc.low_count() ? "*" : "")
                    : "–");
      }
      t += "</tr>";
    }
    figs.push_back({"fig5_segregation_index.svg", "Fig. 5 — segregation index",
                    SegregationIndexSvg(ms), t + "</table>"});
  }
  for (const auto& [i, j] : ratio_pairs) {
    if (i < 1 || j < 1 || i > nc || j > nc || i == j) continue;
    std::string t = "<table><tr>" + Th("material");
    for (int x = 0; x < nx; ++x) t += Th(Numbered("x", x + 1));
    t += "</tr>";
    for (const Material& m : ms) {
      t += "<tr>" + Td(m.label);
      for (int x = 0; x < nx; ++x) {
        const double a = MeanConc(m, i - 1, x);
        const double b = MeanConc(m, j - 1, x);
        t += Td(a > 0 && b > 0 ? Fixed(std::log10(a / b), 3) : "–");
      }
      t += "</tr>";
    }
    figs.push_back(
        {"fig6_log_ratio_" + std::to_string(i) + "_" + std::to_string(j) + ".svg",
         "Figs. 6–7 — log₁₀ concentration ratio Dp" + std::to_string(i) + "/Dp" + std::to_string(j),
         LogRatioSvg(ms, i, j), t + "</table>"});
  }
  {
    const auto ranges = ms.empty() ? std::vector<std::pair<int, int>>{} : Ranges(ms[0].seg);
    std::string t = "<table><tr>" + Th("i,j");
    for (size_t r = 0; r < ranges.size(); ++r) {
      for (const Material& m : ms) {
        t += Th(RangeSymbol(r) + " (" + RangeName(ranges[r].first, ranges[r].second) +
                "): " + m.label);
      }
    }
    t += "</tr>";
    for (int i = 1; i <= nc; ++i) {
      for (int j = i + 1; j <= nc; ++j) {
        t += "<tr>" + Td(std::to_string(i) + "," + std::to_string(j));
        for (const auto& [first, last] : ranges) {
          for (const Material& m : ms) {
            const auto* p = FindIndex(m.seg, i, j, first, last);
            t += p && p->has_a()
                     ? Td(WithSd(m, analysis::PercolationKey(*p), p->a(), 3) + " (" +
                          std::to_string(p->points()) + " pts)")
                     : "<td title=\"" + svg::Escape(p ? p->reason() : "not computed") + "\">–</td>";
          }
        }
        t += "</tr>";
      }
    }
    figs.push_back({"fig8_percolation.svg", "Fig. 8 — percolation indices", PercolationSvg(ms),
                    t + "</table>"});
  }
  return figs;
}

std::string ReportHtml(std::span<const Material> ms, std::span<const Figure> figures) {
  std::string h =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
      "<title>segfill segregation report</title><style>"
      "body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;margin:24px;color:#222}"
      "table{border-collapse:collapse;margin:8px 0 24px;font-size:13px}"
      "td,th{border:1px solid #bbb;padding:3px 7px;text-align:right}"
      "th{background:#f0f0f0}figure{margin:0}"
      "</style></head><body>\n<h1>Segregation report</h1>\n"
      "<p>Definitions: docs/analysis.md (the paper's Eqs. 3 and 4). Concentrations and I_seg "
      "in %, lengths in m. A material of several runs shows the mean ± sample standard "
      "deviation of I_seg and a_ij over them, their mean profiles and their pooled counts."
      "</p>\n<table><tr>" +
      Th("material") + Th("runs") + Th("source") + Th("particles analysed") + Th("x range (m)") +
      Th("floor (m)") + Th("top centre (m)") + Th("sections x × z") + Th("normalisation") + "</tr>";
  for (const Material& m : ms) {
    int64_t n = 0;
    for (const auto& sc : m.seg.classes()) n += sc.count();
    h += "<tr>" + Td(m.label) + Td(std::to_string(m.runs)) + Td(m.source) + Td(std::to_string(n)) +
         Td(Num(m.seg.x_min(), 4) + " – " + Num(m.seg.x_max(), 4)) + Td(Num(m.seg.z_bottom(), 4)) +
         Td(Num(m.seg.z_top(), 4)) +
         Td(std::to_string(m.seg.x_sections()) + " × " + std::to_string(m.seg.z_sections())) +
         Td(m.seg.normalization() == "NORMALIZATION_TOTAL" ? "total" : "row") + "</tr>";
  }
  h += "</table>\n";
  // what the runs themselves warned of: a bed short of the feed, one not at rest
  std::string warnings;
  for (const Material& m : ms) {
    for (const std::string& w : m.warnings)
      warnings += "<li>" + svg::Escape(m.label) + " — " + svg::Escape(w) + "</li>";
  }
  if (!warnings.empty())
    h += "<h2>Warnings of the runs</h2>\n<ul id=\"warnings\">" + warnings + "</ul>\n";
  for (const Figure& f : figures) {
    h += "<h2>" + svg::Escape(f.title) + "</h2>\n<figure>" + f.svg + "<figcaption><a href=\"" +
         svg::Escape(f.file) + "\">" + svg::Escape(f.file) + "</a></figcaption></figure>\n" +
         f.table_html + "\n";
  }
  return h + "</body></html>\n";
}

}  // namespace segfill::cli
