// The time step: a fraction of the Rayleigh time of the smallest particle,
// capped so that the fastest expected impact of the smallest pair lasts at
// least kStepsPerCollision steps and its dashpot is resolved to
// kRestitutionTolerance; and the stability bound an explicit step must stay
// under.
#pragma once

#include <string>
#include <vector>

#include "model.h"
#include "segfill/v1/result.pb.h"

namespace segfill {

inline constexpr double kStepsPerCollision = 10.0;

// The normal dashpot sees the half-step velocity v(t + dt) - (dt/2) a, so its
// force is off by (dt/2) eta |a| / (m* |v|) relative, which is dt / (2 tau_d)
// in a damping-dominated contact (a = -v / tau_d, tau_d = m* / eta). Over one
// impact this loses restitution at first order: measured (velocity Verlet as
// in engine/kick_drift.h, clamped Hertz dashpot, worst of 64 contact phases,
// e = 0.005 ... 0.7) |e_dt / e - 1| <= kDashpotLagError * dt / tau_d, with
// tau_d at the peak overlap of the impact (tests/validation).
inline constexpr double kDashpotLagError = 0.32;
// By default the automatic step reproduces the input restitution of the
// fastest impact of the smallest pair to this relative accuracy (the
// validation tolerance); numerics.restitution_tolerance and the accuracy
// presets trade it for steps.
inline constexpr double kRestitutionTolerance = 0.03;

struct TimeStepLimits {
  double rayleigh_time = 0.0;    // s, smallest particle, stiffest material
  double collision_time = 0.0;   // s, Hertz duration, smallest pair at max impact speed
  double damping_time = 0.0;     // s, m* / eta at the peak overlap of that impact (inf: e = 1)
  double stability_bound = 0.0;  // s, largest stable step of that impact
  // m, undamped Hertz peak overlap of that impact, the larger of the pair and
  // the wall impact: what the design speed asks of the stiffness (a damped
  // impact stays below it; a bed's weight, or several impacts at once, add)
  double impact_overlap = 0.0;
  // impacts sub-cycled (engine/impact_cycle.h): the dashpot limit does not
  // bind; m/s, the slowest impact of a smallest pair that is sub-cycled
  bool sub_cycled = false;
  double slowest_sub_cycled_impact = 0.0;
  // s, min(fraction * t_R, t_c / kStepsPerCollision, bound / 2, and unless
  // impacts are sub-cycled restitution_tolerance / kDashpotLagError * tau_d)
  double automatic = 0.0;
};

// For the particle materials in use (indices), the smallest diameter d_min
// (m), the largest impact speed (m/s), the Rayleigh fraction and the relative
// restitution error allowed, and whether impacts are sub-cycled. Walls count
// as infinitely large bodies of their material.
TimeStepLimits ComputeTimeStepLimits(const Model& model, const std::vector<int>& particle_materials,
                                     const std::vector<int>& wall_materials, double d_min,
                                     double max_impact_speed, double rayleigh_fraction,
                                     double restitution_tolerance = kRestitutionTolerance,
                                     bool sub_cycled = false);

// The report of the limits (RunSummary.time_step_report) for the step dt the
// run takes, at the design impact (speed, m/s, and where it comes from).
v1::TimeStepReport DescribeTimeStep(const TimeStepLimits& limits, double dt, bool explicit_step,
                                    double rayleigh_fraction, double restitution_tolerance,
                                    double impact_speed, const std::string& impact_source);

// One sentence per limit an explicit step passes at a cost in accuracy: the
// dashpot limit (with the restitution error it can cost) and the collision
// cap (with the steps per collision left). Empty for an automatic step.
std::vector<std::string> TimeStepWarnings(const v1::TimeStepReport& report);

// The lines a run prints before its first step: every limit, which binds.
std::string FormatTimeStepReport(const v1::TimeStepReport& report);

}  // namespace segfill
