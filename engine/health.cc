#include "health.h"

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <string>

#include "neighbor_search.h"

namespace segfill {

namespace detail {

HealthError PositionError(const State& s, int64_t i, int64_t step) {
  return HealthError{"diverged", "particle position or spin is not finite", step,
                     s.id[static_cast<size_t>(i)],
                     s.x[static_cast<size_t>(i)].allFinite() ? "angular_velocity" : "position"};
}

HealthError VelocityError(const State& s, int64_t i) {
  const auto k = static_cast<size_t>(i);
  return HealthError{"diverged", "particle velocity is not finite", s.step, s.id[k],
                     s.v[k].allFinite() ? "angular_velocity" : "velocity"};
}

std::optional<HealthError> OverlapError(const Model& model, const State& s) {
  for (size_t i = 0; i < s.size(); ++i) {
    for (int32_t kk = s.contacts.row[i]; kk < s.contacts.row[i + 1]; ++kk) {
      const auto j = static_cast<size_t>(s.contacts.partner[static_cast<size_t>(kk)]);
      const double overlap = s.radius[i] + s.radius[j] - (s.x[j] - s.x[i]).norm();
      if (overlap > 2.0 * kOverlapAbortRatio * std::min(s.radius[i], s.radius[j])) {
        return HealthError{"overlap",
                           "overlap of particles " + std::to_string(s.id[i]) + " and " +
                               std::to_string(s.id[j]) + " is " + std::to_string(overlap) +
                               " m, beyond the smaller radius: the time step is too " +
                               "large or the stiffness too low for the impact speeds",
                           s.step, s.id[i], "overlap"};
      }
    }
    for (int32_t kk = s.contacts.wall_row[i]; kk < s.contacts.wall_row[i + 1]; ++kk) {
      const WallPlane& wall =
          model.walls[static_cast<size_t>(s.contacts.wall[static_cast<size_t>(kk)])];
      const double overlap = s.radius[i] - WallDistance(wall, s.x[i]);
      if (overlap > 2.0 * kOverlapAbortRatio * s.radius[i]) {
        return HealthError{"overlap",
                           "particle " + std::to_string(s.id[i]) + " overlaps wall " + wall.label +
                               " by " + std::to_string(overlap) + " m, beyond its radius (" +
                               std::to_string(s.radius[i]) +
                               " m), at t = " + std::to_string(s.time) + " s moving at " +
                               std::to_string(s.v[i].norm()) + " m/s",
                           s.step, s.id[i], "overlap"};
      }
    }
  }
  return std::nullopt;
}

}  // namespace detail

std::string OverlapWarning(double max_overlap_ratio) {
  if (!(max_overlap_ratio > kHertzRangeRatio)) return "";
  char text[320];
  std::snprintf(text, sizeof text,
                "warning: an overlap reached %.1f %% of the smaller diameter, past the %.0f %% "
                "beyond which the Hertz law is far outside its range: the stiffness is too low "
                "for this scene's impacts (numerics.stiffness_scale, docs/accuracy-cost.md)",
                100.0 * max_overlap_ratio, 100.0 * kHertzRangeRatio);
  return text;
}

}  // namespace segfill
