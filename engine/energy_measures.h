// The energy of particles as the feed and the initial state book it
// (engine/energy_measures.cc also has the public measures of engine/step.h:
// MeasureEnergy, ClosedEnergyAccounts, MeanKineticEnergy, DeterministicSum).
#pragma once

#include <cstddef>

#include "model.h"
#include "state.h"

namespace segfill::detail {

// J, the mechanical energy of particle i: translational and rotational
// kinetic energy, and the potential -m g.x relative to the origin.
double MechanicalEnergy(const Model& model, const State& s, size_t i);

}  // namespace segfill::detail
