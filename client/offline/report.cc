// segfill report: figures and tables for one or several results side by side.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <filesystem>
#include <fstream>

#include "analysis/bed_readers.h"
#include "offline/analysis_options.h"
#include "offline/commands.h"
#include "offline/report_figures.h"
#include "offline/run_statistics.h"

namespace segfill::cli {
namespace {

namespace fs = std::filesystem;

CommandSpec ReportSpec() {
  CommandSpec spec{
      "report",
      "INPUT... [--label NAME]... [--out DIR] [options]",
      "Writes SVG figures after the paper's Figs. 3-8 (count maps, mean concentration\n"
      "profiles, I_seg bars, log10 concentration ratios with their fits, a bars) and\n"
      "index.html embedding them with the numbers. Each INPUT is a result directory\n"
      "(summary.json with a segregation field, scene.json) or a particle file (CSV or\n"
      "LAMMPS dump, analysed with the options below; --x-range is then required).\n"
      "Inputs given the same label are repeated runs of one material (seeds): the\n"
      "figures show the mean of I_seg and a_ij with ± sample standard deviation\n"
      "whiskers, the mean concentration profiles and the pooled counts.",
      AnalysisOptions(),
      1,
      -1};
  spec.options.insert(spec.options.begin(),
                      {{"label", "NAME",
                        "name of the next input in legends, in input order (a name given "
                        "again merges)",
                        true},
                       {"group-by", "FIELD",
                        "with a daemon's jobs: those with the same values of FIELDs (a label key, "
                        "name, owner or a scene field) are one material",
                        true},
                       {"out", "DIR", "output directory (default: report)"},
                       {"classes", "I,J,...",
                        "classes (1-based) of the concentration profiles (default: first,last)"},
                       {"pairs", "I-J,...",
                        "class pairs of the log-ratio figures (default: 1-2 and the last two)"}});
  return spec;
}

// json (a protobuf JSON mapping) into *message; *error names where on failure
bool ParseJson(const std::string& json, google::protobuf::Message* message,
               const std::string& where, std::string* error) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = true;
  const auto status = google::protobuf::util::JsonStringToMessage(json, message, options);
  if (!status.ok()) *error = where + ": " + std::string(status.message());
  return status.ok();
}

// the top-level object of a JSON file
bool ReadJsonObject(const fs::path& path, google::protobuf::Struct* object, std::string* error) {
  std::string text;
  return analysis::ReadTextFile(path, &text, error) &&
         ParseJson(text, object, path.string(), error);
}

// A runner's result directory: summary.json's segregation field; the label
// defaults to scene.json's name, else the directory name.
bool LoadResultDir(const fs::path& dir, Material* m, std::string* error) {
  google::protobuf::Struct summary;
  if (!ReadJsonObject(dir / "summary.json", &summary, error)) return false;
  const auto it = summary.fields().find("segregation");
  if (it == summary.fields().end() || !it->second.has_struct_value()) {
    *error = (dir / "summary.json").string() + ": no segregation object";
    return false;
  }
  std::string json;
  (void)google::protobuf::util::MessageToJsonString(it->second.struct_value(), &json);
  if (!ParseJson(json, &m->seg, (dir / "summary.json").string() + ": segregation", error)) {
    return false;
  }
  google::protobuf::Struct scene;
  std::string ignored;
  if (fs::exists(dir / "scene.json") && ReadJsonObject(dir / "scene.json", &scene, &ignored)) {
    const auto name = scene.fields().find("name");
    if (name != scene.fields().end() && !name->second.string_value().empty()) {
      m->label = name->second.string_value();
    }
  }
  if (m->label.empty()) m->label = fs::absolute(dir).lexically_normal().filename().string();
  if (m->label.empty()) m->label = dir.string();
  m->source = dir.string();
  if (const auto run = summary.fields().find("summary");
      run != summary.fields().end() && run->second.has_struct_value()) {
    const auto& fields = run->second.struct_value().fields();
    if (const auto w = fields.find("warnings"); w != fields.end() && w->second.has_list_value()) {
      for (const auto& v : w->second.list_value().values())
        m->warnings.push_back(m->source + ": " + v.string_value());
    }
  }
  return true;
}

bool LoadParticleFile(const fs::path& file, const ParsedArgs& args, Material* m, std::string* error,
                      bool* usage) {
  analysis::Settings settings;
  if (!SettingsFromArgs(args, &settings, error)) {
    *error = file.string() + ": " + *error;
    *usage = true;
    return false;
  }
  std::vector<analysis::BedParticle> bed;
  if (!analysis::ReadBedFile(file, &bed, error)) return false;
  m->seg = analysis::Analyze(bed, settings);
  m->label = file.stem().string();
  m->source = file.string();
  return true;
}

bool WriteText(const fs::path& path, const std::string& text, std::string* error) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) {
    *error = path.string() + ": cannot write";
    return false;
  }
  return true;
}

}  // namespace

int RunReport(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  const CommandSpec spec = ReportSpec();
  ParsedArgs parsed;
  int exit = kExitOk;
  if (!ParseOrExit(args, spec, out, err, &parsed, &exit)) return exit;
  const auto labels = parsed.Has("label") ? parsed.values.at("label") : std::vector<std::string>{};
  if (labels.size() > parsed.positional.size()) {
    err << "segfill report: " << labels.size() << " labels for " << parsed.positional.size()
        << " inputs\n";
    return kExitUsage;
  }
  std::vector<Material> materials;
  for (size_t k = 0; k < parsed.positional.size(); ++k) {
    const fs::path input = parsed.positional[k];
    Material m;
    std::string error;
    bool usage = false;
    const bool ok = fs::is_directory(input) ? LoadResultDir(input, &m, &error)
                                            : LoadParticleFile(input, parsed, &m, &error, &usage);
    if (!ok) {
      err << "segfill report: " << error << "\n";
      return usage ? kExitUsage : kExitRuntime;
    }
    if (k < labels.size()) m.label = labels[k];
    materials.push_back(std::move(m));
  }
  {
    std::vector<Material> merged;
    std::string error;
    if (!MergeSameLabels(materials, &merged, &error)) {
      err << "segfill report: " << error << "\n";
      return kExitUsage;
    }
    materials = std::move(merged);
  }
  int nc = materials[0].seg.classes_size();
  for (const Material& m : materials) nc = std::min(nc, m.seg.classes_size());
  std::vector<int> classes = DefaultProfileClasses(nc);
  std::vector<std::pair<int, int>> pairs = DefaultRatioPairs(nc);
  if (parsed.Has("classes")) {
    std::vector<std::pair<int, int>> singles;
    if (!ParseIntPairs(parsed.Get("classes"), true, &singles)) {
      err << "segfill report: --classes: expected class numbers like 1,5\n";
      return kExitUsage;
    }
    classes.clear();
    for (const auto& s : singles) classes.push_back(s.first);
  }
  if (parsed.Has("pairs") && !ParseIntPairs(parsed.Get("pairs"), false, &pairs)) {
    err << "segfill report: --pairs: expected class pairs like 1-2,4-5\n";
    return kExitUsage;
  }
  for (int c : classes) {
    if (c < 1 || c > nc) {
      err << "segfill report: --classes: class " << c << " not in 1.." << nc << "\n";
      return kExitUsage;
    }
  }
  for (const auto& [i, j] : pairs) {
    if (i < 1 || j < 1 || i > nc || j > nc || i == j) {
      err << "segfill report: --pairs: " << i << "-" << j << " not two classes in 1.." << nc
          << "\n";
      return kExitUsage;
    }
  }
  const fs::path dir = parsed.Get("out", "report");
  std::error_code ec;
  fs::create_directories(dir, ec);
  const auto figures = ReportFigures(materials, classes, pairs);
  std::string error;
  for (const Figure& f : figures) {
    if (!WriteText(dir / f.file, f.svg, &error)) {
      err << "segfill report: " << error << "\n";
      return kExitRuntime;
    }
  }
  if (!WriteText(dir / "index.html", ReportHtml(materials, figures), &error)) {
    err << "segfill report: " << error << "\n";
    return kExitRuntime;
  }
  out << "wrote " << figures.size() << " figures and " << (dir / "index.html").string() << "\n";
  for (const Material& m : materials) {
    for (const std::string& w : m.warnings) err << "warning: " << m.label << ": " << w << "\n";
  }
  return kExitOk;
}

}  // namespace segfill::cli
