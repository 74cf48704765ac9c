// One JSON layout for a segregation analysis, wherever it is printed
// (`segfill analyze --json`, `segfill result --json`, sweep rows), and the
// names of its indices in tables, CSV headers and JSON "key" fields.
// Pinned in docs/analysis.md.
#pragma once

#include <string>

#include "segfill/v1/result.pb.h"

namespace segfill::analysis {

// "I_seg_3": the segregation index of size class k (1-based).
std::string SegregationKey(int k);
// "a_1_2[1-7]": the percolation index of classes i, j over positions first..last.
std::string PercolationKey(int i, int j, int first, int last);
std::string PercolationKey(const v1::PercolationIndex& p);

// One compact line:
// {"x_sections", "z_sections", "x_min", "x_max", "z_bottom", "z_top",
//  "normalization": "row"|"total", "min_class_count",
//  "classes": [{"class", "key", "d_low", "d_high", "count", "low_count",
//               "rows_used", "segregation_index", "mean_concentration",
//               "counts"}],
//  "percolation": [{"key", "i", "j", "first", "last", "a", "points",
//                   "reason", "low_count"}]}
// lengths in m, concentrations and I_seg in %, counts as [x][z], classes
// 1-based; null wherever a value is undefined (an empty class's I_seg and
// C̄, an a_ij without enough positions, the reason of a defined a_ij).
std::string SegregationJson(const v1::Segregation& seg);

// JSON pieces: the shortest decimal that reads back as v (null for NaN and
// infinities), and a quoted, escaped string.
std::string JsonNumber(double v);
std::string JsonString(const std::string& s);

}  // namespace segfill::analysis
