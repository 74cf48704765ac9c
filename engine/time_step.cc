#include "time_step.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "contact_laws.h"

namespace segfill {

TimeStepLimits ComputeTimeStepLimits(const Model& model, const std::vector<int>& particle_materials,
                                     const std::vector<int>& wall_materials, double d_min,
                                     double max_impact_speed, double rayleigh_fraction,
                                     double restitution_tolerance) {
  TimeStepLimits limits;
  limits.rayleigh_time = std::numeric_limits<double>::infinity();
  limits.collision_time = std::numeric_limits<double>::infinity();
  limits.damping_time = std::numeric_limits<double>::infinity();
  limits.stability_bound = std::numeric_limits<double>::infinity();
  const double r = 0.5 * d_min;
  const double v = std::max(max_impact_speed, 1e-3);

  // one impact of the smallest sphere (material a) on body b at speed v
  auto impact = [&](int a, int b, double r_star, double m_star) {
    const PairCoefficients& c = model.Pair(a, b);
    const double t_c = contact::HertzContactDuration(m_star, c.youngs_star, r_star, v);
    const double peak = contact::HertzPeakOverlap(m_star, c.youngs_star, r_star, v);
    const double omega =
        std::sqrt(contact::HertzNormalStiffness(c.youngs_star, r_star, peak) / m_star);
    // damped oscillator under velocity Verlet: dt < 2/omega (sqrt(1 + z^2) - z), z = c0 / 2
    const double zeta = 0.5 * c.damping_prefactor;
    const double bound = 2.0 / omega * (std::sqrt(1.0 + zeta * zeta) - zeta);
    limits.collision_time = std::min(limits.collision_time, t_c);
    limits.impact_overlap = std::max(limits.impact_overlap, peak);
    // the dashpot's relaxation time m* / eta = 1 / (c0 omega) at the peak
    if (c.damping_prefactor > 0.0) {
      limits.damping_time = std::min(limits.damping_time, 1.0 / (c.damping_prefactor * omega));
    }
    limits.stability_bound = std::min(limits.stability_bound, bound);
  };
  for (int a : particle_materials) {
    const MaterialProperties& m = model.materials[static_cast<size_t>(a)];
    limits.rayleigh_time =
        std::min(limits.rayleigh_time,
                 contact::RayleighTime(r, m.density, m.youngs_modulus, m.poisson_ratio));
    const double mass = m.density * std::numbers::pi / 6.0 * d_min * d_min * d_min;
    for (int b : particle_materials) {
      const double mass_b = model.materials[static_cast<size_t>(b)].density * std::numbers::pi /
                            6.0 * d_min * d_min * d_min;
      impact(a, b, 0.5 * r, mass * mass_b / (mass + mass_b));
    }
    for (int b : wall_materials) impact(a, b, r, mass);
  }
  limits.stability_bound = std::min(limits.stability_bound, limits.rayleigh_time);
  limits.automatic = std::min(rayleigh_fraction * limits.rayleigh_time,
                              limits.collision_time / kStepsPerCollision);
  limits.automatic =
      std::min(limits.automatic, restitution_tolerance / kDashpotLagError * limits.damping_time);
  limits.automatic = std::min(limits.automatic, 0.5 * limits.stability_bound);
  return limits;
}

}  // namespace segfill
