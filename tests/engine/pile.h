// A thrown pile of spheres, and the comparisons of two of its runs, for the
// tests of the step's stages (tests/engine/step_test.cc and the stage tests
// beside it).
#pragma once

#include "model.h"
#include "state.h"

namespace segfill::testing {

// n spheres of 3-9 mm packed at random in a 5 cm box with walls, under
// gravity, thrown (velocity components up to 0.15 m/s) and spinning: within
// the first hundred steps they collide with each other and with the walls.
v1::Scene Pile(int n, double friction, double alpha, v1::RollingModel rolling);

// The positions, velocities and spins of a and b are bitwise equal.
void ExpectSameState(const State& a, const State& b);

// Pairs of particles in contact now.
int TouchingPairs(const State& s);

// Two runs of one pile that touched end bitwise equal, their dissipation
// accounts too.
void ExpectSameEnd(const State& one, const State& two);

}  // namespace segfill::testing

namespace segfill {
using testing::ExpectSameEnd;
using testing::ExpectSameState;
using testing::Pile;
using testing::TouchingPairs;
}  // namespace segfill
