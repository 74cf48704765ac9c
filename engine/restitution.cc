#include "restitution.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <unordered_map>

namespace segfill::contact {

namespace {

// Dimensionless impact with m* = 1, (4/3) E* sqrt(R*) = 1 and v0 = 1, so that
// F = delta^(3/2) and eta = c0 sqrt(S_n) = c0 sqrt(1.5) delta^(1/4).
double Acceleration(double prefactor, double overlap, double rate) {
  if (overlap <= 0.0) return 0.0;
  const double force = overlap * std::sqrt(overlap) +
                       prefactor * std::sqrt(1.5) * std::sqrt(std::sqrt(overlap)) * rate;
  return force > 0.0 ? -force : 0.0;
}

// One dimensionless impact: the rebound speed and the peak overlap.
struct DimensionlessImpact {
  double restitution = 0.0;
  double peak_overlap = 0.0;
};

DimensionlessImpact Integrate(double prefactor) {
  // the undamped contact lasts ~3.2 time units; 1e-4 resolves it finely
  constexpr double kStep = 1e-4;
  double overlap = 0.0;
  double rate = 1.0;
  DimensionlessImpact out;
  for (int i = 0; i < 1000000; ++i) {
    const double k1x = rate, k1v = Acceleration(prefactor, overlap, rate);
    const double k2x = rate + 0.5 * kStep * k1v;
    const double k2v = Acceleration(prefactor, overlap + 0.5 * kStep * k1x, k2x);
    const double k3x = rate + 0.5 * kStep * k2v;
    const double k3v = Acceleration(prefactor, overlap + 0.5 * kStep * k2x, k3x);
    const double k4x = rate + kStep * k3v;
    const double k4v = Acceleration(prefactor, overlap + kStep * k3x, k4x);
    const double next_overlap = overlap + kStep / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double next_rate = rate + kStep / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (next_overlap <= 0.0 && i > 0) {
      // separation: interpolate the rate at delta = 0 (force is ~0 there)
      out.restitution = -next_rate;
      return out;
    }
    overlap = next_overlap;
    rate = next_rate;
    out.peak_overlap = std::max(out.peak_overlap, overlap);
  }
  return out;
}

}  // namespace

double RestitutionForPrefactor(double prefactor) { return Integrate(prefactor).restitution; }

double PeakOverlapRatioForPrefactor(double prefactor) {
  // undamped peak in these units: (5 m* v0^2 / (4 K))^(2/5) = 1.25^(2/5)
  return Integrate(prefactor).peak_overlap / std::pow(1.25, 0.4);
}

namespace {

// e(c0) falls monotonically from 1 at c0 = 0: bracket the root, then the
// Illinois variant of regula falsi, to the width a 48-step bisection of the
// bracket reaches (about 1e-14 relative) in about a tenth of the impacts.
double SolvePrefactor(double restitution) {
  double low = 0.0, high = 1.0;
  while (RestitutionForPrefactor(high) > restitution && high < 1e3) high *= 2.0;
  double f_low = 1.0 - restitution;
  double f_high = RestitutionForPrefactor(high) - restitution;
  if (f_high >= 0.0) return high;  // beyond the bracket's reach: the largest tried
  const double width = high * 0x1.0p-48;
  int kept_side = 0;  // +1: low kept last time, -1: high kept
  for (int i = 0; i < 100 && high - low > width; ++i) {
    const double c = std::clamp(high - f_high * (high - low) / (f_high - f_low), low, high);
    const double f = RestitutionForPrefactor(c) - restitution;
    if (std::abs(f) < 1e-15) return c;
    if (f > 0.0) {
      low = c;
      f_low = f;
      if (kept_side == -1) f_high *= 0.5;
      kept_side = -1;
    } else {
      high = c;
      f_high = f;
      if (kept_side == +1) f_low *= 0.5;
      kept_side = +1;
    }
  }
  return 0.5 * (low + high);
}

}  // namespace

double PrefactorForRestitution(double restitution) {
  if (restitution >= 1.0) return 0.0;
  // the bisection integrates about 50 impacts (~50 ms); a lab's scenes reuse
  // a few restitutions, so each is solved once per process (the same value)
  static std::mutex mu;
  static std::unordered_map<double, double> solved;
  constexpr size_t kMaxSolved = 1 << 16;
  {
    std::lock_guard lock(mu);
    if (const auto it = solved.find(restitution); it != solved.end()) return it->second;
  }
  const double prefactor = SolvePrefactor(restitution);
  std::lock_guard lock(mu);
  if (solved.size() < kMaxSolved) solved.emplace(restitution, prefactor);
  return prefactor;
}

}  // namespace segfill::contact
