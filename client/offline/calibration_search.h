// The search behind `segfill calibrate` (docs/calibration.md): a scene
// parameter (the rolling shape coefficient alpha, or the sliding friction)
// searched for the value whose test heap has a measured angle of repose.
// A grid over the range, secant steps inside the bracket of the measured
// angle while the bracket's ends differ beyond their seeds' scatter, and a
// least-squares line through the runs around the crossing, whose inverse
// gives the value and, from the seeds' scatter and the measurement's
// uncertainty, its standard deviation.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "analysis/line_fit.h"

namespace segfill::cli {

// A parameter value and the angles of repose its seeds gave, degrees.
struct CalibrationPoint {
  double value = 0.0;
  std::vector<double> angles_deg;

  double Mean() const;
  double Sd() const;  // sample standard deviation; 0 for fewer than 2 angles
  double Se() const;  // Sd / sqrt(n)
};

struct CalibrationSearch {
  double low = 0.0;  // the range searched, in the parameter's unit
  double high = 0.0;
  bool log_scale = false;  // grid, steps and the line in log10(value)
  int grid_points = 5;
  int refinements = 3;         // secant steps after the grid, at most
  double target_deg = 0.0;     // the measured angle of repose
  double target_sd_deg = 0.0;  // its standard deviation (0 = exact)

  // the coordinate the search is linear in, and back
  double Coordinate(double value) const;
  double Value(double coordinate) const;
};

// Values are rounded to 3 significant digits: labels stay short and a rerun
// asks for the same scenes (the daemon's cache answers them).
double RoundValue(double value);

// The grid: grid_points values evenly spaced in the coordinate, ends included.
std::vector<double> GridValues(const CalibrationSearch& search);

// Indices (into points sorted by value) of the adjacent pair whose mean
// angles straddle the target, the first such pair from the low end; none
// when every mean lies on one side. Points without angles are skipped.
struct Bracket {
  size_t low = 0;
  size_t high = 0;
};
std::optional<Bracket> FindBracket(const std::vector<CalibrationPoint>& sorted, double target_deg);

// The next value to run: the secant's crossing of the target between the
// bracket's ends, kept within the middle half of the bracket. None when there
// is no bracket, when its ends' means differ by less than twice their
// combined standard error (a step would follow the seeds' noise), or when
// the rounded value has been run.
std::optional<double> NextValue(const std::vector<CalibrationPoint>& sorted,
                                const CalibrationSearch& search);

enum class FitStatus {
  kFitted,        // the line crosses the target inside the bracket's runs
  kOutsideRange,  // every mean angle lies above, or below, the target
  kNotResolved,   // the slope is within two standard errors of zero
};

struct CalibrationFit {
  FitStatus status = FitStatus::kOutsideRange;
  std::string note;        // why, for a status other than kFitted
  double value = 0.0;      // the fitted parameter (for kOutsideRange: the nearer end)
  double value_low = 0.0;  // its one-standard-deviation interval
  double value_high = 0.0;
  double coordinate = 0.0;     // value in the search coordinate
  double coordinate_sd = 0.0;  // its standard deviation there
  // what one heap's scatter (the runs' residual sd) is in the coordinate
  double seed_spread_coordinate = 0.0;
  analysis::LineFit line;  // angle (deg) against the coordinate
  double line_from = 0.0;  // coordinate range of the runs the line was fitted to
  double line_to = 0.0;
  int runs = 0;  // seeds' angles in the line
};

// The fit over the bracket's points and one neighbour on each side: every
// seed's angle against the coordinate. The coordinate's variance is
// (target_sd^2 + the line's standard error at the crossing^2) / slope^2.
CalibrationFit FitCalibration(const std::vector<CalibrationPoint>& sorted,
                              const CalibrationSearch& search);

std::string FitStatusText(FitStatus status);  // "fitted", "outside_range", "not_resolved"

}  // namespace segfill::cli
