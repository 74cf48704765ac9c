// Segregation analysis of a settled bed, as the paper defines it (Section 3):
// count maps n_i(x,z), concentrations C_i(x,z), their z-means Cbar_i(x), the
// segregation index I_seg (Eq. 3) and the percolation indices a_ij (Eq. 4).
// Definitions pinned in docs/analysis.md.
#pragma once

#include <span>
#include <string>
#include <utility>
#include <vector>

#include "segfill/v1/result.pb.h"
#include "segfill/v1/scene.pb.h"

namespace segfill::analysis {

// A particle as the analysis sees it: centre and diameter, m.
struct BedParticle {
  double x = 0.0;
  double z = 0.0;
  double d = 0.0;
};

struct Settings {
  std::vector<double> class_edges;  // m, ascending; n edges make n-1 classes
  int x_sections = 9;
  int z_sections = 8;
  std::vector<std::pair<int, int>> ranges = {{1, 7}, {7, 9}};  // 1-based, inclusive
  v1::Normalization normalization = v1::NORMALIZATION_ROW;
  double x_min = 0.0;     // m
  double x_max = 0.0;     // m
  double z_bottom = 0.0;  // m, the container floor
  // a class with fewer particles is flagged low_count: with n particles in
  // 9 columns, a column's concentration scatters by about 1/sqrt(n/9), so
  // below 30 particles (about 3 per column) I_seg is dominated by counting noise
  int min_class_count = 30;
};

// The paper's defaults: classes 0,4,8,12,16,20 mm, 9 x 8 sections, a over
// 1-7 and 7-9, row normalisation; x range and floor as given.
Settings DefaultSettings(double x_min, double x_max, double z_bottom);

// Settings from a scene's analysis block; unset fields take the defaults,
// the x range defaults to [0, container width].
Settings SettingsFromScene(const v1::Analysis& analysis, double container_width, double z_bottom);

// Empty when the settings are usable, else one "field: reason" per problem.
std::vector<std::string> CheckSettings(const Settings& settings);

// Bins the bed and computes every index. Particles outside [x_min, x_max] or
// below z_bottom are left out. Settings must pass CheckSettings.
v1::Segregation Analyze(std::span<const BedParticle> bed, const Settings& settings);

// The size class (0-based) of a particle of diameter d (m) for ascending
// edges: a particle on an inner edge goes to the upper class, d equal to the
// last edge to the last class; -1 outside [edges.front(), edges.back()].
int ClassOf(double d, std::span<const double> edges);

// The fit behind one percolation index: log10(Cbar_i(x_n) / Cbar_j(x_n))
// against n over [first, last] (1-based, inclusive), positions where either
// Cbar is zero left out. ok is false with reason set when fewer than two
// positions remain; then slope and intercept are 0.
struct RatioFit {
  bool ok = false;
  double slope = 0.0;             // per position; a_ij = -slope
  double intercept = 0.0;         // log10 ratio at n = 0
  std::vector<int> positions;     // 1-based n used
  std::vector<double> log_ratio;  // log10 ratio at those n
  std::string reason;
};
RatioFit FitLogRatio(std::span<const double> cbar_i, std::span<const double> cbar_j, int first,
                     int last);

// The row-major index of n_i(x, z) in SizeClass.counts (0-based x, z).
inline int CountIndex(int x, int z, int z_sections) { return x * z_sections + z; }

}  // namespace segfill::analysis
