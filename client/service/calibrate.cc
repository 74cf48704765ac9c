// segfill calibrate: the rolling shape coefficient alpha (or the sliding
// friction) fitted to a measured angle of repose, by runs of the calibration
// heap on segfilld (docs/calibration.md). Each value runs once per seed as a
// labelled job; the daemon's cache answers a value run before, so the same
// command again resumes where it stopped. The angle is measured here, from
// each job's bed.csv (fetched into the cache of job_files.h).
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <optional>
#include <sstream>

#include "analysis/bed_readers.h"
#include "analysis/json_report.h"
#include "analysis/repose_angle.h"
#include "engine/scene_io.h"
#include "offline/calibration_figure.h"
#include "offline/calibration_search.h"
#include "service/calibration_scene.h"
#include "service/client_info.h"
#include "service/commands.h"
#include "service/connection.h"
#include "service/job_files.h"
#include "service/job_wait.h"
#include "service/present.h"
#include "service/scene_input.h"

namespace segfill::cli {
namespace {

namespace fs = std::filesystem;
using analysis::JsonNumber;
using analysis::JsonString;

const char* const kDescription =
    "Fits a material's rolling shape coefficient alpha (mu_rol = alpha w^2, s^2),\n"
    "or with --fit friction its sliding friction, to a measured angle of repose.\n"
    "The test is SCENE (default: the built-in scenes/calibration-heap.json, a heap\n"
    "poured at the middle of a slot box): its chute material's value is set, each\n"
    "value runs once per seed as a job labelled calibrate=NAME, alpha=VALUE (or\n"
    "sliding_friction=VALUE) and seed=N, and each bed's angle is measured (the top\n"
    "particle per column, a line per flank between 20 % and 80 % of the heap's\n"
    "height). A grid over --range, then secant steps inside the bracket of the\n"
    "measured angle; the value is where a least-squares line through the runs\n"
    "around the crossing meets the angle, its sd from the seeds' scatter and\n"
    "--angle-sd over the line's slope. Writes OUT/calibration.json and\n"
    "OUT/calibration.svg. The same command again reuses every finished job.\n"
    "Exit: 0 fitted, 1 not fitted (the angle is outside the range's angles, or\n"
    "does not change with the parameter) or an error, 3 a job failed.";

// Sets the chute material's alpha, or its sliding friction with itself;
// false with *error when the scene has no such material or pair.
bool SetAlpha(double value, v1::Scene* scene, std::string* error) {
  for (v1::Material& m : *scene->mutable_materials()) {
    if (m.name() != scene->chute().material()) continue;
    m.set_alpha(value);
    return true;
  }
  *error = "the scene has no material '" + scene->chute().material() + "' (chute.material)";
  return false;
}

bool SetFriction(double value, v1::Scene* scene, std::string* error) {
  const std::string& material = scene->chute().material();
  for (v1::PairProperties& pair : *scene->mutable_pairs()) {
    if (pair.material_a() != material || pair.material_b() != material) continue;
    pair.set_sliding_friction(value);
    return true;
  }
  *error = "the scene has no pair of '" + material + "' with itself (pairs[])";
  return false;
}

// What is fitted: its label, its axis, its default range and where it lives.
struct Parameter {
  std::string label;  // the job label's key
  std::string axis;   // the figure's x axis
  bool log_scale = false;
  double default_low = 0.0;
  double default_high = 0.0;
  bool (*set)(double value, v1::Scene* scene, std::string* error) = nullptr;
};

const Parameter kAlpha{"alpha", "α (s²)", true, 1e-6, 1e-4, &SetAlpha};
const Parameter kFriction{"sliding_friction", "sliding friction μ", false, 0.1, 0.7, &SetFriction};

std::string ValueLabel(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.3g", value);
  return text;
}

// One seed of one value: its job and what its bed measured.
struct Run {
  double value = 0.0;
  uint64_t seed = 0;
  v1::Job job;
  bool cached = false;
  analysis::ReposeAngle heap;
  std::string problem;  // why it has no angle
};

struct Settings {
  std::string name;
  const Parameter* parameter = &kAlpha;
  CalibrationSearch search;
  int seeds = 3;
  v1::Scene scene;
  int priority = 0;
  bool force = false;
  bool progress = false;
};

// Submits every seed of each value as one batch, waits and measures.
grpc::Status RunValues(const Connection& conn, const Settings& s, const std::vector<double>& values,
                       std::vector<Run>* runs, std::ostream& err) {
  v1::SubmitJobsRequest batch;
  std::vector<Run> added;
  for (double value : values) {
    for (int k = 0; k < s.seeds; ++k) {
      Run& run = added.emplace_back();
      run.value = value;
      run.seed = std::max<uint64_t>(s.scene.numerics().seed(), 1) + k;
      v1::SubmitJobRequest& r = *batch.add_jobs();
      *r.mutable_scene() = s.scene;
      std::string error;
      (void)s.parameter->set(value, r.mutable_scene(), &error);  // checked up front
      r.mutable_scene()->mutable_numerics()->set_seed(run.seed);
      *r.mutable_client() = ThisClient();
      r.set_name(s.name + "[" + s.parameter->label + "=" + ValueLabel(value) +
                 ",seed=" + std::to_string(run.seed) + "]");
      (*r.mutable_labels())["calibrate"] = s.name;
      (*r.mutable_labels())[s.parameter->label] = ValueLabel(value);
      (*r.mutable_labels())["seed"] = std::to_string(run.seed);
      r.set_priority(s.priority);
      r.set_force(s.force);
    }
  }
  v1::SubmitJobsResponse submitted;
  {
    grpc::ClientContext ctx;
    conn.Prepare(&ctx, 120);
    if (grpc::Status st = conn.stub()->SubmitJobs(&ctx, batch, &submitted); !st.ok()) return st;
  }
  std::vector<v1::Job> jobs;
  for (const auto& r : submitted.jobs()) jobs.push_back(r.job());
  const std::string what = "calibrate " + s.name + ": " + std::to_string(values.size()) +
                           (values.size() == 1 ? " value x " : " values x ") +
                           std::to_string(s.seeds) + " seeds";
  if (grpc::Status st = WaitForJobs(conn, &jobs, what, s.progress, err); !st.ok()) return st;
  for (size_t k = 0; k < added.size(); ++k) {
    Run& run = added[k];
    run.job = jobs[k];
    run.cached = submitted.jobs(static_cast<int>(k)).cached() ||
                 submitted.jobs(static_cast<int>(k)).duplicate_request();
    if (run.job.state() != v1::JOB_STATE_COMPLETED) {
      run.problem = "job " + std::to_string(run.job.id()) + " " + StateText(run.job.state());
      if (run.job.has_error()) run.problem += ": " + run.job.error().message();
      continue;
    }
    fs::path dir;
    std::string error;
    if (grpc::Status st = FetchResultFiles(conn, run.job.id(), &dir, &error); !st.ok()) return st;
    std::vector<analysis::BedParticle> bed;
    if (error.empty()) (void)analysis::ReadBedFile(dir / "bed.csv", &bed, &error);
    if (!error.empty()) {
      run.problem = error;
      continue;
    }
    analysis::ReposeSettings measure;
    measure.x_max = s.scene.container().width();
    run.heap = analysis::MeasureReposeAngle(bed, measure);
    if (!run.heap.ok) run.problem = "job " + std::to_string(run.job.id()) + ": " + run.heap.reason;
  }
  runs->insert(runs->end(), added.begin(), added.end());
  return grpc::Status::OK;
}

// The values run so far, sorted, each with its seeds' angles.
std::vector<CalibrationPoint> Points(const std::vector<Run>& runs) {
  std::vector<CalibrationPoint> points;
  for (const Run& run : runs) {
    auto it = std::find_if(points.begin(), points.end(),
                           [&](const CalibrationPoint& p) { return p.value == run.value; });
    if (it == points.end()) it = points.insert(points.end(), {run.value, {}});
    if (run.heap.ok) it->angles_deg.push_back(run.heap.angle_deg);
  }
  std::sort(points.begin(), points.end(),
            [](const CalibrationPoint& a, const CalibrationPoint& b) { return a.value < b.value; });
  return points;
}

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

// "per decade" on a log scale, else per unit of the parameter
std::string PerCoordinate(const Settings& s) {
  return s.search.log_scale ? "° per decade" : "° per unit";
}

void PrintTable(const Settings& s, const std::vector<Run>& runs, std::ostream& out) {
  out << "calibrate " << s.name << ": " << s.parameter->label << " in [" << ValueLabel(s.search.low)
      << ", " << ValueLabel(s.search.high) << "]" << (s.search.log_scale ? " (log scale)" : "")
      << ", seeds per value " << s.seeds << ", measured " << Fixed(s.search.target_deg, 2) << " ± "
      << Fixed(s.search.target_sd_deg, 2) << "°\n";
  out << std::left << std::setw(12) << s.parameter->label << std::setw(9) << "mean" << std::setw(8)
      << "sd"
      << "angle by seed (job), degrees\n";
  for (const CalibrationPoint& p : Points(runs)) {
    out << std::setw(12) << ValueLabel(p.value) << std::setw(9)
        << (p.angles_deg.empty() ? "-" : Fixed(p.Mean(), 2)) << std::setw(8)
        << (p.angles_deg.size() > 1 ? Fixed(p.Sd(), 2) : "-");
    for (const Run& run : runs) {
      if (run.value != p.value) continue;
      out << " " << (run.heap.ok ? Fixed(run.heap.angle_deg, 2) : "-") << " (" << run.job.id()
          << ")";
    }
    out << "\n";
  }
}

void PrintFit(const Settings& s, const CalibrationFit& fit, std::ostream& out) {
  if (fit.status == FitStatus::kOutsideRange) {
    out << s.parameter->label << ": not fitted: " << fit.note << "\n";
    return;
  }
  out << s.parameter->label << " = " << ValueLabel(fit.value)
      << "  (1 sd: " << ValueLabel(fit.value_low) << " – " << ValueLabel(fit.value_high);
  if (s.search.log_scale) {
    out << "; log10 " << s.parameter->label << " = " << Fixed(fit.coordinate, 3) << " ± "
        << Fixed(fit.coordinate_sd, 3);
  }
  out << ")" << (fit.status == FitStatus::kFitted ? "" : "  NOT RESOLVED") << "\n";
  out << "  slope " << Fixed(fit.line.slope, 2) << " ± " << Fixed(fit.line.slope_se, 2)
      << PerCoordinate(s) << " over " << ValueLabel(s.search.Value(fit.line_from)) << " – "
      << ValueLabel(s.search.Value(fit.line_to)) << " (" << fit.runs
      << " runs); one heap's scatter " << Fixed(fit.line.residual_sd, 2)
      << "° = " << std::setprecision(3) << fit.seed_spread_coordinate
      << (s.search.log_scale ? " decades" : "") << "\n";
  if (!fit.note.empty()) out << "  " << fit.note << "\n";
}

std::string RecordJson(const Settings& s, const std::vector<Run>& runs, const CalibrationFit& fit) {
  std::string j = "{\"name\":" + JsonString(s.name) + ",\"scene\":" + JsonString(s.scene.name()) +
                  ",\"material\":" + JsonString(s.scene.chute().material()) +
                  ",\"parameter\":" + JsonString(s.parameter->label) +
                  ",\"scale\":" + JsonString(s.search.log_scale ? "log" : "linear") +
                  ",\"range\":[" + JsonNumber(s.search.low) + "," + JsonNumber(s.search.high) +
                  "],\"seeds\":" + std::to_string(s.seeds) +
                  ",\"measured_angle_deg\":" + JsonNumber(s.search.target_deg) +
                  ",\"measured_angle_sd_deg\":" + JsonNumber(s.search.target_sd_deg) +
                  ",\"points\":[";
  bool first_point = true;
  for (const CalibrationPoint& p : Points(runs)) {
    j += std::string(first_point ? "" : ",") + "{\"value\":" + JsonNumber(p.value) +
         ",\"mean_deg\":" + (p.angles_deg.empty() ? "null" : JsonNumber(p.Mean())) +
         ",\"sd_deg\":" + (p.angles_deg.size() > 1 ? JsonNumber(p.Sd()) : "null") + ",\"runs\":[";
    first_point = false;
    bool first_run = true;
    for (const Run& r : runs) {
      if (r.value != p.value) continue;
      j += std::string(first_run ? "" : ",") + "{\"job_id\":" + std::to_string(r.job.id()) +
           ",\"seed\":" + std::to_string(r.seed) + ",\"cached\":" + (r.cached ? "true" : "false") +
           ",\"state\":" + JsonString(StateText(r.job.state()));
      first_run = false;
      if (r.heap.ok) {
        j += ",\"angle_deg\":" + JsonNumber(r.heap.angle_deg) +
             ",\"heap\":" + analysis::ReposeAngleJson(r.heap);
      } else {
        j += ",\"problem\":" + JsonString(r.problem);
      }
      j += "}";
    }
    j += "]}";
  }
  j += "],\"fit\":{\"status\":" + JsonString(FitStatusText(fit.status)) +
       ",\"note\":" + JsonString(fit.note) + ",\"value\":" + JsonNumber(fit.value) +
       ",\"value_low\":" + JsonNumber(fit.value_low) +
       ",\"value_high\":" + JsonNumber(fit.value_high) +
       ",\"coordinate\":" + JsonNumber(fit.coordinate) +
       ",\"coordinate_sd\":" + JsonNumber(fit.coordinate_sd) +
       ",\"slope_deg_per_coordinate\":" + JsonNumber(fit.line.slope) +
       ",\"slope_se\":" + JsonNumber(fit.line.slope_se) +
       ",\"residual_sd_deg\":" + JsonNumber(fit.line.residual_sd) +
       ",\"seed_spread_coordinate\":" + JsonNumber(fit.seed_spread_coordinate) +
       ",\"line_from\":" + JsonNumber(s.search.Value(fit.line_from)) +
       ",\"line_to\":" + JsonNumber(s.search.Value(fit.line_to)) +
       ",\"runs\":" + std::to_string(fit.runs) + "}}";
  return j;
}

bool WriteText(const fs::path& path, const std::string& text, std::string* error) {
  std::ofstream file(path, std::ios::trunc);
  file << text;
  if (!file) *error = "cannot write " + path.string() + ": " + std::strerror(errno);
  return static_cast<bool>(file);
}

// The options into *s; false after printing a usage error.
bool ReadSettings(const ParsedArgs& parsed, Settings* s, std::ostream& err) {
  auto fail = [&](const std::string& message) {
    err << "segfill calibrate: " << message << "\n";
    return false;
  };
  std::string error;
  if (parsed.positional.empty()) {
    if (!ParseSceneJson(kCalibrationSceneJson, &s->scene, &error)) return fail(error);
  } else if (!LoadSceneForSubmit(parsed.positional[0], &s->scene, &error)) {
    return fail(error);
  }
  if (!s->scene.has_chute() || !s->scene.has_container()) {
    return fail("the test pours a chute into a container: the scene needs both");
  }
  const std::string fit = parsed.Get("fit", "alpha");
  if (fit != "alpha" && fit != "friction") return fail("--fit is alpha or friction");
  s->parameter = fit == "alpha" ? &kAlpha : &kFriction;
  if (v1::Scene probe = s->scene; !s->parameter->set(0.0, &probe, &error)) {
    return fail(error);
  }
  if (!parsed.Has("angle")) return fail("--angle DEG, the measured angle of repose, is required");
  std::vector<double> numbers;
  if (!ParseDoubleList(parsed.Get("angle"), &numbers) || numbers.size() != 1 ||
      !(numbers[0] > 0 && numbers[0] < 90)) {
    return fail("--angle must be one number of degrees in (0, 90)");
  }
  s->search.target_deg = numbers[0];
  if (parsed.Has("angle-sd") && (!ParseDoubleList(parsed.Get("angle-sd"), &numbers) ||
                                 numbers.size() != 1 || !(numbers[0] >= 0))) {
    return fail("--angle-sd must be one number of degrees >= 0");
  }
  s->search.target_sd_deg = parsed.Has("angle-sd") ? numbers[0] : 0.0;
  s->search.log_scale = s->parameter->log_scale;
  s->search.low = s->parameter->default_low;
  s->search.high = s->parameter->default_high;
  if (parsed.Has("range")) {
    if (!ParseDoubleList(parsed.Get("range"), &numbers) || numbers.size() != 2 ||
        !(numbers[0] < numbers[1]) || !(numbers[0] >= 0) ||
        (s->search.log_scale && !(numbers[0] > 0))) {
      return fail(std::string("--range must be LOW,HIGH with LOW < HIGH") +
                  (s->search.log_scale ? " and LOW > 0 (alpha is searched in log10)" : ""));
    }
    s->search.low = numbers[0];
    s->search.high = numbers[1];
  }
  const auto count = [&](const char* option, int fallback, int minimum, int* out) {
    *out = fallback;
    if (!parsed.Has(option)) return true;
    return ParseInt(parsed.Get(option), out) && *out >= minimum;
  };
  if (!count("points", 5, 2, &s->search.grid_points)) return fail("--points must be >= 2");
  if (!count("refine", 3, 0, &s->search.refinements)) return fail("--refine must be >= 0");
  if (!count("seeds", 3, 1, &s->seeds)) return fail("--seeds must be >= 1");
  if (parsed.Has("priority") && !ParseInt(parsed.Get("priority"), &s->priority)) {
    return fail("--priority must be an integer");
  }
  s->name = parsed.Get("name", s->scene.name().empty() ? "calibration" : s->scene.name());
  s->force = parsed.Has("force");
  s->progress = isatty(STDERR_FILENO) && !parsed.Has("json");
  return true;
}

}  // namespace

int RunCalibrate(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  CommandSpec spec{
      "calibrate",
      "[SCENE.json] --angle DEG [options]",
      kDescription,
      {{"angle", "DEG", "the measured angle of repose (required)"},
       {"angle-sd", "DEG", "its standard deviation (default 0)"},
       {"fit", "alpha|friction",
        "the chute material's alpha (default) or its sliding friction with itself"},
       {"range", "LOW,HIGH", "values searched (default alpha 1e-6,1e-4; friction 0.1,0.7)"},
       {"points", "N", "values of the first grid (default 5)"},
       {"refine", "N", "secant steps after the grid, at most (default 3)"},
       {"seeds", "N", "runs per value, seeds from the scene's (default 3)"},
       {"name", "NAME", "the calibrate label and the record's name (default: the scene's)"},
       {"out", "DIR", "where calibration.json and .svg go (default calibration-NAME)"},
       {"json", "", "print the record (calibration.json) instead of the table"},
       {"force", "", "run even scenes computed before"},
       {"priority", "P", "priority of every job (default 0)"}},
      0,
      1};
  spec = WithConnection(spec);
  ParsedArgs parsed;
  int exit = kExitOk;
  if (!ParseOrExit(args, spec, out, err, &parsed, &exit)) return exit;
  Settings s;
  if (!ReadSettings(parsed, &s, err)) return kExitUsage;
  Connection conn;
  if (const int code = conn.Connect(parsed, "calibrate", err); code != kExitOk) return code;

  std::vector<Run> runs;
  if (grpc::Status st = RunValues(conn, s, GridValues(s.search), &runs, err); !st.ok()) {
    return ReportRpcError(conn, st, err);
  }
  for (int k = 0; k < s.search.refinements; ++k) {
    const auto next = NextValue(Points(runs), s.search);
    if (!next) break;
    if (grpc::Status st = RunValues(conn, s, {*next}, &runs, err); !st.ok()) {
      return ReportRpcError(conn, st, err);
    }
  }
  const std::vector<CalibrationPoint> points = Points(runs);
  const CalibrationFit fit = FitCalibration(points, s.search);

  const fs::path dir = parsed.Get("out", "calibration-" + s.name);
  std::error_code ec;
  fs::create_directories(dir, ec);
  std::string error;
  const std::string record = RecordJson(s, runs, fit);
  if (!WriteText(dir / "calibration.json", record + "\n", &error) ||
      !WriteText(dir / "calibration.svg",
                 CalibrationSvg(s.name, s.parameter->axis, s.search, points, fit), &error)) {
    err << "segfill calibrate: " << error << "\n";
    return kExitRuntime;
  }
  if (parsed.Has("json")) {
    out << record << "\n";
  } else {
    PrintTable(s, runs, out);
    PrintFit(s, fit, out);
    const auto cached =
        std::count_if(runs.begin(), runs.end(), [](const Run& r) { return r.cached; });
    out << runs.size() << " runs (" << cached << " from the cache); wrote "
        << (dir / "calibration.json").string() << ", " << (dir / "calibration.svg").string()
        << "\n";
  }
  for (const Run& run : runs) {
    if (!run.problem.empty()) err << "segfill calibrate: " << run.problem << "\n";
  }
  if (fit.status != FitStatus::kFitted) {
    err << "segfill calibrate: " << s.parameter->label << " not fitted: " << fit.note << "\n";
  }
  const bool failed = std::any_of(runs.begin(), runs.end(), [](const Run& r) {
    return r.job.state() != v1::JOB_STATE_COMPLETED;
  });
  if (failed) return kExitJobFailed;
  return fit.status == FitStatus::kFitted ? kExitOk : kExitRuntime;
}

}  // namespace segfill::cli
