// The normal dashpot prefactor c0 (eta = c0 sqrt(S_n m*)) that gives a wanted
// coefficient of restitution when the normal force is never allowed to pull.
// With the clamp F_n >= 0 the classic beta(e) relation overestimates e three
// times at e = 0.08; the impact is self-similar in speed, so c0(e) follows
// from one dimensionless integration (see docs/model.md).
#pragma once

namespace segfill::contact {

// Restitution of a Hertz impact with dashpot prefactor c0 and the force
// clamped at zero, from a fine RK4 integration of the dimensionless impact.
double RestitutionForPrefactor(double prefactor);

// Peak overlap of that impact over the undamped Hertz peak at the same speed
// (the dashpot resists the approach, so < 1; self-similar in speed as well).
double PeakOverlapRatioForPrefactor(double prefactor);

// Inverse of RestitutionForPrefactor for e in (0, 1]; 0 for e = 1.
double PrefactorForRestitution(double restitution);

}  // namespace segfill::contact
