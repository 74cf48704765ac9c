// Mean, standard deviation and count of every I_seg and a_ij over groups of
// results (segfill table, and sweep's seeds): what a lab reports from
// repeated runs.
#pragma once

#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "offline/run_statistics.h"
#include "segfill/v1/service.pb.h"

namespace segfill::cli {

struct ResultGroup {
  std::vector<std::string> values;  // the group's value of each grouping field
  std::vector<int64_t> job_ids;
  std::map<std::string, IndexStats> stats;  // by SegregationKey / PercolationKey
  std::map<int, double> mean_counts;        // particles per class (1-based), mean over the group
};

// The index keys of a segregation in print order: I_seg_1.., then a_i_j[f-l].
std::vector<std::string> IndexKeys(const v1::Segregation& seg);

// Groups results by their values (same values, same group; groups in order
// of first appearance) and computes each key's statistics.
std::vector<ResultGroup> GroupResults(const std::vector<std::vector<std::string>>& values,
                                      const std::vector<const v1::Result*>& results);

// "12.34 ± 0.56" (digits after the point), "12.34" for n = 1, "-" for n = 0,
// a trailing '*' when a value came from a low-count class.
std::string MeanSdText(const IndexStats& s, int digits);

// The groups as an aligned table (group fields, jobs, then a column per key
// that has a value in any group), as JSON Lines or as long CSV.
void PrintGroups(const std::vector<std::string>& fields, const std::vector<ResultGroup>& groups,
                 const std::vector<std::string>& keys, const std::string& format,
                 std::ostream& out);

}  // namespace segfill::cli
