// Synthetic heaps of spheres laid under a known slope give that slope's angle.
#include "analysis/repose_angle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace segfill::analysis {
namespace {

constexpr double kWidth = 1.0;  // m, the box's x range [0, 1]

double Radians(double degrees) { return degrees * std::numbers::pi / 180.0; }

// The surface of a heap with its apex at apex_x: height (m) at x, never below 0.
double HeapSurface(double x, double apex_x, double height, double angle_deg) {
  return std::max(0.0, height - std::tan(Radians(angle_deg)) * std::abs(x - apex_x));
}

// Columns of spheres of diameter d, one per d along x, each stacked down to
// the floor from a top sphere that touches the heap's surface at its centre
// (a floor sphere where the surface is lower): the column tops lie on the
// surface exactly.
std::vector<BedParticle> StackedHeap(double apex_x, double height, double angle_deg, double d) {
  std::vector<BedParticle> bed;
  for (double x = d / 2; x < kWidth; x += d) {
    const double top = std::max(d, HeapSurface(x, apex_x, height, angle_deg));
    for (double z = top - d / 2; z > 0; z -= d) bed.push_back({x, z, d});
  }
  return bed;
}

ReposeSettings Box() {
  ReposeSettings s;
  s.x_max = kWidth;
  return s;
}

TEST(ReposeAngle, AStackedHeapGivesTheAngleOfItsSlope) {
  // the column tops are the surface floored to whole diameters: within d
  // below it, which over flanks of 30-40 columns moves the line's angle by
  // less than 0.5 degrees
  constexpr double d = 0.01;
  for (double angle : {10.0, 20.0, 30.0, 40.0}) {
    const double height = 0.4 * std::tan(Radians(angle));  // toes at x = 0.1 and 0.9
    const ReposeAngle heap = MeasureReposeAngle(StackedHeap(0.5, height, angle, d), Box());
    ASSERT_TRUE(heap.ok) << angle << ": " << heap.reason;
    EXPECT_NEAR(heap.left.angle_deg, angle, 1e-9) << angle;
    EXPECT_NEAR(heap.right.angle_deg, angle, 1e-9) << angle;
    EXPECT_NEAR(heap.angle_deg, angle, 1e-9) << angle;
    EXPECT_NEAR(heap.apex_x, 0.5, d);
    EXPECT_NEAR(heap.heap_height, height, d);
    EXPECT_GE(heap.left.points, 20);
    EXPECT_DOUBLE_EQ(heap.bin_width, d);  // the largest diameter
    EXPECT_NEAR(heap.angle_se_deg, 0.0, 1e-9);
    // the band between 20 % and 80 % of the height, from the apex out
    EXPECT_GE(heap.left.x_first, 0.1);
    EXPECT_LE(heap.right.x_last, 0.9);
  }
}

// A polydisperse heap: each column's top sphere (5-10 mm) at a random x in
// its column, its top up to half a largest diameter under the surface,
// smaller spheres under it. The tops scatter by 1.4 mm about a line 2.5 mm
// below the surface, which moves the angle by well under a degree.
TEST(ReposeAngle, ARandomPolydisperseHeapGivesItsAngleWithinADegree) {
  constexpr double kDMin = 0.005;
  constexpr double kDMax = 0.010;
  for (double angle : {15.0, 25.0, 35.0}) {
    std::mt19937 rng(static_cast<unsigned>(angle));
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<BedParticle> bed;
    const double height = 0.35 * std::tan(Radians(angle));
    for (double x0 = 0.0; x0 < kWidth; x0 += kDMax) {
      const double x = x0 + kDMax * unit(rng);
      const double d = kDMin + (kDMax - kDMin) * unit(rng);
      const double top = HeapSurface(x, 0.5, height, angle) - 0.5 * kDMax * unit(rng);
      if (top < d) continue;
      bed.push_back({x, top - d / 2, d});
      for (double z = top - d - kDMin / 2; z > 0; z -= kDMax) bed.push_back({x, z, kDMin});
    }
    ReposeSettings columns = Box();
    columns.bin_width = kDMax;  // the columns the spheres were laid in
    const ReposeAngle heap = MeasureReposeAngle(bed, columns);
    ASSERT_TRUE(heap.ok) << heap.reason;
    EXPECT_NEAR(heap.angle_deg, angle, 1.0) << angle;
    EXPECT_NEAR(heap.left.angle_deg, angle, 1.5) << angle;
    EXPECT_NEAR(heap.right.angle_deg, angle, 1.5) << angle;
    EXPECT_GT(heap.angle_se_deg, 0.0);
    EXPECT_LT(std::abs(heap.angle_deg - angle), 4 * heap.angle_se_deg + 0.5) << angle;
  }
}

TEST(ReposeAngle, AHeapAgainstAWallHasOneFlank) {
  constexpr double d = 0.01;
  const double height = 0.8 * std::tan(Radians(25.0));
  const ReposeAngle heap = MeasureReposeAngle(StackedHeap(0.0, height, 25.0, d), Box());
  ASSERT_TRUE(heap.ok) << heap.reason;
  EXPECT_FALSE(heap.left.ok);
  EXPECT_TRUE(heap.right.ok);
  EXPECT_DOUBLE_EQ(heap.angle_deg, heap.right.angle_deg);
  EXPECT_NEAR(heap.angle_deg, 25.0, 1e-9);
}

TEST(ReposeAngle, RollersOnTheFloorBeyondTheToeAreLeftOut) {
  constexpr double d = 0.01;
  const double height = 0.3 * std::tan(Radians(30.0));  // toes at x = 0.2 and 0.8
  std::vector<BedParticle> bed = StackedHeap(0.5, height, 30.0, d);
  const ReposeAngle clean = MeasureReposeAngle(bed, Box());
  // a cluster of three layers against the right wall, above 20 % of the height
  for (double z = 1.5 * d; z < 4 * d; z += d) bed.push_back({0.965, z, d});
  const ReposeAngle with_rollers = MeasureReposeAngle(bed, Box());
  ASSERT_TRUE(with_rollers.ok);
  EXPECT_DOUBLE_EQ(with_rollers.right.angle_deg, clean.right.angle_deg);
  EXPECT_EQ(with_rollers.right.points, clean.right.points);
}

TEST(ReposeAngle, AFlatBedHasNoFlank) {
  std::vector<BedParticle> bed;
  for (double x = 0.005; x < kWidth; x += 0.01) bed.push_back({x, 0.005, 0.01});
  const ReposeAngle heap = MeasureReposeAngle(bed, Box());
  EXPECT_FALSE(heap.ok);
  EXPECT_NE(heap.reason.find("no flank"), std::string::npos) << heap.reason;
  EXPECT_FALSE(MeasureReposeAngle({}, Box()).ok);
}

}  // namespace
}  // namespace segfill::analysis
