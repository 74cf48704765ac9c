#include "offline/calibration_figure.h"

#include <algorithm>
#include <cmath>

#include "offline/svg.h"

namespace segfill::cli {
namespace {

using svg::Canvas;
using svg::Frame;
using svg::Num;

constexpr const char* kTargetBand = "#fbe3cf";
constexpr const char* kFitBand = "#dbe9f6";
constexpr const char* kRunColor = "#9a9a9a";

// tick marks of the coordinate, labelled with the parameter's values
svg::Ticks CoordinateTicks(const CalibrationSearch& search, double lo, double hi) {
  svg::Ticks ticks;
  for (double t : svg::NiceTicks(lo, hi, 5)) {
    if (t < lo - 1e-12 || t > hi + 1e-12) continue;
    ticks.emplace_back(t, Num(search.Value(t), 3));
  }
  return ticks;
}

}  // namespace

std::string CalibrationSvg(const std::string& title, const std::string& parameter,
                           const CalibrationSearch& search,
                           const std::vector<CalibrationPoint>& sorted, const CalibrationFit& fit) {
  const double u_lo = search.Coordinate(search.low);
  const double u_hi = search.Coordinate(search.high);
  const double pad = 0.04 * (u_hi - u_lo);
  double y_lo = search.target_deg - search.target_sd_deg;
  double y_hi = search.target_deg + search.target_sd_deg;
  for (const CalibrationPoint& p : sorted) {
    for (double a : p.angles_deg) {
      y_lo = std::min(y_lo, a);
      y_hi = std::max(y_hi, a);
    }
  }
  const auto [lo, hi] = svg::NiceRange(y_lo - 0.5, y_hi + 0.5);
  const double pw = 440;
  const double ph = 290;
  Canvas c(80 + pw + 24 + 250, 60 + ph + 80);
  c.Text(12, 24, "Angle of repose against " + parameter + " — " + title, 15, "start", 0, "#222",
         true);
  const Frame f{80, 50, pw, ph, u_lo - pad, u_hi + pad, lo, hi};
  // the fitted value's interval, then the measured angle's band over it, under the frame's lines
  const bool crossed = fit.status != FitStatus::kOutsideRange && fit.line.ok;
  if (crossed) {
    const double x0 = f.X(std::clamp(fit.coordinate - fit.coordinate_sd, f.x_lo, f.x_hi));
    const double x1 = f.X(std::clamp(fit.coordinate + fit.coordinate_sd, f.x_lo, f.x_hi));
    c.Rect(x0, f.top, std::max(1.0, x1 - x0), ph, kFitBand);
  }
  c.Rect(f.left, f.Y(search.target_deg + search.target_sd_deg), pw,
         std::max(1.0, f.Y(search.target_deg - search.target_sd_deg) -
                           f.Y(search.target_deg + search.target_sd_deg)),
         kTargetBand);
  svg::DrawFrame(c, f, CoordinateTicks(search, f.x_lo, f.x_hi),
                 svg::NumberTicks(svg::NiceTicks(lo, hi, 6)),
                 search.log_scale ? parameter + ", log scale" : parameter, "angle of repose (°)");
  c.Line(f.left, f.Y(search.target_deg), f.left + pw, f.Y(search.target_deg), "#D55E00", 1.4,
         "6,4");
  if (crossed) {
    c.Line(f.X(fit.line_from), f.Y(fit.line.At(fit.line_from)), f.X(fit.line_to),
           f.Y(fit.line.At(fit.line_to)), svg::SeriesColor(0), 1.8);
    const double xf = f.X(std::clamp(fit.coordinate, f.x_lo, f.x_hi));
    c.Line(xf, f.top, xf, f.top + ph, svg::SeriesColor(0), 1.2, "2,3");
  }
  for (const CalibrationPoint& p : sorted) {
    if (p.angles_deg.empty()) continue;
    const double x = f.X(search.Coordinate(p.value));
    for (double a : p.angles_deg) c.Circle(x + 7, f.Y(a), 2.2, kRunColor);
    svg::Whisker(c, f, x, p.Mean(), p.Sd());
    c.Marker(0, x, f.Y(p.Mean()), 4.5, svg::SeriesColor(0));
  }
  std::vector<svg::LegendItem> legend = {
      {"mean ± sd over seeds", svg::SeriesColor(0), 0, ""},
      {"one run (seed)", kRunColor, 0, ""},
      {"measured " + Num(search.target_deg, 4) + " ± " + Num(search.target_sd_deg, 2) + "°",
       "#D55E00", -2, "6,4"},
  };
  if (crossed)
    legend.push_back({"least-squares line near the crossing", svg::SeriesColor(0), -2, ""});
  svg::DrawLegend(c, f.left + pw + 16, f.top, legend);
  const double y_result = f.top + legend.size() * 17 + 34;
  c.Text(f.left + pw + 16, y_result, FitStatusText(fit.status) + ": " + Num(fit.value, 3), 12,
         "start", 0, "#222", true);
  if (crossed) {
    c.Text(f.left + pw + 16, y_result + 17,
           "1 sd: " + Num(fit.value_low, 3) + " – " + Num(fit.value_high, 3), 12);
  }
  if (!fit.note.empty()) {
    c.Text(f.left, f.top + ph + 58, fit.note, 11, "start", 0, "#555");
  }
  return c.Finish();
}

}  // namespace segfill::cli
