// The calibration's search and fit on synthetic curves of angle against the
// parameter, where the answer is known in closed form.
#include "offline/calibration_search.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "offline/calibration_figure.h"

namespace segfill::cli {
namespace {

// alpha over 1e-6..1e-4 on a log scale, a target of 22 deg known to 0.3 deg
CalibrationSearch AlphaSearch() {
  CalibrationSearch s;
  s.low = 1e-6;
  s.high = 1e-4;
  s.log_scale = true;
  s.target_deg = 22.0;
  s.target_sd_deg = 0.3;
  return s;
}

// seeds scatter by -0.5, 0 and +0.5 deg about the curve
constexpr double kSeedOffsets[] = {-0.5, 0.0, 0.5};

CalibrationPoint Measured(double value, const std::function<double(double)>& angle) {
  CalibrationPoint p{value, {}};
  for (double offset : kSeedOffsets) p.angles_deg.push_back(angle(value) + offset);
  return p;
}

// the grid, then secant steps while NextValue offers one, as `segfill calibrate` runs them
std::vector<CalibrationPoint> Search(const CalibrationSearch& s,
                                     const std::function<double(double)>& angle) {
  std::vector<CalibrationPoint> points;
  for (double v : GridValues(s)) points.push_back(Measured(v, angle));
  for (int k = 0; k < s.refinements; ++k) {
    const auto next = NextValue(points, s);
    if (!next) break;
    points.push_back(Measured(*next, angle));
    std::sort(points.begin(), points.end(),
              [](const auto& a, const auto& b) { return a.value < b.value; });
  }
  return points;
}

// 25 deg at alpha = 1e-6, falling 2 deg per decade: 22 deg at 10^-4.5
double FallingLine(double alpha) { return 25.0 - 2.0 * (std::log10(alpha) + 6.0); }

TEST(CalibrationSearch, TheGridIsEvenInTheCoordinateAndRounded) {
  const auto log_grid = GridValues(AlphaSearch());
  EXPECT_EQ(log_grid, (std::vector<double>{1e-6, 3.16e-6, 1e-5, 3.16e-5, 1e-4}));
  CalibrationSearch friction;
  friction.low = 0.1;
  friction.high = 0.7;
  friction.grid_points = 4;
  EXPECT_EQ(GridValues(friction), (std::vector<double>{0.1, 0.3, 0.5, 0.7}));
  EXPECT_DOUBLE_EQ(RoundValue(3.16227766e-5), 3.16e-5);
}

TEST(CalibrationSearch, PointStatisticsOverSeeds) {
  const CalibrationPoint p{1e-5, {20.0, 21.0, 22.0}};
  EXPECT_DOUBLE_EQ(p.Mean(), 21.0);
  EXPECT_DOUBLE_EQ(p.Sd(), 1.0);
  EXPECT_DOUBLE_EQ(p.Se(), 1.0 / std::sqrt(3.0));
  EXPECT_DOUBLE_EQ(CalibrationPoint({1e-5, {20.0}}).Sd(), 0.0);
}

TEST(CalibrationSearch, TheBracketStraddlesTheTarget) {
  const std::vector<CalibrationPoint> points = {
      {1e-6, {25.0}}, {1e-5, {}}, {1e-4, {23.0}}, {1e-3, {21.0}}};
  const auto bracket = FindBracket(points, 22.0);
  ASSERT_TRUE(bracket);
  EXPECT_EQ(bracket->low, 2u);
  EXPECT_EQ(bracket->high, 3u);
  EXPECT_EQ(FindBracket(points, 24.0)->low, 0u);  // the point without angles is skipped
  EXPECT_EQ(FindBracket(points, 24.0)->high, 2u);
  EXPECT_FALSE(FindBracket(points, 26.0));
}

TEST(CalibrationSearch, ASecantStepStaysInTheBracketsMiddleHalf) {
  const CalibrationSearch s = AlphaSearch();
  // 25 and 21 deg at 1e-6 and 1e-4: the secant crosses 22 deg at 10^-4.5
  std::vector<CalibrationPoint> points = {Measured(1e-6, [](double) { return 25.0; }),
                                          Measured(1e-4, [](double) { return 21.0; })};
  EXPECT_DOUBLE_EQ(*NextValue(points, s), 3.16e-5);
  // 22.1 and 18 deg put the crossing near 1e-6: held a quarter into the bracket
  points[0] = Measured(1e-6, [](double) { return 22.1; });
  points[1] = Measured(1e-4, [](double) { return 18.0; });
  ASSERT_TRUE(NextValue(points, s));
  EXPECT_DOUBLE_EQ(*NextValue(points, s), RoundValue(std::pow(10.0, -6.0 + 0.25 * 2.0)));
  // ends within their noise: no step
  points[0] = Measured(1e-6, [](double) { return 22.2; });
  points[1] = Measured(1e-4, [](double) { return 21.9; });
  EXPECT_FALSE(NextValue(points, s));
}

TEST(CalibrationSearch, ALineIsRecoveredWithTheSpreadOfItsSeeds) {
  const CalibrationSearch s = AlphaSearch();
  const auto points = Search(s, FallingLine);
  const CalibrationFit fit = FitCalibration(points, s);
  ASSERT_EQ(fit.status, FitStatus::kFitted) << fit.note;
  EXPECT_NEAR(fit.coordinate, -4.5, 1e-9);
  EXPECT_NEAR(fit.value, std::pow(10.0, -4.5), 1e-12);
  EXPECT_NEAR(fit.line.slope, -2.0, 1e-9);
  // the runs scatter by 0.5 deg (sd of -0.5, 0, 0.5) about the line
  EXPECT_NEAR(fit.seed_spread_coordinate, fit.line.residual_sd / 2.0, 1e-12);
  EXPECT_GT(fit.line.residual_sd, 0.4);
  // the measurement's 0.3 deg and the line's error at the crossing, over the slope
  EXPECT_NEAR(fit.coordinate_sd, std::hypot(0.3, fit.line.SeAt(-4.5)) / 2.0, 1e-12);
  EXPECT_LT(fit.value_low, fit.value);
  EXPECT_GT(fit.value_high, fit.value);
  EXPECT_NEAR(std::log10(fit.value_high) - std::log10(fit.value), fit.coordinate_sd, 1e-9);
  EXPECT_GT(points.size(), GridValues(s).size());  // it stepped
}

TEST(CalibrationSearch, ACurveIsFittedLocallyWithinItsUncertainty) {
  CalibrationSearch s = AlphaSearch();
  s.target_sd_deg = 0.0;
  // a plateau at 25 deg falling to 19: steepest near 2e-5
  const auto sigmoid = [](double alpha) {
    return 22.0 + 3.0 * std::tanh(-(std::log10(alpha) + 4.7) * 1.5);
  };
  const CalibrationFit fit = FitCalibration(Search(s, sigmoid), s);
  ASSERT_EQ(fit.status, FitStatus::kFitted) << fit.note;
  EXPECT_NEAR(fit.coordinate, -4.7, std::max(0.05, 2 * fit.coordinate_sd));
}

TEST(CalibrationSearch, AMeasuredAngleBeyondTheRangeNamesTheNearerEnd) {
  CalibrationSearch s = AlphaSearch();
  s.target_deg = 30.0;
  const CalibrationFit fit = FitCalibration(Search(s, FallingLine), s);
  EXPECT_EQ(fit.status, FitStatus::kOutsideRange);
  EXPECT_DOUBLE_EQ(fit.value, 1e-6);
  EXPECT_NE(fit.note.find("widen the range"), std::string::npos) << fit.note;
  EXPECT_FALSE(NextValue(Search(s, FallingLine), s));
}

TEST(CalibrationSearch, AFlatCurveDoesNotResolveTheParameter) {
  CalibrationSearch s = AlphaSearch();
  s.target_deg = 22.0;
  // seeds alternate about 22 deg with no trend
  std::vector<CalibrationPoint> points;
  int k = 0;
  for (double v : GridValues(s)) {
    points.push_back({v, {22.0 + (k % 2 ? 0.4 : -0.4), 22.0 + (k % 2 ? -0.6 : 0.6), 22.1}});
    ++k;
  }
  const CalibrationFit fit = FitCalibration(points, s);
  EXPECT_EQ(fit.status, FitStatus::kNotResolved) << fit.line.slope << " " << fit.line.slope_se;
  EXPECT_NE(fit.note.find("does not resolve"), std::string::npos);
}

TEST(CalibrationFigure, TheSvgShowsTheRunsTheBandAndTheFit) {
  const CalibrationSearch s = AlphaSearch();
  const auto points = Search(s, FallingLine);
  const std::string svg = CalibrationSvg("heap", "α (s²)", s, points, FitCalibration(points, s));
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("α (s²), log scale"), std::string::npos);
  EXPECT_NE(svg.find("measured 22 ± 0.3°"), std::string::npos);
  EXPECT_NE(svg.find("fitted: 3.16e-05"), std::string::npos);
  // a circle per run
  size_t circles = 0;
  for (size_t at = svg.find("<circle"); at != std::string::npos; at = svg.find("<circle", at + 1))
    ++circles;
  EXPECT_GE(circles, 3 * points.size());
}

}  // namespace
}  // namespace segfill::cli
