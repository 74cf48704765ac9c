#include "restitution.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace segfill::contact {
namespace {

TEST(Restitution, UndampedImpactIsElastic) { EXPECT_NEAR(RestitutionForPrefactor(0.0), 1.0, 1e-6); }

TEST(Restitution, ClampedDashpotMatchesIndependentIntegration) {
  // NOTES-physics: c0 = 1 -> 0.273, 2 -> 0.120, 3 -> 0.066
  EXPECT_NEAR(RestitutionForPrefactor(1.0), 0.273, 0.002);
  EXPECT_NEAR(RestitutionForPrefactor(2.0), 0.120, 0.002);
  EXPECT_NEAR(RestitutionForPrefactor(3.0), 0.066, 0.002);
}

TEST(Restitution, ClassicBetaFormulaOverestimatesWithTheClamp) {
  // eta = 2 sqrt(5/6) |beta| sqrt(S m*), beta = ln e / sqrt(ln^2 e + pi^2): with a
  // force that never pulls, input e = 0.0799 rebounds at 0.238 (NOTES-physics)
  const double e = 0.0799;
  const double beta =
      std::log(e) / std::sqrt(std::log(e) * std::log(e) + std::numbers::pi * std::numbers::pi);
  EXPECT_NEAR(RestitutionForPrefactor(2.0 * std::sqrt(5.0 / 6.0) * std::abs(beta)), 0.238, 0.003);
}

TEST(Restitution, PrefactorInvertsTheRestitution) {
  for (double e : {0.01, 0.0799, 0.182, 0.3, 0.5, 0.8, 0.95}) {
    EXPECT_NEAR(RestitutionForPrefactor(PrefactorForRestitution(e)), e, 1e-6) << "e = " << e;
  }
  EXPECT_EQ(PrefactorForRestitution(1.0), 0.0);
  EXPECT_NEAR(PrefactorForRestitution(0.08), 2.6, 0.1);
}

}  // namespace
}  // namespace segfill::contact
