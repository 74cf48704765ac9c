// Repeated runs of one material (seeds): the mean, sample standard deviation
// and count of every I_seg and a_ij over them, and the runs merged into one
// Material for the report's figures (segfill report, segfill table, the web
// page's groups).
#pragma once

#include <map>
#include <span>
#include <string>
#include <vector>

#include "offline/report_figures.h"
#include "segfill/v1/result.pb.h"

namespace segfill::cli {

struct IndexStats {
  int n = 0;  // runs with a value
  double mean = 0.0;
  double sd = 0.0;    // sample standard deviation (n - 1); 0 for n = 1
  int low_count = 0;  // of the n, values from a class flagged low_count
};

struct RunStatistics {
  std::map<std::string, IndexStats> stats;  // by SegregationKey / PercolationKey
  std::map<int, double> mean_counts;        // particles per class (1-based), mean over the runs
};

// The statistics of every index over the runs' analyses.
RunStatistics IndexStatistics(std::span<const v1::Segregation* const> runs);

// The runs of one material as one: I_seg and a_ij their means (sd the sample
// standard deviations, drawn as whiskers), Cbar_i(x) the mean profiles, the
// counts n_i(x, z) and the class counts summed (the pooled beds), the top
// centre the mean, low_count where any run has it. The runs must share the
// analysis grid (sections, classes, percolation ranges); else false, and
// *error names the first run that differs and how.
bool MergeRuns(std::span<const Material> runs, Material* merged, std::string* error);

// The inputs with the same label merged (MergeRuns), in the order of each
// label's first input; a label's sources are listed in its source.
bool MergeSameLabels(std::span<const Material> inputs, std::vector<Material>* merged,
                     std::string* error);

}  // namespace segfill::cli
