// Impacts integrated exactly: the normal law of a contact that began as an
// impact is sub-cycled over each step as a binary collision, so that its
// rebound no longer depends on how the step resolves the dashpot. SI units.
//
// The explicit law sees the half-step velocity, so a strongly damped impact
// (the paper's e = 0.0799: t_c / tau_d = 14) rebounds wrong by 0.32 dt/tau_d
// and needs small steps (engine/time_step.h). Sub-cycled, each step's normal
// force is the mean force of the pair's own normal motion,
//   m* dv/dt = -max(0, K d^1.5 + C d^0.25 v) + a_ext,  dd/dt = v (closing),
// integrated by RK4 in `substeps` sub-steps over the step's half-step span
// [t - dt/2, t + dt/2]: F = m* (v_start - v_end) / dt + m* a_ext. The force
// the step applies is then the exact impulse of an isolated pair, and the
// half-step velocities follow the exact collision. Two things make the
// rebound exact rather than nearly so (bench/accuracy/dashpot_schemes.py,
// scheme P):
// - the positions advance by the half-step velocity, which is not the mean
//   velocity of a strongly damped step; the contact keeps the difference
//   between its own overlap at t + dt/2 and the positions' estimate of it
//   (the offset) and starts the next sub-cycle from there;
// - a contact first seen touching at t began at t - d/v: its first sub-cycle
//   runs from that instant (overlap 0) to t + dt/2, so the impulse of the
//   part of the impact before t - dt/2 is not lost.
// The state of the cycle lives in the contact list beside the springs, an
// ImpactCycle per contact: zeros for a contact not yet evaluated.
// A sub-cycled contact returns to the explicit law once the impact is
// surely over (two undamped Hertz durations at its impact speed), so a pair
// the bed then holds together is loaded by the law the bed's contacts share.
// Impacts slower than the one gravity could stop within ten contact
// durations (v < 10 |g| t_c(v)) are left to the explicit law: a pair in a
// bed at rest closes and opens at such speeds under the loads of its
// neighbours, which a binary collision does not see.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace segfill {

// A contact's impact cycle as the contact list keeps it, in 16 bytes (every
// pair and wall candidate has one, and the engine's memory per particle is
// a bar): the offset (m); the steps left while sub-cycled (> 0), -1 once on
// the explicit law, 0 for a contact the force stage has not seen; the
// sub-steps per step. The counts are small integers, exact as doubles.
struct ImpactCycle {
  double offset = 0.0;
  int32_t steps_left = 0;
  int32_t substeps = 0;
  bool operator==(const ImpactCycle&) const = default;
};

// The state of every contact on the explicit law (SubCycledForce leaves no
// other).
inline constexpr ImpactCycle kExplicitCycle{0.0, -1, 0};

}  // namespace segfill

namespace segfill::impact {

// Sub-steps per undamped Hertz duration: 80 holds the rebound of e =
// 0.05-0.99 within 1 % at dt = t_c / 10 over contact phases (8 sub-steps
// per step there; 4 leave 2.2 % at e = 0.05).
inline constexpr double kSubstepsPerCollision = 80.0;
inline constexpr int kMinSubsteps = 4, kMaxSubsteps = 64;
// Undamped durations after which a sub-cycled contact returns to the
// explicit law.
inline constexpr double kCycleDurations = 2.0;
// An impact is sub-cycled when gravity would take more than this many
// contact durations to stop it: v > kGravityDurations |g| t_c(v).
inline constexpr double kGravityDurations = 10.0;

// The cycle's state while a step computes it, state[0..2]: ImpactCycle's
// offset, steps left and sub-steps.

// The normal law of one contact: F = max(0, K d^1.5 + C d^0.25 v), N, with
// K = (4/3) E* sqrt(R*), C = c0 sqrt(2 E* sqrt(R*) m*) (engine/contact_laws.h).
struct NormalLaw {
  double k;       // N / m^1.5
  double c;       // N s / m^1.25
  double m_star;  // kg
  double a_ext;   // m/s^2 of closing the pair's own law does not give (gravity on a wall contact)

  double Force(double d, double v) const {
    if (d <= 0.0) return 0.0;
    const double root = std::sqrt(d);
    return std::max(0.0, k * d * root + c * std::sqrt(root) * v);
  }
  double Acceleration(double d, double v) const { return a_ext - Force(d, v) / m_star; }
};

// The pair's normal motion from overlap d and closing speed v over span (s)
// in n RK4 sub-steps; d and v become the end state.
inline void Cycle(const NormalLaw& law, double span, int n, double* d, double* v) {
  const double h = span / n;
  double x = *d, u = *v;
  for (int i = 0; i < n; ++i) {
    const double k1x = u, k1v = law.Acceleration(x, u);
    const double k2x = u + 0.5 * h * k1v, k2v = law.Acceleration(x + 0.5 * h * k1x, k2x);
    const double k3x = u + 0.5 * h * k2v, k3v = law.Acceleration(x + 0.5 * h * k2x, k3x);
    const double k4x = u + h * k3v, k4v = law.Acceleration(x + h * k3x, k4x);
    x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
    u += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
  }
  *d = x, *v = u;
}

// Whether an impact at closing speed v (m/s) is sub-cycled: v > 10 |g| t_c(v)
// with t_c = 2.8683 (m*^2 / (R* E*^2 v))^(1/5), i.e.
// v^6 R* E*^2 > (28.683 |g|)^5 m*^2 (no power function: the same bits on
// every kernel variant).
inline bool IsSubCycled(double v, double g, double e_star, double r_star, double m_star) {
  const double v2 = v * v, a = kGravityDurations * 2.8683 * g;
  const double a2 = a * a;
  return v > 0.0 && v2 * v2 * v2 * r_star * e_star * e_star > a2 * a2 * a * m_star * m_star;
}

// The mean normal force (N) over this step of a contact at overlap d (m, of
// the positions at t) and closing half-step velocity v (m/s), and its next
// state (above). dt: the step (s); g: |gravity| (m/s^2); E* (Pa), R* (m):
// the pair's. Returns a negative value when the contact is on the explicit
// law.
inline double SubCycledForce(const NormalLaw& law, double dt, double d, double v, double g,
                             double e_star, double r_star, double* state) {
  double& steps_left = state[1];
  double& substeps = state[2];
  double start, span;
  if (steps_left < 0.0) return -1.0;
  if (steps_left == 0.0) {
    if (!IsSubCycled(v, g, e_star, r_star, law.m_star)) {
      steps_left = -1.0;
      return -1.0;
    }
    // t_c = 2.8683 (m*^2 / (R* E*^2 v))^(1/5), once per impact
    const double t_c =
        2.8683 * std::pow(law.m_star * law.m_star / (r_star * e_star * e_star * v), 0.2);
    substeps = std::clamp(std::ceil(kSubstepsPerCollision * dt / t_c),
                          static_cast<double>(kMinSubsteps), static_cast<double>(kMaxSubsteps));
    steps_left = std::ceil(kCycleDurations * t_c / dt) + 1.0;
    // touched at t - d/v (at most a step and a half before the span's end)
    span = std::min(1.5 * dt, 0.5 * dt + d / v);
    start = d - v * (span - 0.5 * dt);
  } else {
    span = dt;
    start = d - 0.5 * v * dt + state[0];
  }
  double end_d = start, end_v = v;
  Cycle(law, span, static_cast<int>(substeps), &end_d, &end_v);
  // the positions' estimate of the overlap at t + dt/2 is d + v_end dt/2
  state[0] = end_d - (d + 0.5 * dt * end_v);
  steps_left -= 1.0;
  // the impact is over: the explicit law from now on, in the one state
  // kExplicitCycle (a rebuild then carries it as a key alone)
  if (steps_left == 0.0) state[0] = 0.0, steps_left = -1.0, substeps = 0.0;
  return std::max(0.0, law.m_star * (v - end_v + law.a_ext * span) / dt);
}

}  // namespace segfill::impact
