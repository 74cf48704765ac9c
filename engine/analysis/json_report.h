// The `segfill analyze --json` shape of a segregation result: one JSON
// object, null wherever a value is undefined. Pinned in docs/analysis.md.
#pragma once

#include <string>

#include "segfill/v1/result.pb.h"

namespace segfill::analysis {

// {"x_range", "z_bottom", "z_top", "x_sections", "z_sections",
//  "normalization", "classes", "segregation_index", "mean_concentration",
//  "counts", "percolation"}; lengths in m, concentrations and I_seg in %,
// counts as [class][x][z], class numbers 1-based.
std::string AnalyzeJson(const v1::Segregation& seg);

}  // namespace segfill::analysis
