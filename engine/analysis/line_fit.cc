#include "analysis/line_fit.h"

#include <cmath>

namespace segfill::analysis {

double LineFit::SeAt(double x) const {
  if (!ok) return 0.0;
  return residual_sd * std::sqrt(1.0 / n + (x - x_mean) * (x - x_mean) / sxx);
}

LineFit FitLine(std::span<const double> xs, std::span<const double> ys) {
  LineFit f;
  f.n = static_cast<int>(xs.size());
  if (f.n < 2 || ys.size() != xs.size()) return f;
  double x_sum = 0.0;
  double y_sum = 0.0;
  for (int k = 0; k < f.n; ++k) {
    x_sum += xs[k];
    y_sum += ys[k];
  }
  f.x_mean = x_sum / f.n;
  const double y_mean = y_sum / f.n;
  double sxy = 0.0;
  for (int k = 0; k < f.n; ++k) {
    f.sxx += (xs[k] - f.x_mean) * (xs[k] - f.x_mean);
    sxy += (xs[k] - f.x_mean) * (ys[k] - y_mean);
  }
  if (!(f.sxx > 0.0)) return f;
  f.ok = true;
  f.slope = sxy / f.sxx;
  f.intercept = y_mean - f.slope * f.x_mean;
  if (f.n > 2) {
    double ss = 0.0;
    for (int k = 0; k < f.n; ++k) ss += std::pow(ys[k] - f.At(xs[k]), 2);
    f.residual_sd = std::sqrt(ss / (f.n - 2));
    f.slope_se = f.residual_sd / std::sqrt(f.sxx);
    f.intercept_se = f.residual_sd * std::sqrt(1.0 / f.n + f.x_mean * f.x_mean / f.sxx);
  }
  return f;
}

}  // namespace segfill::analysis
