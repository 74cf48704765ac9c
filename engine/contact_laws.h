// Contact sub-models as small pure formulas (Hertz-Mindlin with damping), SI
// units throughout. The force stage (force_stage.cc) composes them; tests check
// each against its closed form.
#pragma once

#include <cmath>
#include <numbers>

namespace segfill::contact {

// Effective Young's modulus E* of two bodies, Pa: 1/E* = (1-v1^2)/E1 + (1-v2^2)/E2.
inline double EffectiveYoungsModulus(double e1, double nu1, double e2, double nu2) {
  return 1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2);
}

// Effective shear modulus G* of Mindlin's tangential stiffness, Pa:
// 1/G* = 2(2-v1)(1+v1)/E1 + 2(2-v2)(1+v2)/E2.
inline double EffectiveShearModulus(double e1, double nu1, double e2, double nu2) {
  return 1.0 / (2.0 * (2.0 - nu1) * (1.0 + nu1) / e1 + 2.0 * (2.0 - nu2) * (1.0 + nu2) / e2);
}

// Effective radius R* = R1 R2 / (R1 + R2), m; a wall is R2 = infinity.
inline double EffectiveRadius(double r1, double r2) { return r1 * r2 / (r1 + r2); }

// Hertz elastic normal force (4/3) E* sqrt(R*) delta^(3/2), N.
inline double HertzForce(double e_star, double r_star, double overlap) {
  return 4.0 / 3.0 * e_star * std::sqrt(r_star * overlap) * overlap;
}

// Tangent normal stiffness S_n = dF/d(delta) = 2 E* sqrt(R* delta), N/m.
inline double HertzNormalStiffness(double e_star, double r_star, double overlap) {
  return 2.0 * e_star * std::sqrt(r_star * overlap);
}

// Mindlin tangential stiffness S_t = 8 G* sqrt(R* delta), N/m.
inline double MindlinTangentialStiffness(double g_star, double r_star, double overlap) {
  return 8.0 * g_star * std::sqrt(r_star * overlap);
}

// Elastic energy stored in a Hertz contact, (8/15) E* sqrt(R*) delta^(5/2), J.
inline double HertzEnergy(double e_star, double r_star, double overlap) {
  return 8.0 / 15.0 * e_star * std::sqrt(r_star * overlap) * overlap * overlap;
}

// Peak overlap of an undamped Hertz impact at normal speed v, m:
// delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5).
inline double HertzPeakOverlap(double m_star, double e_star, double r_star, double v) {
  return std::pow(15.0 * m_star * v * v / (16.0 * e_star * std::sqrt(r_star)), 0.4);
}

// Duration of an undamped Hertz impact at normal speed v, s:
// t_c = 2.9432 delta_max / v = 2.8683 (m*^2 / (R* E*^2 v))^(1/5) (Johnson 1985).
inline double HertzContactDuration(double m_star, double e_star, double r_star, double v) {
  return 2.8683 * std::pow(m_star * m_star / (r_star * e_star * e_star * v), 0.2);
}

// Rayleigh time of a sphere of radius r, s: pi r sqrt(rho/G) / (0.1631 v + 0.8766).
inline double RayleighTime(double radius, double density, double youngs_modulus, double nu) {
  const double shear_modulus = youngs_modulus / (2.0 * (1.0 + nu));
  return std::numbers::pi * radius * std::sqrt(density / shear_modulus) / (0.1631 * nu + 0.8766);
}

// Viscous coefficient of a dashpot c0 sqrt(S m*), kg/s (c0 from restitution.h).
inline double DashpotCoefficient(double prefactor, double stiffness, double m_star) {
  return prefactor * std::sqrt(stiffness * m_star);
}

}  // namespace segfill::contact
