// Repeated runs merged into one material (client/offline/run_statistics.h):
// the means, sample standard deviations and pooled counts against the two
// runs' own analyses, and runs on different grids refused.
#include "offline/run_statistics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "analysis/json_report.h"
#include "analysis/segregation.h"

namespace segfill::cli {
namespace {

// A bed of coarse particles piled towards the right end and fines towards
// the left, `tilt` of them more per column, as one run's analysis.
Material AnalysedRun(const std::string& label, const std::string& source, int tilt) {
  std::vector<analysis::BedParticle> bed;
  for (int x = 0; x < 9; ++x) {
    for (int k = 0; k <= tilt * x; ++k) bed.push_back({0.05 + 0.1 * x, 0.01 * k, 0.018});
    for (int k = 0; k < tilt * (9 - x); ++k) bed.push_back({0.05 + 0.1 * x, 0.01 * k, 0.002});
    for (int k = 0; k < 5; ++k) bed.push_back({0.05 + 0.1 * x, 0.01 * k, 0.010});
  }
  Material m;
  m.label = label;
  m.source = source;
  m.seg = analysis::Analyze(bed, analysis::DefaultSettings(0, 0.9, 0));
  return m;
}

TEST(RunStatistics, MergedRunsHaveTheMeanTheSampleSdAndThePooledCounts) {
  const std::vector<Material> runs = {AnalysedRun("glass", "run1", 1),
                                      AnalysedRun("glass", "run2", 3)};
  const v1::Segregation& a = runs[0].seg;
  const v1::Segregation& b = runs[1].seg;
  Material merged;
  std::string error;
  ASSERT_TRUE(MergeRuns(runs, &merged, &error)) << error;
  EXPECT_EQ(merged.label, "glass");
  EXPECT_EQ(merged.runs, 2);
  EXPECT_EQ(merged.source, "run1, run2");
  ASSERT_EQ(merged.seg.classes_size(), a.classes_size());
  int checked = 0;
  for (int c = 0; c < a.classes_size(); ++c) {
    const v1::SizeClass& m = merged.seg.classes(c);
    EXPECT_EQ(m.count(), a.classes(c).count() + b.classes(c).count());
    for (int k = 0; k < m.counts_size(); ++k) {
      EXPECT_EQ(m.counts(k), a.classes(c).counts(k) + b.classes(c).counts(k));
    }
    for (int x = 0; x < m.mean_concentration_size(); ++x) {
      EXPECT_DOUBLE_EQ(m.mean_concentration(x), 0.5 * (a.classes(c).mean_concentration(x) +
                                                       b.classes(c).mean_concentration(x)));
    }
    if (!a.classes(c).has_segregation_index()) continue;
    const double ia = a.classes(c).segregation_index();
    const double ib = b.classes(c).segregation_index();
    ASSERT_TRUE(m.has_segregation_index());
    EXPECT_DOUBLE_EQ(m.segregation_index(), 0.5 * (ia + ib));
    // two values: the sample sd is |a - b| / sqrt(2)
    EXPECT_NEAR(merged.sd.at(analysis::SegregationKey(c + 1)), std::abs(ia - ib) / std::sqrt(2.0),
                1e-12);
    ++checked;
  }
  EXPECT_GE(checked, 2);
  checked = 0;
  for (int p = 0; p < a.percolation_size(); ++p) {
    if (!a.percolation(p).has_a() || !b.percolation(p).has_a()) continue;
    const double pa = a.percolation(p).a();
    const double pb = b.percolation(p).a();
    EXPECT_DOUBLE_EQ(merged.seg.percolation(p).a(), 0.5 * (pa + pb));
    EXPECT_NEAR(merged.sd.at(analysis::PercolationKey(a.percolation(p))),
                std::abs(pa - pb) / std::sqrt(2.0), 1e-12);
    ++checked;
  }
  EXPECT_GE(checked, 1);
  // the two beds differ, so the spread is not zero
  EXPECT_GT(merged.sd.at(analysis::SegregationKey(1)), 0.0);
}

TEST(RunStatistics, IndexStatisticsOfThreeRuns) {
  const std::vector<Material> runs = {AnalysedRun("g", "1", 1), AnalysedRun("g", "2", 2),
                                      AnalysedRun("g", "3", 4)};
  std::vector<const v1::Segregation*> segs;
  double x[3];
  for (size_t k = 0; k < runs.size(); ++k) {
    segs.push_back(&runs[k].seg);
    x[k] = runs[k].seg.classes(0).segregation_index();
  }
  const RunStatistics st = IndexStatistics(segs);
  const IndexStats& s = st.stats.at(analysis::SegregationKey(1));
  const double mean = (x[0] + x[1] + x[2]) / 3.0;
  const double ss =
      (x[0] - mean) * (x[0] - mean) + (x[1] - mean) * (x[1] - mean) + (x[2] - mean) * (x[2] - mean);
  EXPECT_EQ(s.n, 3);
  EXPECT_NEAR(s.mean, mean, 1e-12);
  EXPECT_NEAR(s.sd, std::sqrt(ss / 2.0), 1e-12);
  const double n1 =
      static_cast<double>(runs[0].seg.classes(0).count() + runs[1].seg.classes(0).count() +
                          runs[2].seg.classes(0).count());
  EXPECT_DOUBLE_EQ(st.mean_counts.at(1), n1 / 3.0);
}

TEST(RunStatistics, SameLabelsMergeInTheOrderOfTheirFirstInput) {
  const std::vector<Material> inputs = {AnalysedRun("A", "a1", 1), AnalysedRun("B", "b1", 2),
                                        AnalysedRun("A", "a2", 3)};
  std::vector<Material> merged;
  std::string error;
  ASSERT_TRUE(MergeSameLabels(inputs, &merged, &error)) << error;
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_EQ(merged[0].label, "A");
  EXPECT_EQ(merged[0].runs, 2);
  EXPECT_EQ(merged[0].source, "a1, a2");
  EXPECT_EQ(merged[1].label, "B");
  EXPECT_EQ(merged[1].runs, 1);
  EXPECT_TRUE(merged[1].sd.empty());
}

TEST(RunStatistics, RunsOnAnotherGridAreRefusedByName) {
  std::vector<Material> runs = {AnalysedRun("glass", "run1", 1), AnalysedRun("glass", "run2", 2)};
  std::vector<analysis::BedParticle> bed = {{0.1, 0.0, 0.002}, {0.5, 0.0, 0.018}};
  analysis::Settings coarse = analysis::DefaultSettings(0, 0.9, 0);
  coarse.x_sections = 6;
  runs[1].seg = analysis::Analyze(bed, coarse);
  Material merged;
  std::string error;
  EXPECT_FALSE(MergeRuns(runs, &merged, &error));
  EXPECT_NE(error.find("run2"), std::string::npos) << error;
  EXPECT_NE(error.find("sections are 6 x"), std::string::npos) << error;
  EXPECT_NE(error.find("'glass'"), std::string::npos) << error;
}

}  // namespace
}  // namespace segfill::cli
