#include "offline/analysis_options.h"

namespace segfill::cli {

std::vector<OptionSpec> AnalysisOptions() {
  return {
      {"x-range", "X0,X1", "container section along x, m (required for particle files)"},
      {"z-bottom", "Z", "container floor, m (default 0)"},
      {"classes-mm", "E0,E1,...", "size-class edges, mm (default 0,4,8,12,16,20)"},
      {"x-sections", "N", "columns along x (default 9)"},
      {"z-sections", "N", "rows from the floor to the top centre (default 8)"},
      {"ranges", "A-B,...", "position ranges of the percolation fits (default 1-7,7-9)"},
      {"normalization", "row|total",
       "C_i(x,z) per row (default) or per class total (100 z_max n / N_i)"},
  };
}

bool SettingsFromArgs(const ParsedArgs& args, analysis::Settings* settings, std::string* error) {
  std::vector<double> xr;
  if (!args.Has("x-range")) {
    *error = "--x-range X0,X1 is required";
    return false;
  }
  if (!ParseDoubleList(args.Get("x-range"), &xr) || xr.size() != 2) {
    *error = "--x-range: expected two numbers X0,X1 in m";
    return false;
  }
  double z_bottom = 0.0;
  std::vector<double> zb;
  if (args.Has("z-bottom")) {
    if (!ParseDoubleList(args.Get("z-bottom"), &zb) || zb.size() != 1) {
      *error = "--z-bottom: expected a number in m";
      return false;
    }
    z_bottom = zb[0];
  }
  *settings = analysis::DefaultSettings(xr[0], xr[1], z_bottom);
  if (args.Has("classes-mm")) {
    if (!ParseDoubleList(args.Get("classes-mm"), &settings->class_edges)) {
      *error = "--classes-mm: expected comma-separated edges in mm";
      return false;
    }
    for (double& e : settings->class_edges) e *= 1e-3;
  }
  for (const auto& [name, slot] : {std::pair{"x-sections", &settings->x_sections},
                                   std::pair{"z-sections", &settings->z_sections}}) {
    if (args.Has(name) && !ParseInt(args.Get(name), slot)) {
      *error = std::string("--") + name + ": expected an integer";
      return false;
    }
  }
  if (args.Has("ranges") && !ParseIntPairs(args.Get("ranges"), false, &settings->ranges)) {
    *error = "--ranges: expected position ranges like 1-7,7-9";
    return false;
  }
  if (args.Has("normalization")) {
    const std::string n = args.Get("normalization");
    if (n == "row") {
      settings->normalization = v1::NORMALIZATION_ROW;
    } else if (n == "total") {
      settings->normalization = v1::NORMALIZATION_TOTAL;
    } else {
      *error = "--normalization: expected row or total";
      return false;
    }
  }
  const auto problems = analysis::CheckSettings(*settings);
  if (!problems.empty()) {
    *error = problems.front();
    for (size_t k = 1; k < problems.size(); ++k) *error += "; " + problems[k];
    return false;
  }
  return true;
}

}  // namespace segfill::cli
