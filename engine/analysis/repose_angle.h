// The angle of repose of a settled heap (docs/calibration.md): its free
// surface as the top of the highest particle in each column of width
// bin_width along x (all y together: a quasi-2-D slot), and a least-squares
// line through each flank's column tops between low_fraction and
// high_fraction of the heap's height, away from the end walls and the toe.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "analysis/line_fit.h"
#include "analysis/segregation.h"

namespace segfill::analysis {

struct ReposeSettings {
  double x_min = 0.0;      // m, the container's x range, split into columns
  double x_max = 0.0;      // m
  double z_bottom = 0.0;   // m, the floor
  double bin_width = 0.0;  // m, column width; 0 = the bed's largest diameter
  // the fit takes the column tops between these fractions of the heap height
  // (above z_bottom): the rounded apex above, the toe and the floor's
  // rollers below are left out
  double low_fraction = 0.2;
  double high_fraction = 0.8;
  // m, columns whose centre lies this close to x_min or x_max are left out
  // (the end walls hold particles by their friction); < 0 = one bin width
  double wall_margin = -1.0;
  int min_points = 3;  // columns a flank needs for a line with a standard error
};

// One flank: the column tops against x, from the apex outward to the toe.
struct FlankFit {
  bool ok = false;
  std::string reason;         // why not, when !ok
  double angle_deg = 0.0;     // the line's angle to the horizontal, > 0 rising toward the apex
  double angle_se_deg = 0.0;  // its standard error from the fit's scatter
  int points = 0;             // columns used
  double x_first = 0.0;       // m, centres of the outermost columns used
  double x_last = 0.0;
  LineFit line;  // column top (m) against x (m)
};

struct ReposeAngle {
  bool ok = false;  // at least one flank fitted
  std::string reason;
  double angle_deg = 0.0;          // mean over the flanks that fitted
  double angle_se_deg = 0.0;       // its standard error from the flanks' fits
  double heap_height = 0.0;        // m, highest column top above z_bottom
  double apex_x = 0.0;             // m, centre of the highest column
  double bin_width = 0.0;          // m, as used
  FlankFit left;                   // x below the apex
  FlankFit right;                  // x above the apex
  std::vector<double> column_x;    // m, column centres
  std::vector<double> column_top;  // m above z_bottom; 0 for an empty column
};

// The heap's angle; particles outside [x_min, x_max] are left out. A bed
// without a flank of min_points columns is !ok with the reason.
ReposeAngle MeasureReposeAngle(std::span<const BedParticle> bed, const ReposeSettings& settings);

// One compact JSON object (`segfill analyze --repose-angle --json`, the runs
// of calibration.json): {"ok", "reason", "angle_deg", "angle_se_deg",
// "heap_height_m", "apex_x_m", "bin_width_m", "left": FLANK, "right": FLANK}
// with FLANK {"ok", "reason", "angle_deg", "angle_se_deg", "points",
// "x_first_m", "x_last_m"}; a reason is null when ok, the angles null when not.
std::string ReposeAngleJson(const ReposeAngle& heap);

}  // namespace segfill::analysis
