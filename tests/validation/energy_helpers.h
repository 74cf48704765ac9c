// The energy balance of a simulation: what came in (initial + injected)
// against what is there (kinetic, potential, elastic) plus what the damping,
// friction and rolling accounts say was dissipated.
#pragma once

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "step.h"
#include "test_scenes.h"

namespace segfill::testing {

// A measured value for RecordProperty (which would round a double to an integer).
inline std::string Num(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

struct Balance {
  double input = 0.0;       // J, initial + injected
  double mechanical = 0.0;  // J, kinetic + potential + elastic now
  double dissipated = 0.0;  // J, damping + friction + rolling
  // (mechanical + dissipated - input) / (input - mechanical): the error of the
  // accounts relative to what was really lost, or to 5 % of the input when
  // less was lost (a nearly elastic impact)
  double error() const {
    const double lost = std::max(input - mechanical, 0.05 * std::abs(input));
    return lost > 0.0 ? (mechanical + dissipated - input) / lost : 0.0;
  }
};

inline Balance MeasureBalance(const Simulation& sim) {
  const EnergySnapshot e = MeasureEnergy(sim.model, sim.state);
  const EnergyAccounts a = ClosedEnergyAccounts(sim.model, sim.state, sim.ws);
  Balance b;
  b.input = a.initial + a.injected;
  b.mechanical = e.kinetic + e.potential + e.elastic;
  b.dissipated = a.dissipated_damping + a.dissipated_friction + a.dissipated_rolling;
  return b;
}

}  // namespace segfill::testing
