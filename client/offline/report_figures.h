// The report's figures, after the paper's Figs. 3-8, as standalone SVG text,
// and the HTML page that embeds them with their numbers.
#pragma once

#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "segfill/v1/result.pb.h"

namespace segfill::cli {

// One analysed bed and the name it is shown under (e.g. "glass beads").
struct Material {
  std::string label;
  std::string source;  // where it was read from
  v1::Segregation seg;
  // Standard deviations by index key (analysis::SegregationKey,
  // PercolationKey) when seg holds means over seeds: Figs. 5 and 8 draw
  // them as ± whiskers.
  std::map<std::string, double> sd;
  int runs = 1;  // the analyses behind it (run_statistics.h merges repeated runs)
  // the runs' own warnings (RunSummary.warnings: e.g. particles left in the
  // chute), each "SOURCE: warning"; index.html lists them
  std::vector<std::string> warnings;
};

// Fig. 3: n_i(x,z) of every class of one bed, a heat map per class over the
// container section (x, z in m) with the count in each section.
std::string CountMapsSvg(const Material& m);

// Fig. 4: Cbar_i(x) (%) against position, a panel per chosen class (1-based),
// a line per material, the no-segregation level 100/x_sections dashed.
std::string ConcentrationSvg(std::span<const Material> materials, std::span<const int> classes);

// Fig. 5: I_seg (%) bars, grouped by class, one bar per material.
std::string SegregationIndexSvg(std::span<const Material> materials);

// Figs. 6-7: log10(Cbar_i / Cbar_j) against position for one pair
// (1-based), points per material and the fitted line over each range.
std::string LogRatioSvg(std::span<const Material> materials, int i, int j);

// Fig. 8: a_ij bars, a panel per range, grouped by pair, a bar per material.
std::string PercolationSvg(std::span<const Material> materials);

// A named figure: file name (e.g. "fig5_segregation_index.svg"), its SVG
// text and the HTML table of the numbers it shows.
struct Figure {
  std::string file;
  std::string title;
  std::string svg;
  std::string table_html;
};

// Every figure of a report: count maps per material, profiles of the chosen
// classes, I_seg, log ratios of the chosen pairs, a bars.
std::vector<Figure> ReportFigures(std::span<const Material> materials,
                                  std::span<const int> profile_classes,
                                  std::span<const std::pair<int, int>> ratio_pairs);

// What a report shows of nc classes unless told otherwise: the profiles of
// the finest and the coarsest class, the log ratios of the two finest and
// the two coarsest (the paper's Figs. 4, 6 and 7).
std::vector<int> DefaultProfileClasses(int nc);
std::vector<std::pair<int, int>> DefaultRatioPairs(int nc);

// index.html: the figures inline, each followed by its numbers in a table.
std::string ReportHtml(std::span<const Material> materials, std::span<const Figure> figures);

}  // namespace segfill::cli
