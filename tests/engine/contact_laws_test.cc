#include "contact_laws.h"

#include <gtest/gtest.h>

#include <cmath>

namespace segfill::contact {
namespace {

TEST(ContactLaws, EffectiveModuliOfEqualMaterials) {
  // 1/E* = 2 (1 - v^2) / E ; 1/G* = 4 (2 - v)(1 + v) / E
  EXPECT_DOUBLE_EQ(EffectiveYoungsModulus(7e10, 0.25, 7e10, 0.25), 7e10 / (2 * (1 - 0.0625)));
  EXPECT_DOUBLE_EQ(EffectiveShearModulus(7e10, 0.25, 7e10, 0.25), 7e10 / (4 * 1.75 * 1.25));
  EXPECT_DOUBLE_EQ(EffectiveRadius(0.01, 0.01), 0.005);
}

TEST(ContactLaws, StiffnessIsTheDerivativeOfTheForceAndForceOfTheEnergy) {
  const double e = 2.6e9, r = 0.004, d = 1e-5, h = 1e-10;
  const double df = (HertzForce(e, r, d + h) - HertzForce(e, r, d - h)) / (2 * h);
  EXPECT_NEAR(HertzNormalStiffness(e, r, d), df, 1e-6 * df);
  const double du = (HertzEnergy(e, r, d + h) - HertzEnergy(e, r, d - h)) / (2 * h);
  EXPECT_NEAR(HertzForce(e, r, d), du, 1e-6 * du);
  EXPECT_DOUBLE_EQ(HertzForce(e, r, d), 4.0 / 3.0 * e * std::sqrt(r) * std::pow(d, 1.5));
}

TEST(ContactLaws, PeakOverlapStoresTheImpactEnergy) {
  const double m = 1.3e-3, e = 2.6e9, r = 0.0025, v = 2.0;
  const double peak = HertzPeakOverlap(m, e, r, v);
  EXPECT_NEAR(HertzEnergy(e, r, peak), 0.5 * m * v * v, 1e-12);
}

TEST(ContactLaws, ContactDurationIsJohnsonsClosedForm) {
  // t_c = 2.9432 delta_max / v (Johnson 1985, Contact Mechanics, eq. 11.24)
  const double m = 1.3e-3, e = 2.6e9, r = 0.0025, v = 2.0;
  EXPECT_NEAR(HertzContactDuration(m, e, r, v), 2.9432 * HertzPeakOverlap(m, e, r, v) / v,
              1e-4 * HertzContactDuration(m, e, r, v));
}

TEST(ContactLaws, RayleighTimeOfThePapersSmallestParticle) {
  // NOTES-physics: d = 2 mm, rho = 2650, nu = 0.23 -> 3.96e-6 s at E = 4.9e9, 1.25e-4 at 4.9e6
  EXPECT_NEAR(RayleighTime(0.001, 2650, 4.9e9, 0.23), 3.96e-6, 0.01e-6);
  EXPECT_NEAR(RayleighTime(0.001, 2650, 4.9e6, 0.23), 1.25e-4, 0.01e-4);
}

}  // namespace
}  // namespace segfill::contact
