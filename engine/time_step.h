// The time step: a fraction of the Rayleigh time of the smallest particle,
// capped so that the fastest expected impact of the smallest pair lasts at
// least kStepsPerCollision steps; and the stability bound an explicit step
// must stay under.
#pragma once

#include "model.h"

namespace segfill {

inline constexpr double kStepsPerCollision = 10.0;

struct TimeStepLimits {
  double rayleigh_time = 0.0;    // s, smallest particle, stiffest material
  double collision_time = 0.0;   // s, Hertz duration, smallest pair at max impact speed
  double stability_bound = 0.0;  // s, largest stable step of that impact
  double automatic = 0.0;        // s, min(fraction * t_R, t_c / kStepsPerCollision)
};

// For the particle materials in use (indices), the smallest diameter d_min
// (m), the largest impact speed (m/s) and the Rayleigh fraction. Walls count
// as infinitely large bodies of their material.
TimeStepLimits ComputeTimeStepLimits(const Model& model, const std::vector<int>& particle_materials,
                                     const std::vector<int>& wall_materials, double d_min,
                                     double max_impact_speed, double rayleigh_fraction);

}  // namespace segfill
