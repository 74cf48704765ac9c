// segfill analyze: the segregation analysis of any particle file.
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include "analysis/bed_readers.h"
#include "analysis/json_report.h"
#include "analysis/repose_angle.h"
#include "analysis/segregation.h"
#include "offline/analysis_options.h"
#include "offline/commands.h"

namespace segfill::cli {
namespace {

CommandSpec AnalyzeSpec() {
  CommandSpec spec{
      "analyze",
      "PARTICLES --x-range X0,X1 [options]",
      "Bins a settled bed into x-sections x z-sections by particle centre and prints the\n"
      "count maps n_i(x,z), the mean concentrations Cbar_i(x), the segregation index\n"
      "I_seg (Eq. 3) and the percolation indices a_ij (Eq. 4); see docs/analysis.md.\n"
      "PARTICLES is a CSV with a header (x, z, d in m; other columns ignored) or a\n"
      "LAMMPS/LIGGGHTS text dump (ITEM: ATOMS with x, z and radius or diameter).",
      AnalysisOptions(),
      1,
      1};
  spec.options.push_back({"json", "", "print one JSON object instead of tables"});
  spec.options.push_back(
      {"repose-angle", "",
       "print the heap's angle of repose instead (docs/calibration.md): the top particle\n"
       "per column as wide as the largest particle, a line per flank between 20 % and\n"
       "80 % of the heap's height"});
  return spec;
}

std::string Format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

std::string Pad(const std::string& s, size_t width, bool right = false) {
  if (s.size() >= width) return s;
  const std::string fill(width - s.size(), ' ');
  return right ? fill + s : s + fill;
}

void PrintFlank(const char* name, const analysis::FlankFit& f, std::ostream& out) {
  out << "  " << name;
  if (!f.ok) {
    out << " -: " << f.reason << "\n";
    return;
  }
  out << Format(" %.2f", f.angle_deg) << Format(" ± %.2f deg", f.angle_se_deg) << " over x "
      << Format("%.4g", f.x_first) << " to " << Format("%.4g", f.x_last) << " m (" << f.points
      << " columns)\n";
}

// The heap's angle of repose, as text or JSON; kExitRuntime when it has no flank.
int PrintReposeAngle(const std::string& file, std::span<const analysis::BedParticle> bed,
                     const analysis::Settings& settings, bool json, std::ostream& out,
                     std::ostream& err) {
  analysis::ReposeSettings measure;
  measure.x_min = settings.x_min;
  measure.x_max = settings.x_max;
  measure.z_bottom = settings.z_bottom;
  const analysis::ReposeAngle heap = analysis::MeasureReposeAngle(bed, measure);
  if (json) {
    out << analysis::ReposeAngleJson(heap) << "\n";
  } else if (heap.ok) {
    out << file << ": " << bed.size() << " particles; heap " << Format("%.4g", heap.heap_height)
        << " m high, apex at x = " << Format("%.4g", heap.apex_x) << " m, columns "
        << Format("%.3g", heap.bin_width) << " m wide\n"
        << Format("angle of repose %.2f", heap.angle_deg)
        << Format(" ± %.2f deg (the flanks' mean)\n", heap.angle_se_deg);
    PrintFlank("left flank ", heap.left, out);
    PrintFlank("right flank", heap.right, out);
  }
  if (heap.ok) return kExitOk;
  err << "segfill analyze: " << file << ": " << heap.reason << "\n";
  return kExitRuntime;
}

void PrintTables(const std::string& file, size_t read, const v1::Segregation& seg,
                 std::ostream& out) {
  int64_t analysed = 0;
  for (const auto& c : seg.classes()) analysed += c.count();
  out << file << ": " << read << " particles read, " << analysed << " analysed\n";
  out << "x " << Format("%g", seg.x_min()) << " to " << Format("%g", seg.x_max()) << " m in "
      << seg.x_sections() << " columns; z " << Format("%g", seg.z_bottom()) << " to "
      << Format("%.4g", seg.z_top()) << " m (highest centre) in " << seg.z_sections() << " rows; "
      << (seg.normalization() == "NORMALIZATION_TOTAL" ? "total" : "row") << " normalisation\n\n";
  out << "class  d (mm)      count  rows  I_seg (%)  Cbar_i(x) by position 1.." << seg.x_sections()
      << " (%)\n";
  for (int c = 0; c < seg.classes_size(); ++c) {
    const v1::SizeClass& sc = seg.classes(c);
    const std::string d = Format("%g", sc.d_low() * 1e3) + "-" + Format("%g", sc.d_high() * 1e3);
    out << Pad("Dp" + std::to_string(c + 1), 7) << Pad(d, 9)
        << Pad(std::to_string(sc.count()), 8, true)
        << Pad(std::to_string(sc.rows_used()) + "/" + std::to_string(seg.z_sections()), 6, true)
        << Pad(sc.has_segregation_index() ? Format("%.2f", sc.segregation_index()) : "-", 11, true)
        << " ";
    if (sc.mean_concentration().empty()) out << " (no particles)";
    for (double v : sc.mean_concentration()) out << Pad(Format("%.1f", v), 6, true);
    out << "\n";
  }
  out << "\npercolation index a_ij = -slope of log10(Cbar_i/Cbar_j) against position\n";
  out << "range  i-j    a        points\n";
  for (const v1::PercolationIndex& p : seg.percolation()) {
    out << Pad(std::to_string(p.first()) + "-" + std::to_string(p.last()), 7)
        << Pad(std::to_string(p.i()) + "-" + std::to_string(p.j()), 7)
        << Pad(p.has_a() ? Format("%.3f", p.a()) : "-", 9) << Pad(std::to_string(p.points()), 6)
        << (p.has_a() ? "" : "  " + p.reason()) << "\n";
  }
}

}  // namespace

int RunAnalyze(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  const CommandSpec spec = AnalyzeSpec();
  ParsedArgs parsed;
  int exit = kExitOk;
  if (!ParseOrExit(args, spec, out, err, &parsed, &exit)) return exit;
  analysis::Settings settings;
  std::string error;
  if (!SettingsFromArgs(parsed, &settings, &error)) {
    err << "segfill analyze: " << error << "\n";
    return kExitUsage;
  }
  std::vector<analysis::BedParticle> bed;
  if (!analysis::ReadBedFile(parsed.positional[0], &bed, &error)) {
    err << "segfill analyze: " << error << "\n";
    return kExitRuntime;
  }
  if (parsed.Has("repose-angle")) {
    return PrintReposeAngle(parsed.positional[0], bed, settings, parsed.Has("json"), out, err);
  }
  const v1::Segregation seg = analysis::Analyze(bed, settings);
  if (parsed.Has("json")) {
    out << analysis::SegregationJson(seg) << "\n";
  } else {
    PrintTables(parsed.positional[0], bed.size(), seg, out);
  }
  return kExitOk;
}

}  // namespace segfill::cli
