#include "analysis/repose_angle.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "analysis/json_report.h"

namespace segfill::analysis {
namespace {

constexpr double kDegreesPerRadian = 180.0 / std::numbers::pi;

// The columns from the apex outward in direction step (-1 left, +1 right)
// whose tops lie in the fit band, up to the toe (the first column below the
// band) or the wall margin.
FlankFit FitFlank(const ReposeAngle& heap, int apex, int step, const ReposeSettings& s,
                  double margin) {
  FlankFit flank;
  const double low = s.low_fraction * heap.heap_height;
  const double high = s.high_fraction * heap.heap_height;
  std::vector<double> xs;
  std::vector<double> zs;
  const int n = static_cast<int>(heap.column_x.size());
  for (int k = apex + step; k >= 0 && k < n; k += step) {
    const double x = heap.column_x[k];
    if (x - s.x_min < margin || s.x_max - x < margin) break;
    const double top = heap.column_top[k];
    if (top < low) break;  // the toe
    if (top > high) continue;
    xs.push_back(x);
    zs.push_back(top);
  }
  flank.points = static_cast<int>(xs.size());
  if (flank.points < s.min_points) {
    flank.reason = std::to_string(flank.points) + " columns in the fit band, " +
                   std::to_string(s.min_points) + " needed";
    return flank;
  }
  flank.line = FitLine(xs, zs);
  flank.ok = flank.line.ok;
  flank.x_first = xs.front();
  flank.x_last = xs.back();
  // rising toward the apex: the left flank's slope is positive, the right's negative
  const double slope = flank.line.slope * (step < 0 ? 1.0 : -1.0);
  flank.angle_deg = std::atan(slope) * kDegreesPerRadian;
  flank.angle_se_deg = flank.line.slope_se / (1.0 + slope * slope) * kDegreesPerRadian;
  return flank;
}

// "reason" and the angles of a fit that may not have succeeded
std::string OutcomeJson(bool ok, const std::string& reason, double angle_deg, double se_deg) {
  return std::string("\"ok\":") + (ok ? "true" : "false") +
         ",\"reason\":" + (ok ? "null" : JsonString(reason)) +
         ",\"angle_deg\":" + (ok ? JsonNumber(angle_deg) : "null") +
         ",\"angle_se_deg\":" + (ok ? JsonNumber(se_deg) : "null");
}

std::string FlankJson(const FlankFit& f) {
  return std::string("{") + OutcomeJson(f.ok, f.reason, f.angle_deg, f.angle_se_deg) +
         ",\"points\":" + std::to_string(f.points) +
         ",\"x_first_m\":" + (f.ok ? JsonNumber(f.x_first) : "null") +
         ",\"x_last_m\":" + (f.ok ? JsonNumber(f.x_last) : "null") + "}";
}

}  // namespace

std::string ReposeAngleJson(const ReposeAngle& heap) {
  return std::string("{") + OutcomeJson(heap.ok, heap.reason, heap.angle_deg, heap.angle_se_deg) +
         ",\"heap_height_m\":" + JsonNumber(heap.heap_height) +
         ",\"apex_x_m\":" + JsonNumber(heap.apex_x) +
         ",\"bin_width_m\":" + JsonNumber(heap.bin_width) + ",\"left\":" + FlankJson(heap.left) +
         ",\"right\":" + FlankJson(heap.right) + "}";
}

ReposeAngle MeasureReposeAngle(std::span<const BedParticle> bed, const ReposeSettings& s) {
  ReposeAngle heap;
  double d_max = 0.0;
  for (const BedParticle& p : bed) d_max = std::max(d_max, p.d);
  heap.bin_width = s.bin_width > 0.0 ? s.bin_width : d_max;
  if (!(s.x_max > s.x_min) || !(heap.bin_width > 0.0)) {
    heap.reason = bed.empty() ? "the bed is empty" : "no x range or column width";
    return heap;
  }
  const int n = std::max(1, static_cast<int>(std::floor((s.x_max - s.x_min) / heap.bin_width)));
  const double width = (s.x_max - s.x_min) / n;  // whole columns over the range
  heap.bin_width = width;
  heap.column_x.resize(n);
  heap.column_top.assign(n, 0.0);
  for (int k = 0; k < n; ++k) heap.column_x[k] = s.x_min + (k + 0.5) * width;
  for (const BedParticle& p : bed) {
    if (p.x < s.x_min || p.x > s.x_max) continue;
    const int k = std::clamp(static_cast<int>((p.x - s.x_min) / width), 0, n - 1);
    heap.column_top[k] = std::max(heap.column_top[k], p.z + p.d / 2 - s.z_bottom);
  }
  const int apex = static_cast<int>(
      std::max_element(heap.column_top.begin(), heap.column_top.end()) - heap.column_top.begin());
  heap.heap_height = heap.column_top[apex];
  heap.apex_x = heap.column_x[apex];
  const double margin = s.wall_margin < 0.0 ? width : s.wall_margin;
  heap.left = FitFlank(heap, apex, -1, s, margin);
  heap.right = FitFlank(heap, apex, +1, s, margin);
  int fitted = 0;
  double variance = 0.0;
  for (const FlankFit* f : {&heap.left, &heap.right}) {
    if (!f->ok) continue;
    ++fitted;
    heap.angle_deg += f->angle_deg;
    variance += f->angle_se_deg * f->angle_se_deg;
  }
  if (fitted == 0) {
    heap.reason = "no flank to fit: left " + heap.left.reason + ", right " + heap.right.reason;
    return heap;
  }
  heap.ok = true;
  heap.angle_deg /= fitted;
  heap.angle_se_deg = std::sqrt(variance) / fitted;
  return heap;
}

}  // namespace segfill::analysis
