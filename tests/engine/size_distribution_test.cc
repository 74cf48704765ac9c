#include "size_distribution.h"

#include <gtest/gtest.h>

#include <cmath>

namespace segfill {
namespace {

const LogNormalSizes kPaper{0.0084, 1.38, 0.002, 0.020};

TEST(SizeDistribution, NormalQuantileInvertsTheCdf) {
  for (double p : {1e-9, 0.001, 0.02, 0.3, 0.5, 0.77, 0.99, 1 - 1e-9}) {
    EXPECT_NEAR(NormalCdf(NormalQuantile(p)), p, 1e-12 + 1e-10 * p);
  }
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-12);
}

TEST(SizeDistribution, PaperClassSharesAndMeanVolume) {
  // by hand from z = ln(d / 8.4 mm) / ln 1.38 and tables of Phi: z(2, 4, 8, 12, 16, 20 mm) =
  // -4.455, -2.303, -0.1515, 1.1073, 2.0006, 2.693, so Phi = 4.2e-6, 0.01064, 0.4398, 0.8659,
  // 0.9773, 0.99646. (NOTES-physics rounds Dp2 and Dp3 both to 42.9 %.)
  const double edges[] = {0.0, 0.004, 0.008, 0.012, 0.016, 0.020};
  const double shares[] = {0.01067, 0.4307, 0.4276, 0.1118, 0.01925};
  for (int c = 0; c < 5; ++c) {
    EXPECT_NEAR(SizeCdf(kPaper, edges[c + 1]) - SizeCdf(kPaper, edges[c]), shares[c], 0.0005)
        << "Dp" << c + 1;
  }
  EXPECT_NEAR(MeanSphereVolume(kPaper), 4.76e-7, 0.01e-7);
}

TEST(SizeDistribution, SamplesStayInRangeAndFollowTheLaw) {
  std::mt19937_64 rng(3);
  const auto d = SampleDiameters(kPaper, 0.0, 200000, rng);
  ASSERT_EQ(d.size(), 200000u);
  int64_t below_8mm = 0;
  for (double di : d) {
    ASSERT_GE(di, kPaper.d_min);
    ASSERT_LE(di, kPaper.d_max);
    below_8mm += di < 0.008;
  }
  // binomial standard error of the share is ~0.0011
  EXPECT_NEAR(static_cast<double>(below_8mm) / 200000.0, SizeCdf(kPaper, 0.008), 0.005);
}

TEST(SizeDistribution, SamplingBySolidVolumeAndSeedIsReproducible) {
  std::mt19937_64 a(11), b(11);
  const auto da = SampleDiameters(kPaper, 1e-3, 0, a);
  const auto db = SampleDiameters(kPaper, 1e-3, 0, b);
  EXPECT_EQ(da, db);
  double v = 0;
  for (double d : da) v += M_PI / 6 * d * d * d;
  EXPECT_GE(v, 1e-3);
  EXPECT_LT(v - M_PI / 6 * std::pow(da.back(), 3), 1e-3);
}

}  // namespace
}  // namespace segfill
