#include "size_distribution.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace segfill {

double NormalCdf(double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); }

double NormalQuantile(double p) {
  if (p <= 0.0) return -INFINITY;
  if (p >= 1.0) return INFINITY;
  // Acklam (2003) coefficients
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                                 -2.759285104469687e+02, 1.383577518672690e+02,
                                 -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                                 -1.556989798598866e+02, 6.680131188771972e+01,
                                 -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                                 -2.400758277161838e+00, -2.549732539343734e+00,
                                 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                                 2.445134137142996e+00, 3.754408661907416e+00};
  constexpr double kLow = 0.02425;
  double x;
  if (p < kLow) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (p <= 1.0 - kLow) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  } else {
    const double q = std::sqrt(-2.0 * std::log(1.0 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  // one Newton step on the exact CDF
  const double e = NormalCdf(x) - p;
  const double u = e * std::sqrt(2.0 * std::numbers::pi) * std::exp(0.5 * x * x);
  return x - u / (1.0 + 0.5 * x * u);
}

namespace {
double StandardScore(const LogNormalSizes& s, double d) {
  if (s.geometric_std <= 1.0) return d < s.geometric_mean ? -INFINITY : INFINITY;
  return std::log(d / s.geometric_mean) / std::log(s.geometric_std);
}
}  // namespace

double SizeCdf(const LogNormalSizes& s, double d) {
  if (d <= s.d_min) return 0.0;
  if (d >= s.d_max) return 1.0;
  const double lo = NormalCdf(StandardScore(s, s.d_min));
  const double hi = NormalCdf(StandardScore(s, s.d_max));
  return (NormalCdf(StandardScore(s, d)) - lo) / (hi - lo);
}

double SizeQuantile(const LogNormalSizes& s, double u) {
  if (s.geometric_std <= 1.0 || s.d_min >= s.d_max) {
    return std::clamp(s.geometric_mean, s.d_min, s.d_max);
  }
  const double lo = NormalCdf(StandardScore(s, s.d_min));
  const double hi = NormalCdf(StandardScore(s, s.d_max));
  const double z = NormalQuantile(lo + u * (hi - lo));
  const double d = s.geometric_mean * std::pow(s.geometric_std, z);
  return std::clamp(d, s.d_min, s.d_max);
}

double MeanSphereVolume(const LogNormalSizes& s) {
  // midpoint rule in the number fraction: exact enough at 20,000 points
  constexpr int kPoints = 20000;
  double sum = 0.0;
  for (int i = 0; i < kPoints; ++i) {
    const double d = SizeQuantile(s, (i + 0.5) / kPoints);
    sum += d * d * d;
  }
  return std::numbers::pi / 6.0 * sum / kPoints;
}

std::vector<double> SampleDiameters(const LogNormalSizes& s, double solid_volume, int64_t count,
                                    std::mt19937_64& rng) {
  std::vector<double> diameters;
  double volume = 0.0;
  while (count > 0 ? static_cast<int64_t>(diameters.size()) < count : volume < solid_volume) {
    const double d = SizeQuantile(s, Uniform01(rng));
    diameters.push_back(d);
    volume += std::numbers::pi / 6.0 * d * d * d;
  }
  return diameters;
}

}  // namespace segfill
