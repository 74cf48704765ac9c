// The least-squares line and its standard errors against hand-computed sums.
#include "analysis/line_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace segfill::analysis {
namespace {

TEST(LineFit, PointsOnALineGiveItWithoutError) {
  const std::vector<double> xs = {0.0, 1.0, 2.0, 5.0};
  std::vector<double> ys;
  for (double x : xs) ys.push_back(2.0 - 0.5 * x);
  const LineFit f = FitLine(xs, ys);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.slope, -0.5, 1e-12);
  EXPECT_NEAR(f.intercept, 2.0, 1e-12);
  EXPECT_NEAR(f.slope_se, 0.0, 1e-12);
  EXPECT_NEAR(f.residual_sd, 0.0, 1e-12);
}

// x = 0..3, y = 0, 1, 1, 3: x_mean 1.5, Sxx 5, Sxy 4.5, so slope 0.9 and
// intercept -0.1; residuals 0.1, 0.2, -0.7, 0.4 sum to 0.70 squared, s^2 = 0.35
TEST(LineFit, StandardErrorsOfAHandComputedFit) {
  const std::vector<double> xs = {0, 1, 2, 3};
  const std::vector<double> ys = {0, 1, 1, 3};
  const LineFit f = FitLine(xs, ys);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.slope, 0.9, 1e-12);
  EXPECT_NEAR(f.intercept, -0.1, 1e-12);
  EXPECT_NEAR(f.residual_sd, std::sqrt(0.35), 1e-12);
  EXPECT_NEAR(f.slope_se, std::sqrt(0.35 / 5), 1e-12);
  EXPECT_NEAR(f.intercept_se, std::sqrt(0.35 * (0.25 + 2.25 / 5)), 1e-12);
  EXPECT_NEAR(f.SeAt(1.5), std::sqrt(0.35 / 4), 1e-12);
  EXPECT_NEAR(f.SeAt(3.5), std::sqrt(0.35 * (0.25 + 4.0 / 5)), 1e-12);
}

TEST(LineFit, OneDistinctXIsNoLine) {
  const std::vector<double> xs = {1, 1, 1};
  const std::vector<double> ys = {0, 1, 2};
  EXPECT_FALSE(FitLine(xs, ys).ok);
  EXPECT_FALSE(FitLine(std::vector<double>{1.0}, std::vector<double>{2.0}).ok);
}

}  // namespace
}  // namespace segfill::analysis
