#include "chute_packing.h"

#include <gtest/gtest.h>

#include "neighbor_search.h"
#include "size_distribution.h"

namespace segfill {
namespace {

TEST(ChutePacking, PaperChuteSectionReaches38PercentWithoutOverlap) {
  // a 1.5 m section of the paper's 0.03 x 0.10 m chute at 38 %
  const Vec3 lo(0, 0, 0), hi(0.03, 0.10, 1.5);
  std::mt19937_64 rng(5);
  const auto d = SampleDiameters({0.0084, 1.38, 0.002, 0.020}, 0.38 * 0.03 * 0.10 * 1.5, 0, rng);
  const PackingResult packing = PackSpheres(lo, hi, d, rng);
  ASSERT_TRUE(packing.error.empty()) << packing.error;
  ASSERT_EQ(packing.centres.size(), d.size());
  EXPECT_GE(packing.packing_fraction, 0.38);
  std::vector<double> r;
  for (double di : packing.diameters) r.push_back(0.5 * di);
  for (size_t i = 0; i < r.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      ASSERT_GE(packing.centres[i][a] - r[i], lo[a] - 1e-15);
      ASSERT_LE(packing.centres[i][a] + r[i], hi[a] + 1e-15);
    }
  }
  ContactList list;
  BuildContactList(packing.centres, r, {}, 0.0, 2, HistoryKinds{false, false}, &list);
  EXPECT_EQ(list.partner.size(), 0u) << "overlapping spheres in the packing";
}

TEST(ChutePacking, ReportsWhenTheFractionIsTooHigh) {
  std::mt19937_64 rng(1);
  const std::vector<double> d(2000, 0.01);  // 2000 x 10 mm in 1 litre is 105 %
  const PackingResult packing = PackSpheres(Vec3(0, 0, 0), Vec3(0.1, 0.1, 0.1), d, rng, 200);
  EXPECT_NE(packing.error.find("no free place"), std::string::npos);
}

}  // namespace
}  // namespace segfill
