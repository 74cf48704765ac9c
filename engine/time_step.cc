#include "time_step.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <utility>

#include "contact_laws.h"
#include "impact_cycle.h"

namespace segfill {

TimeStepLimits ComputeTimeStepLimits(const Model& model, const std::vector<int>& particle_materials,
                                     const std::vector<int>& wall_materials, double d_min,
                                     double max_impact_speed, double rayleigh_fraction,
                                     double restitution_tolerance, bool sub_cycled) {
  TimeStepLimits limits;
  limits.sub_cycled = sub_cycled;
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
    // v = 10 |g| t_c(v): v^6 = (28.683 |g|)^5 m*^2 / (R* E*^2) (engine/impact_cycle.h)
    const double stop = impact::kGravityDurations * 2.8683 * model.gravity.norm();
    const double slowest =
        std::pow(std::pow(stop, 5.0) * m_star * m_star / (r_star * c.youngs_star * c.youngs_star),
                 1.0 / 6.0);
    limits.slowest_sub_cycled_impact = std::max(limits.slowest_sub_cycled_impact, slowest);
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
  if (!sub_cycled) {
    limits.automatic =
        std::min(limits.automatic, restitution_tolerance / kDashpotLagError * limits.damping_time);
  }
  limits.automatic = std::min(limits.automatic, 0.5 * limits.stability_bound);
  return limits;
}

}  // namespace segfill

namespace segfill {

namespace {

// a limit of infinity (no dashpot, no particle) is reported as 0: none
double Finite(double seconds) { return std::isfinite(seconds) ? seconds : 0.0; }

std::string Seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g s", s);
  return text;
}

}  // namespace

v1::TimeStepReport DescribeTimeStep(const TimeStepLimits& limits, double dt, bool explicit_step,
                                    double rayleigh_fraction, double restitution_tolerance,
                                    double impact_speed, const std::string& impact_source) {
  v1::TimeStepReport r;
  r.set_time_step(dt);
  r.set_impact_speed(impact_speed);
  r.set_impact_source(impact_source);
  r.set_rayleigh_time(Finite(limits.rayleigh_time));
  r.set_rayleigh_fraction(rayleigh_fraction);
  r.set_rayleigh_limit(Finite(rayleigh_fraction * limits.rayleigh_time));
  r.set_collision_time(Finite(limits.collision_time));
  r.set_collision_limit(Finite(limits.collision_time / kStepsPerCollision));
  r.set_damping_time(Finite(limits.damping_time));
  r.set_restitution_tolerance(restitution_tolerance);
  r.set_dashpot_limit(Finite(restitution_tolerance / kDashpotLagError * limits.damping_time));
  r.set_stability_bound(Finite(limits.stability_bound));
  r.set_stability_limit(Finite(0.5 * limits.stability_bound));
  r.set_steps_per_collision(dt > 0.0 ? Finite(limits.collision_time / dt) : 0.0);
  r.set_expected_restitution_error(
      std::isfinite(limits.damping_time) ? kDashpotLagError * dt / limits.damping_time : 0.0);
  r.set_impacts_sub_cycled(limits.sub_cycled);
  r.set_slowest_sub_cycled_impact(limits.sub_cycled ? limits.slowest_sub_cycled_impact : 0.0);
  if (explicit_step) {
    r.set_binding("scene");
  } else {
    // the automatic step is the smallest limit; name the first that equals it
    const std::pair<const char*, double> named[] = {{"rayleigh", r.rayleigh_limit()},
                                                    {"collision", r.collision_limit()},
                                                    {"dashpot", r.dashpot_limit()},
                                                    {"stability", r.stability_limit()}};
    for (const auto& [name, value] : named) {
      if (limits.sub_cycled && std::string(name) == "dashpot") continue;
      if (value > 0.0 && value == dt) {
        r.set_binding(name);
        break;
      }
    }
  }
  return r;
}

std::vector<std::string> TimeStepWarnings(const v1::TimeStepReport& r) {
  std::vector<std::string> warnings;
  if (r.binding() != "scene") return warnings;
  char text[400];
  if (!r.impacts_sub_cycled() && r.dashpot_limit() > 0.0 && r.time_step() > r.dashpot_limit()) {
    std::snprintf(text, sizeof text,
                  "numerics.time_step %.3g s is above the dashpot limit %.3g s (restitution "
                  "within %.3g): the fastest impact of the smallest pair may rebound up to "
                  "%.1f %% below its input restitution",
                  r.time_step(), r.dashpot_limit(), r.restitution_tolerance(),
                  100.0 * r.expected_restitution_error());
    warnings.emplace_back(text);
  }
  if (r.collision_limit() > 0.0 && r.time_step() > r.collision_limit()) {
    std::snprintf(text, sizeof text,
                  "numerics.time_step %.3g s is above the collision cap %.3g s: the fastest "
                  "impact of the smallest pair (%.3g m/s) lasts %.1f steps, fewer than %.0f",
                  r.time_step(), r.collision_limit(), r.impact_speed(), r.steps_per_collision(),
                  kStepsPerCollision);
    warnings.emplace_back(text);
  }
  return warnings;
}

std::string FormatTimeStepReport(const v1::TimeStepReport& r) {
  std::string out =
      "time step " + Seconds(r.time_step()) + " (" +
      (r.binding() == "scene" ? std::string("numerics.time_step") : r.binding() + " limit binds") +
      "), for impacts at ";
  char speed[64];
  std::snprintf(speed, sizeof speed, "%.3g m/s (%s)\n", r.impact_speed(),
                r.impact_source().c_str());
  out += speed;
  char fraction[32];
  std::snprintf(fraction, sizeof fraction, "%.3g", r.rayleigh_fraction());
  out += "  Rayleigh   " + Seconds(r.rayleigh_limit()) + " = " + fraction +
         " t_R, t_R = " + Seconds(r.rayleigh_time()) + "\n";
  out += "  collision  " + Seconds(r.collision_limit()) +
         " = t_c / 10, t_c = " + Seconds(r.collision_time()) + "\n";
  if (r.dashpot_limit() > 0.0 && r.impacts_sub_cycled()) {
    char slowest[48];
    std::snprintf(slowest, sizeof slowest, "%.3g m/s", r.slowest_sub_cycled_impact());
    out += "  dashpot    none: impacts faster than " + std::string(slowest) +
           " are sub-cycled (tau_d = " + Seconds(r.damping_time()) + ")\n";
  } else if (r.dashpot_limit() > 0.0) {
    char tolerance[32];
    std::snprintf(tolerance, sizeof tolerance, "%.3g", r.restitution_tolerance());
    out += "  dashpot    " + Seconds(r.dashpot_limit()) + " = " + tolerance +
           " / 0.32 tau_d, tau_d = " + Seconds(r.damping_time()) + "\n";
  } else {
    out += "  dashpot    none (no normal damping)\n";
  }
  out += "  stability  " + Seconds(r.stability_limit()) +
         " = bound / 2, bound = " + Seconds(r.stability_bound()) + "\n";
  return out;
}

}  // namespace segfill
