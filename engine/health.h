// The health checks of a step (Step's "health" stage): a position, spin or
// velocity that is not finite, or an overlap past kOverlapAbortRatio of the
// smaller diameter, stops the run with a HealthError that names the
// particle, the quantity and the step.
#pragma once

#include <cstdint>
#include <optional>

#include "model.h"
#include "state.h"
#include "step.h"

namespace segfill::detail {

// Particle i's position or spin is not finite after the drift of step.
HealthError PositionError(const State& s, int64_t i, int64_t step);

// Particle i's velocity or spin is not finite after the closing kick.
HealthError VelocityError(const State& s, int64_t i);

// The first pair or wall contact (in list order) whose overlap passes
// kOverlapAbortRatio of the smaller diameter, for the report; none when
// no listed contact does.
std::optional<HealthError> OverlapError(const Model& model, const State& s);

}  // namespace segfill::detail
