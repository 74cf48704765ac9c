#include "offline/calibration_search.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace segfill::cli {
namespace {

bool HasAngles(const CalibrationPoint& p) { return !p.angles_deg.empty(); }

}  // namespace

double CalibrationPoint::Mean() const {
  double sum = 0.0;
  for (double a : angles_deg) sum += a;
  return angles_deg.empty() ? 0.0 : sum / static_cast<double>(angles_deg.size());
}

double CalibrationPoint::Sd() const {
  const size_t n = angles_deg.size();
  if (n < 2) return 0.0;
  const double mean = Mean();
  double ss = 0.0;
  for (double a : angles_deg) ss += (a - mean) * (a - mean);
  return std::sqrt(ss / static_cast<double>(n - 1));
}

double CalibrationPoint::Se() const {
  return angles_deg.empty() ? 0.0 : Sd() / std::sqrt(static_cast<double>(angles_deg.size()));
}

double CalibrationSearch::Coordinate(double value) const {
  return log_scale ? std::log10(value) : value;
}

double CalibrationSearch::Value(double coordinate) const {
  return log_scale ? std::pow(10.0, coordinate) : coordinate;
}

double RoundValue(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.3g", value);
  return std::strtod(text, nullptr);
}

std::vector<double> GridValues(const CalibrationSearch& search) {
  const int n = std::max(2, search.grid_points);
  const double from = search.Coordinate(search.low);
  const double to = search.Coordinate(search.high);
  std::vector<double> values;
  for (int k = 0; k < n; ++k) {
    values.push_back(RoundValue(search.Value(from + (to - from) * k / (n - 1))));
  }
  return values;
}

std::optional<Bracket> FindBracket(const std::vector<CalibrationPoint>& sorted, double target_deg) {
  std::optional<size_t> last;
  for (size_t k = 0; k < sorted.size(); ++k) {
    if (!HasAngles(sorted[k])) continue;
    if (last && (sorted[*last].Mean() - target_deg) * (sorted[k].Mean() - target_deg) <= 0.0) {
      return Bracket{*last, k};
    }
    last = k;
  }
  return std::nullopt;
}

std::optional<double> NextValue(const std::vector<CalibrationPoint>& sorted,
                                const CalibrationSearch& search) {
  const auto bracket = FindBracket(sorted, search.target_deg);
  if (!bracket) return std::nullopt;
  const CalibrationPoint& a = sorted[bracket->low];
  const CalibrationPoint& b = sorted[bracket->high];
  const double difference = b.Mean() - a.Mean();
  if (std::abs(difference) < 2.0 * std::hypot(a.Se(), b.Se()) || difference == 0.0) {
    return std::nullopt;
  }
  const double ua = search.Coordinate(a.value);
  const double ub = search.Coordinate(b.value);
  const double secant = ua + (search.target_deg - a.Mean()) / difference * (ub - ua);
  const double quarter = 0.25 * (ub - ua);
  const double value = RoundValue(search.Value(std::clamp(secant, ua + quarter, ub - quarter)));
  for (const CalibrationPoint& p : sorted) {
    if (p.value == value) return std::nullopt;
  }
  return value;
}

CalibrationFit FitCalibration(const std::vector<CalibrationPoint>& sorted,
                              const CalibrationSearch& search) {
  CalibrationFit fit;
  std::vector<size_t> measured;
  for (size_t k = 0; k < sorted.size(); ++k) {
    if (HasAngles(sorted[k])) measured.push_back(k);
  }
  if (measured.empty()) {
    fit.note = "no run measured an angle";
    return fit;
  }
  const auto bracket = FindBracket(sorted, search.target_deg);
  if (!bracket) {
    // the end whose mean angle is nearer the target
    const CalibrationPoint& first = sorted[measured.front()];
    const CalibrationPoint& last = sorted[measured.back()];
    const bool nearer_first =
        std::abs(first.Mean() - search.target_deg) <= std::abs(last.Mean() - search.target_deg);
    fit.value = fit.value_low = fit.value_high = (nearer_first ? first : last).value;
    fit.coordinate = search.Coordinate(fit.value);
    char text[160];
    std::snprintf(text, sizeof(text),
                  "the measured %.2f deg is outside the mean angles over the range "
                  "(%.2f deg at %.3g, %.2f deg at %.3g): widen the range",
                  search.target_deg, first.Mean(), first.value, last.Mean(), last.value);
    fit.note = text;
    return fit;
  }
  // the bracket's points and one measured neighbour on each side
  const auto at = std::find(measured.begin(), measured.end(), bracket->low) - measured.begin();
  const size_t from = measured[std::max<std::ptrdiff_t>(0, at - 1)];
  const size_t to = measured[std::min<std::ptrdiff_t>(measured.size() - 1, at + 2)];
  std::vector<double> us;
  std::vector<double> angles;
  for (size_t k = from; k <= to; ++k) {
    for (double a : sorted[k].angles_deg) {
      us.push_back(search.Coordinate(sorted[k].value));
      angles.push_back(a);
    }
  }
  fit.line = analysis::FitLine(us, angles);
  fit.runs = static_cast<int>(angles.size());
  fit.line_from = search.Coordinate(sorted[from].value);
  fit.line_to = search.Coordinate(sorted[to].value);
  const double slope = fit.line.slope;
  if (!fit.line.ok || slope == 0.0 || std::abs(slope) < 2.0 * fit.line.slope_se) {
    fit.status = FitStatus::kNotResolved;
    char text[200];
    std::snprintf(text, sizeof(text),
                  "the angle changes by %.3g +- %.3g deg per %s: within two standard errors of "
                  "no change, so the angle does not resolve it",
                  slope, fit.line.slope_se, search.log_scale ? "decade" : "unit");
    fit.note = text;
  } else {
    fit.status = FitStatus::kFitted;
  }
  if (slope == 0.0) return fit;
  fit.coordinate = (search.target_deg - fit.line.intercept) / slope;
  const double se_line = fit.line.SeAt(fit.coordinate);
  fit.coordinate_sd = std::hypot(search.target_sd_deg, se_line) / std::abs(slope);
  fit.seed_spread_coordinate = fit.line.residual_sd / std::abs(slope);
  fit.value = search.Value(fit.coordinate);
  fit.value_low = search.Value(fit.coordinate - fit.coordinate_sd);
  fit.value_high = search.Value(fit.coordinate + fit.coordinate_sd);
  return fit;
}

std::string FitStatusText(FitStatus status) {
  switch (status) {
    case FitStatus::kFitted:
      return "fitted";
    case FitStatus::kOutsideRange:
      return "outside_range";
    case FitStatus::kNotResolved:
      return "not_resolved";
  }
  return "";
}

}  // namespace segfill::cli
