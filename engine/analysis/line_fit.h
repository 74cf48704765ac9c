// An ordinary least-squares line y = intercept + slope x with the standard
// errors of its coefficients: the angle of repose's surface fit and the
// calibration's angle against a parameter (docs/calibration.md).
#pragma once

#include <span>

namespace segfill::analysis {

struct LineFit {
  bool ok = false;  // at least two distinct x
  int n = 0;
  double slope = 0.0;
  double intercept = 0.0;
  double slope_se = 0.0;  // standard error of the slope; 0 for n = 2
  double intercept_se = 0.0;
  double residual_sd = 0.0;  // sqrt(sum of squared residuals / (n - 2)); 0 for n = 2
  double x_mean = 0.0;
  double sxx = 0.0;  // sum (x - x_mean)^2

  double At(double x) const { return intercept + slope * x; }
  // Standard error of the fitted line's value at x: residual_sd sqrt(1/n + (x - x_mean)^2 / sxx).
  double SeAt(double x) const;
};

// The fit of ys against xs (same length); ok false when fewer than two distinct x.
LineFit FitLine(std::span<const double> xs, std::span<const double> ys);

}  // namespace segfill::analysis
