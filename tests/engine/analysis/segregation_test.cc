// Hand-computed beds for the definitions in docs/analysis.md.
#include "analysis/segregation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace segfill::analysis {
namespace {

constexpr double kNoSeg = 100.0 / 9.0;

// a diameter (m) in the middle of default class c (0-based)
double ClassD(int c) { return 0.002 + 0.004 * c; }

// 9 columns over [0, 0.9] m; rows 0..7 at z = 0.1 * row, so z_top = 0.7 m
// and row r's particles land in row r.
BedParticle At(int column, int row, int c) { return {0.05 + 0.1 * column, 0.1 * row, ClassD(c)}; }

Settings Paper() { return DefaultSettings(0.0, 0.9, 0.0); }

int64_t Count(const v1::SizeClass& sc, int x, int z, int nz) {
  return sc.counts(CountIndex(x, z, nz));
}

TEST(Segregation, UniformMixingGivesZeroIndexAndZeroA) {
  std::vector<BedParticle> bed;
  for (int c = 0; c < 5; ++c) {
    for (int x = 0; x < 9; ++x) {
      for (int z = 0; z < 8; ++z) bed.push_back(At(x, z, c));
    }
  }
  const v1::Segregation seg = Analyze(bed, Paper());
  ASSERT_EQ(seg.classes_size(), 5);
  EXPECT_DOUBLE_EQ(seg.z_top(), 0.7);
  for (const auto& sc : seg.classes()) {
    EXPECT_EQ(sc.count(), 72);
    EXPECT_EQ(sc.rows_used(), 8);
    ASSERT_EQ(sc.mean_concentration_size(), 9);
    for (double c : sc.mean_concentration()) EXPECT_NEAR(c, kNoSeg, 1e-12);
    ASSERT_TRUE(sc.has_segregation_index());
    EXPECT_NEAR(sc.segregation_index(), 0.0, 1e-12);
    for (int64_t n : sc.counts()) EXPECT_EQ(n, 1);
  }
  ASSERT_EQ(seg.percolation_size(), 2 * 10);  // two ranges, ten pairs
  for (const auto& p : seg.percolation()) {
    ASSERT_TRUE(p.has_a());
    EXPECT_NEAR(p.a(), 0.0, 1e-12);
    EXPECT_EQ(p.points(), p.last() - p.first() + 1);
  }
  EXPECT_EQ(seg.percolation(0).first(), 1);
  EXPECT_EQ(seg.percolation(0).last(), 7);
  EXPECT_EQ(seg.percolation(10).first(), 7);
  EXPECT_EQ(seg.percolation(10).last(), 9);
}

TEST(Segregation, AllOfAClassInOneColumn) {
  std::vector<BedParticle> bed;
  for (int z = 0; z < 8; ++z) {
    bed.push_back(At(3, z, 0));
    bed.push_back(At(3, z, 0));
    for (int x = 0; x < 9; ++x) bed.push_back(At(x, z, 2));
  }
  const v1::Segregation seg = Analyze(bed, Paper());
  const auto& fine = seg.classes(0);
  EXPECT_EQ(fine.count(), 16);
  for (int x = 0; x < 9; ++x) EXPECT_DOUBLE_EQ(fine.mean_concentration(x), x == 3 ? 100.0 : 0.0);
  EXPECT_NEAR(fine.segregation_index(), 2.0 * (100.0 - kNoSeg) / 9.0, 1e-12);
  EXPECT_NEAR(seg.classes(2).segregation_index(), 0.0, 1e-12);
  // log ratio against class 3 has one usable position in 1-7 and none in 7-9
  for (const auto& p : seg.percolation()) {
    if (p.i() != 1 || p.j() != 3) continue;
    EXPECT_FALSE(p.has_a());
    EXPECT_EQ(p.points(), p.first() == 1 ? 1 : 0);
    EXPECT_NE(p.reason().find("fewer than two"), std::string::npos) << p.reason();
  }
}

TEST(Segregation, TenfoldDropPerColumnGivesAOne) {
  Settings s = DefaultSettings(0.0, 0.3, 0.0);
  s.x_sections = 3;
  s.z_sections = 1;
  s.class_edges = {0.0, 0.004, 0.008};
  s.ranges = {{1, 3}};
  std::vector<BedParticle> bed;
  const int fine[3] = {100, 10, 1};
  for (int x = 0; x < 3; ++x) {
    for (int k = 0; k < fine[x]; ++k) bed.push_back({0.05 + 0.1 * x, 0.0, 0.002});
    bed.push_back({0.05 + 0.1 * x, 0.01, 0.006});
  }
  const v1::Segregation seg = Analyze(bed, s);
  ASSERT_EQ(seg.percolation_size(), 1);
  const auto& p = seg.percolation(0);
  EXPECT_EQ(p.i(), 1);
  EXPECT_EQ(p.j(), 2);
  ASSERT_TRUE(p.has_a());
  EXPECT_NEAR(p.a(), 1.0, 1e-12);
  EXPECT_EQ(p.points(), 3);
}

TEST(Segregation, TenfoldDropOverPartOfNineColumns) {
  // fine counts 1000, 100, 10, 1 in columns 1-4, coarse one per column
  std::vector<BedParticle> bed;
  for (int x = 0; x < 9; ++x) {
    if (x < 4) {
      const int n = static_cast<int>(std::lround(std::pow(10.0, 3 - x)));
      for (int k = 0; k < n; ++k) bed.push_back(At(x, 0, 0));
    }
    bed.push_back(At(x, 0, 4));
  }
  Settings s = Paper();
  s.z_sections = 1;
  s.ranges = {{1, 4}, {7, 9}};
  const v1::Segregation seg = Analyze(bed, s);
  const auto& a14 = seg.percolation(3);  // pair (1, 5) over 1-4
  ASSERT_EQ(a14.i(), 1);
  ASSERT_EQ(a14.j(), 5);
  ASSERT_TRUE(a14.has_a());
  EXPECT_NEAR(a14.a(), 1.0, 1e-12);
  const auto& a79 = seg.percolation(10 + 3);  // pair (1, 5) over 7-9: no fine particles
  EXPECT_EQ(a79.first(), 7);
  EXPECT_FALSE(a79.has_a());
  EXPECT_EQ(a79.points(), 0);
}

TEST(Segregation, EmptyClassHasNoIndex) {
  std::vector<BedParticle> bed;
  for (int x = 0; x < 9; ++x) bed.push_back(At(x, 0, 0));
  const v1::Segregation seg = Analyze(bed, Paper());
  const auto& coarse = seg.classes(4);
  EXPECT_EQ(coarse.count(), 0);
  EXPECT_EQ(coarse.rows_used(), 0);
  EXPECT_FALSE(coarse.has_segregation_index());
  EXPECT_EQ(coarse.mean_concentration_size(), 0);
  EXPECT_EQ(coarse.counts_size(), 9 * 8);
  const auto& p = seg.percolation(3);  // (1, 5) over 1-7
  ASSERT_EQ(p.j(), 5);
  EXPECT_FALSE(p.has_a());
  EXPECT_EQ(p.reason(), "class 5 has no particles");
}

TEST(Segregation, EmptyBed) {
  const v1::Segregation seg = Analyze({}, Paper());
  EXPECT_DOUBLE_EQ(seg.z_top(), 0.0);
  for (const auto& sc : seg.classes()) EXPECT_FALSE(sc.has_segregation_index());
  for (const auto& p : seg.percolation()) EXPECT_FALSE(p.has_a());
}

TEST(Segregation, RowsWithoutTheClassAreLeftOutOfTheMean) {
  // 2 x 4 sections over x in [0, 0.2]; class 1 only in rows 1 and 2
  Settings s = DefaultSettings(0.0, 0.2, 0.0);
  s.x_sections = 2;
  s.z_sections = 4;
  s.ranges = {{1, 2}};
  const std::vector<BedParticle> bed = {
      {0.05, 0.0, 0.002},
      {0.15, 0.0, 0.002},  // row 1: 50 %, 50 %
      {0.05, 0.1, 0.002},  // row 2: 100 %, 0 %
      {0.15, 0.4, 0.010},  // sets z_top = 0.4 (row 4)
  };
  const v1::Segregation seg = Analyze(bed, s);
  EXPECT_DOUBLE_EQ(seg.z_top(), 0.4);
  const auto& fine = seg.classes(0);
  EXPECT_EQ(fine.rows_used(), 2);
  EXPECT_EQ(Count(fine, 0, 0, 4), 1);
  EXPECT_EQ(Count(fine, 1, 0, 4), 1);
  EXPECT_EQ(Count(fine, 0, 1, 4), 1);
  EXPECT_DOUBLE_EQ(fine.mean_concentration(0), 75.0);
  EXPECT_DOUBLE_EQ(fine.mean_concentration(1), 25.0);
  EXPECT_DOUBLE_EQ(fine.segregation_index(), 25.0);
  EXPECT_EQ(seg.classes(2).rows_used(), 1);
  EXPECT_EQ(Count(seg.classes(2), 1, 3, 4), 1);
}

TEST(Segregation, TotalNormalisation) {
  // 2 x 2 sections: row 1 has 3 + 1, row 2 has 0 + 1 of class 1
  Settings s = DefaultSettings(0.0, 0.2, 0.0);
  s.x_sections = 2;
  s.z_sections = 2;
  s.ranges = {{1, 2}};
  std::vector<BedParticle> bed(3, {0.05, 0.0, 0.002});
  bed.push_back({0.15, 0.0, 0.002});
  bed.push_back({0.15, 0.2, 0.002});
  const v1::Segregation row = Analyze(bed, s);
  EXPECT_EQ(row.normalization(), "NORMALIZATION_ROW");
  EXPECT_DOUBLE_EQ(row.classes(0).mean_concentration(0), 37.5);
  EXPECT_DOUBLE_EQ(row.classes(0).mean_concentration(1), 62.5);
  EXPECT_DOUBLE_EQ(row.classes(0).segregation_index(), 12.5);
  s.normalization = v1::NORMALIZATION_TOTAL;
  const v1::Segregation total = Analyze(bed, s);
  EXPECT_EQ(total.normalization(), "NORMALIZATION_TOTAL");
  EXPECT_DOUBLE_EQ(total.classes(0).mean_concentration(0), 60.0);
  EXPECT_DOUBLE_EQ(total.classes(0).mean_concentration(1), 40.0);
  EXPECT_DOUBLE_EQ(total.classes(0).segregation_index(), 10.0);
  EXPECT_EQ(total.classes(0).rows_used(), 2);
}

TEST(Segregation, RowMeansSumToOneHundred) {
  std::vector<BedParticle> bed;
  for (int k = 0; k < 500; ++k) {
    bed.push_back({0.9 * ((k * 37) % 101) / 100.0, 0.7 * ((k * 53) % 97) / 96.0,
                   0.0005 + 0.0195 * ((k * 71) % 89) / 88.0});
  }
  for (auto n : {v1::NORMALIZATION_ROW, v1::NORMALIZATION_TOTAL}) {
    Settings s = Paper();
    s.normalization = n;
    const v1::Segregation seg = Analyze(bed, s);
    int64_t total = 0;
    for (const auto& sc : seg.classes()) {
      total += sc.count();
      double sum = 0.0;
      for (double c : sc.mean_concentration()) sum += c;
      EXPECT_NEAR(sum, 100.0, 1e-9);
    }
    EXPECT_EQ(total, 500);
  }
}

TEST(Segregation, EdgeDiameters) {
  const std::vector<double> edges = Paper().class_edges;
  EXPECT_EQ(ClassOf(0.0, edges), 0);
  EXPECT_EQ(ClassOf(0.004, edges), 1);  // inner edge: upper class
  EXPECT_EQ(ClassOf(0.016, edges), 4);
  EXPECT_EQ(ClassOf(0.020, edges), 4);  // last edge: last class
  EXPECT_EQ(ClassOf(0.0201, edges), -1);
  EXPECT_EQ(ClassOf(-1e-9, edges), -1);
  EXPECT_EQ(ClassOf(std::nan(""), edges), -1);
  const std::vector<BedParticle> bed = {
      {0.1, 0.0, 0.004}, {0.1, 0.0, 0.020}, {0.1, 0.0, 0.021}, {0.1, 0.0, 0.012}};
  const v1::Segregation seg = Analyze(bed, Paper());
  EXPECT_EQ(seg.classes(0).count(), 0);
  EXPECT_EQ(seg.classes(1).count(), 1);
  EXPECT_EQ(seg.classes(3).count(), 1);
  EXPECT_EQ(seg.classes(4).count(), 1);
}

TEST(Segregation, SectionEdgesAndOutsideParticles) {
  // 9 columns of 1 m over [0, 9] m, 8 rows of 1 m up to z_top = 8 m
  const std::vector<BedParticle> bed = {
      {9.0, 8.0, 0.002},   // x_max, z_top: last column, top row
      {0.0, 0.0, 0.002},   // x_min, floor: first column, first row
      {1.0, 1.0, 0.002},   // on inner section edges: the upper column and row
      {-0.1, 3.0, 0.002},  // left of x_min: out
      {9.1, 3.0, 0.002},   // right of x_max: out
      {5.0, -0.1, 0.002},  // below the floor: out
  };
  const v1::Segregation seg = Analyze(bed, DefaultSettings(0.0, 9.0, 0.0));
  const auto& sc = seg.classes(0);
  EXPECT_EQ(sc.count(), 3);
  EXPECT_DOUBLE_EQ(seg.z_top(), 8.0);
  EXPECT_EQ(Count(sc, 8, 7, 8), 1);
  EXPECT_EQ(Count(sc, 0, 0, 8), 1);
  EXPECT_EQ(Count(sc, 1, 1, 8), 1);
}

TEST(Segregation, CustomEdgesAndSections) {
  Settings s = DefaultSettings(0.0, 1.0, 0.1);
  s.class_edges = {0.001, 0.003};
  s.x_sections = 4;
  s.z_sections = 2;
  s.ranges = {{1, 4}};
  ASSERT_TRUE(CheckSettings(s).empty());
  const std::vector<BedParticle> bed = {{0.1, 0.1, 0.002}, {0.9, 0.3, 0.002}, {0.9, 0.05, 0.002}};
  const v1::Segregation seg = Analyze(bed, s);
  ASSERT_EQ(seg.classes_size(), 1);
  EXPECT_EQ(seg.classes(0).count(), 2);
  EXPECT_EQ(seg.classes(0).counts_size(), 8);
  EXPECT_DOUBLE_EQ(seg.z_bottom(), 0.1);
  EXPECT_DOUBLE_EQ(seg.classes(0).d_low(), 0.001);
  EXPECT_EQ(seg.percolation_size(), 0);  // one class: no pairs
}

TEST(Segregation, CheckSettingsNamesEachProblem) {
  Settings s = Paper();
  EXPECT_TRUE(CheckSettings(s).empty());
  s.class_edges = {0.004, 0.004};
  s.x_sections = 0;
  s.z_sections = -1;
  s.x_max = s.x_min;
  s.ranges = {{0, 3}, {5, 5}};
  const auto problems = CheckSettings(s);
  ASSERT_EQ(problems.size(), 6u);
  EXPECT_EQ(problems[0].rfind("class_edges:", 0), 0u);
  EXPECT_EQ(problems[1].rfind("x_sections:", 0), 0u);
  EXPECT_EQ(problems[2].rfind("z_sections:", 0), 0u);
  EXPECT_EQ(problems[3].rfind("x_max:", 0), 0u);
  EXPECT_EQ(problems[4].rfind("ranges[0]:", 0), 0u);
  EXPECT_EQ(problems[5].rfind("ranges[1]:", 0), 0u);
}

TEST(Segregation, SettingsFromSceneFillsDefaults) {
  v1::Analysis a;
  Settings s = SettingsFromScene(a, 0.75, 0.0);
  EXPECT_EQ(s.class_edges.size(), 6u);
  EXPECT_DOUBLE_EQ(s.class_edges.back(), 0.020);
  EXPECT_EQ(s.x_sections, 9);
  EXPECT_EQ(s.z_sections, 8);
  EXPECT_EQ(s.ranges, (std::vector<std::pair<int, int>>{{1, 7}, {7, 9}}));
  EXPECT_EQ(s.normalization, v1::NORMALIZATION_ROW);
  EXPECT_DOUBLE_EQ(s.x_min, 0.0);
  EXPECT_DOUBLE_EQ(s.x_max, 0.75);
  a.add_class_edges(0.0);
  a.add_class_edges(0.01);
  a.set_x_sections(5);
  a.set_z_sections(3);
  auto* r = a.add_ranges();
  r->set_first(2);
  r->set_last(5);
  a.set_normalization(v1::NORMALIZATION_TOTAL);
  a.set_x_min(0.1);
  a.set_x_max(0.6);
  s = SettingsFromScene(a, 0.75, 0.02);
  EXPECT_EQ(s.class_edges, (std::vector<double>{0.0, 0.01}));
  EXPECT_EQ(s.x_sections, 5);
  EXPECT_EQ(s.z_sections, 3);
  EXPECT_EQ(s.ranges, (std::vector<std::pair<int, int>>{{2, 5}}));
  EXPECT_EQ(s.normalization, v1::NORMALIZATION_TOTAL);
  EXPECT_DOUBLE_EQ(s.x_min, 0.1);
  EXPECT_DOUBLE_EQ(s.x_max, 0.6);
  EXPECT_DOUBLE_EQ(s.z_bottom, 0.02);
}

TEST(Segregation, FitSkipsZeroPositions) {
  const std::vector<double> ci = {10, 0, 0.1, 0.01};
  const std::vector<double> cj = {1, 1, 1, 1};
  const RatioFit fit = FitLogRatio(ci, cj, 1, 4);
  ASSERT_TRUE(fit.ok);
  EXPECT_EQ(fit.positions, (std::vector<int>{1, 3, 4}));
  // log10 ratios 1, -1, -2 at 1, 3, 4: a straight line of slope -1
  EXPECT_NEAR(fit.slope, -1.0, 1e-12);
  EXPECT_NEAR(fit.intercept, 2.0, 1e-12);
  const RatioFit none = FitLogRatio(ci, cj, 2, 2);
  EXPECT_FALSE(none.ok);
  EXPECT_FALSE(none.reason.empty());
}

}  // namespace
}  // namespace segfill::analysis
