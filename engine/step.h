// One time step of the DEM: velocity Verlet with the stages
//   kick_drift  -> v += dt/2 a, w += dt/2 alpha, x += dt v
//   feed        -> release chute particles whose centre passed the exit
//   neighbours  -> rebuild the contact list when a particle moved skin/2
//   forces      -> pair and wall contacts (Hertz-Mindlin, rolling), gravity
//   kick        -> v += dt/2 a, w += dt/2 alpha
//   health      -> NaN/Inf and excessive overlap stop the run as data
// The force stage is specialised at compile time on the scene's Effects.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "model.h"
#include "state.h"

namespace segfill {

// A numerical failure: which step, which particle, which quantity.
struct HealthError {
  std::string code;  // "diverged" or "overlap"
  std::string message;
  int64_t step = 0;
  int64_t particle = -1;  // particle id
  std::string quantity;
};

// What the dissipative parts of one contact did in the force stage, for the
// energy accounts: their work is taken after the closing kick, with the
// full-step velocities (the kinetic energy change between half steps is
// exactly dt F(t).v(t)), less what the contact's springs stored.
struct ContactWork {
  Vec3 tangential = Vec3::Zero();  // tangential force on the first body, N
  Vec3 rolling = Vec3::Zero();     // rolling moment on the first body, N m
  double normal_damping = 0.0;     // f_n - f_elastic, N (> 0 pushes apart)
  double tangential_stored = 0.0;  // J, change of the Mindlin spring energy this step
  double rolling_stored = 0.0;     // J, change of the EPSD spring energy this step
  bool sliding = false;            // the tangential force sat on the Coulomb limit
  bool active = false;             // in contact this step
};

// Per-pair results of the force stage; transient, not part of State.
struct Workspace {
  std::vector<Vec3> pair_force;              // N, on the first particle of the pair
  std::vector<Vec3> pair_tangent;            // n x F_t, N (torque per unit arm)
  std::vector<Vec3> pair_rolling;            // rolling moment on the first particle, N m
  std::vector<double> pair_dissipation;      // J this step
  std::vector<double> particle_dissipation;  // J this step, wall contacts + gathered
  std::vector<double> dissipation_by_kind;   // unused scratch
  std::vector<ContactWork> pair_work;        // per pair candidate
  std::vector<ContactWork> wall_work;        // per wall candidate
  int threads = 1;
  // testing: run the general (all effects) force stage regardless of Effects
  bool force_general = false;
};

// Puts the explicit particles into a fresh state at t = 0 and computes the
// initial forces. Call once before the first Step.
void InitializeState(const Model& model, State* state, Workspace* ws);

// Advances the state by one time step. Returns an error (and leaves the state
// as it was after the failed step) when the numbers went bad.
std::optional<HealthError> Step(const Model& model, State* state, Workspace* ws);

// Energy of the current state, J.
struct EnergySnapshot {
  double kinetic = 0.0;    // translational + rotational
  double potential = 0.0;  // -m g.x, relative to the origin
  double elastic = 0.0;    // Hertz + tangential springs
};
EnergySnapshot MeasureEnergy(const Model& model, const State& state);

// Mean kinetic energy per particle, J (0 without particles).
double MeanKineticEnergy(const State& state);

// Sums values in fixed blocks so that the result does not depend on the
// number of threads.
double DeterministicSum(const std::vector<double>& values);

}  // namespace segfill
