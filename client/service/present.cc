#include "service/present.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <map>
#include <sstream>

#include "engine/step.h"

namespace segfill::cli {
namespace {

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

std::string Duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  if (s < 60) return std::to_string(s) + " s";
  if (s < 3600) return std::to_string(s / 60) + " min " + std::to_string(s % 60) + " s";
  return std::to_string(s / 3600) + " h " + std::to_string(s / 60 % 60) + " min";
}

std::string Bar(double fraction) {
  constexpr int kWidth = 30;
  const int full = std::clamp(static_cast<int>(fraction * kWidth + 0.5), 0, kWidth);
  std::string bar(kWidth + 2, '.');
  bar.front() = '[';
  bar.back() = ']';
  std::fill_n(bar.begin() + 1, full, '#');
  return bar;
}

// "  (12 particles: low count)" for a flagged class
std::string LowCountNote(const v1::SizeClass& k) {
  return k.low_count() ? "  (" + std::to_string(k.count()) + " particles: low count)" : "";
}

}  // namespace

std::string ProgressText(const v1::JobProgress& p) {
  std::ostringstream s;
  s << Fixed(100.0 * p.fraction(), 1) << " %";
  if (!p.phase().empty()) s << "  " << p.phase();
  s << "  t = " << Fixed(p.simulated_time(), 4) << " s";
  if (p.particles_total() > 0) {
    s << "  " << p.particles_released() << "/" << p.particles_total() << " released";
  }
  if (p.steps_per_second() > 0) s << "  " << Fixed(p.steps_per_second(), 0) << " steps/s";
  // an unknown time left (0 or less, or past the estimate) is not shown as "0 s"
  if (p.eta_seconds() >= 0.5 && std::isfinite(p.eta_seconds()) && p.fraction() < 1.0) {
    s << "  ~" << Duration(p.eta_seconds()) << " left";
  }
  return s.str();
}

std::string StateText(v1::JobState state) {
  if (state == v1::JOB_STATE_UNSPECIFIED || !v1::JobState_IsValid(state)) return "unknown";
  std::string name = v1::JobState_Name(state).substr(std::string_view("JOB_STATE_").size());
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return name;
}

bool IsFinalState(v1::JobState state) {
  return state == v1::JOB_STATE_COMPLETED || state == v1::JOB_STATE_FAILED ||
         state == v1::JOB_STATE_CANCELLED;
}

int ExitForState(v1::JobState state) {
  if (state == v1::JOB_STATE_COMPLETED) return kExitOk;
  if (state == v1::JOB_STATE_UNSPECIFIED) return kExitRuntime;
  return kExitJobFailed;
}

void PrintJobLine(const v1::Job& job, std::ostream& out) {
  out << "job " << job.id() << " " << StateText(job.state()) << "  " << job.name() << "\n";
}

void PrintJobDetails(const v1::Job& job, std::ostream& out) {
  out << "job:        " << job.id() << "\n"
      << "name:       " << job.name() << "\n"
      << "state:      " << StateText(job.state()) << "\n"
      << "owner:      " << job.owner() << "\n"
      << "priority:   " << job.priority() << "\n";
  for (const auto& [key, value] : job.labels())
    out << "label:      " << key << "=" << value << "\n";
  if (!job.note().empty()) out << "note:       " << job.note() << "\n";
  if (job.result_job_id() > 0) {
    out << "result of:  job " << job.result_job_id() << " (an identical scene)\n";
  }
  if (job.has_client()) {
    const v1::ClientInfo& c = job.client();
    std::string who = c.os_user();
    if (!c.host().empty()) who += (who.empty() ? "" : "@") + c.host();
    if (!c.version().empty()) who += (who.empty() ? "" : ", ") + c.version();
    if (!who.empty()) out << "client:     " << who << "\n";
    if (!c.command_line().empty()) out << "command:    " << c.command_line() << "\n";
  }
  out << "progress:   " << ProgressText(job.progress()) << "\n"
      << "attempts:   " << job.attempts() << "\n"
      << "scene:      " << job.scene_sha256() << "\n"
      << "engine:     " << job.engine_version() << "\n";
  if (job.has_provenance()) {
    const v1::Provenance& p = job.provenance();
    if (!p.engine_commit().empty() || !p.host().empty()) {
      out << "ran:        " << (p.host().empty() ? "" : "on " + p.host())
          << (p.engine_commit().empty()
                  ? ""
                  : (p.host().empty() ? "" : ", ") + std::string("commit ") + p.engine_commit())
          << "\n";
    }
    if (p.parent_job_id() > 0) out << "bed from:   job " << p.parent_job_id() << "\n";
  }
  if (job.state() == v1::JOB_STATE_FAILED) {
    const v1::RunError& e = job.error();
    out << "error:      " << e.code() << ": " << e.message() << "\n";
    if (e.step() > 0) out << "  at step " << e.step();
    if (e.particle() >= 0 && !e.quantity().empty()) {
      out << " particle " << e.particle() << " (" << e.quantity() << ")";
    }
    if (e.step() > 0) out << "\n";
  }
}

void PrintResult(const v1::Result& result, std::ostream& out) {
  const v1::RunSummary& s = result.summary();
  const v1::Segregation& g = result.segregation();
  out << "job " << result.job_id() << ": " << s.particles() << " particles, " << s.steps()
      << " steps of " << s.time_step() << " s, " << Fixed(s.simulated_time(), 4)
      << " s simulated in " << Fixed(s.wall_time(), 1) << " s (" << s.end_reason() << ")\n";
  out << "largest overlap " << Fixed(100.0 * s.max_overlap_ratio(), 2)
      << " % of the smaller diameter\n";
  if (const std::string warning = OverlapWarning(s.max_overlap_ratio()); !warning.empty())
    out << warning << "\n";
  if (s.has_time_step_report()) {
    const v1::TimeStepReport& t = s.time_step_report();
    out << "time step:  " << t.time_step() << " s ("
        << (t.binding() == "scene" ? std::string("numerics.time_step")
                                   : t.binding() + " limit binds")
        << "; " << Fixed(t.steps_per_collision(), 1) << " steps per collision at "
        << t.impact_speed() << " m/s)\n";
  }
  for (const std::string& warning : s.warnings()) out << "warning: " << warning << "\n";
  out << "bed: " << result.bed_file() << " (" << result.bed_particles() << " particles)\n";
  if (result.run_job_id() != 0 && result.run_job_id() != result.job_id())
    out << "run:  job " << result.run_job_id() << " (an identical scene)\n";
  if (result.artifacts_size() > 0) {
    // what the run kept, by kind: segfill fetch JOB gets them
    std::map<std::string, std::pair<int, int64_t>> kinds;
    for (const v1::Artifact& a : result.artifacts()) {
      auto& [n, bytes] = kinds[a.kind()];
      ++n;
      bytes += a.size_bytes();
    }
    out << "files:";
    const char* sep = " ";
    for (const auto& [kind, nb] : kinds) {
      const double b = static_cast<double>(nb.second);
      out << sep << nb.first << " " << kind << " ("
          << (b < 1024      ? Fixed(b, 0) + " B"
              : b < 1048576 ? Fixed(b / 1024, 1) + " KiB"
                            : Fixed(b / 1048576, 1) + " MiB")
          << ")";
      sep = ", ";
    }
    out << "  (segfill fetch " << result.job_id() << ")\n";
  }
  out << "\n";
  out << "class  d [mm]          count    I_seg [%]\n";
  for (int c = 0; c < g.classes_size(); ++c) {
    const v1::SizeClass& k = g.classes(c);
    std::ostringstream range;
    range << Fixed(k.d_low() * 1e3, 2) << "-" << Fixed(k.d_high() * 1e3, 2);
    out << "Dp" << std::left << std::setw(4) << c + 1 << std::setw(14) << range.str() << std::right
        << std::setw(7) << k.count() << "  " << std::setw(11)
        << (k.has_segregation_index() ? Fixed(k.segregation_index(), 3) : "-") << LowCountNote(k)
        << "\n";
  }
  if (g.min_class_count() > 0 &&
      std::any_of(g.classes().begin(), g.classes().end(),
                  [](const v1::SizeClass& k) { return k.low_count(); })) {
    out << "low count: fewer than " << g.min_class_count()
        << " particles; I_seg and a_ij of such a class are noise\n";
  }
  if (g.percolation_size() > 0) {
    out << "\npercolation            a      points\n";
    for (const auto& p : g.percolation()) {
      out << std::left << std::setw(16) << PercolationKey(p) << std::right << std::setw(9)
          << (p.has_a() ? Fixed(p.a(), 4) : "-") << std::setw(8) << p.points();
      if (!p.has_a() && !p.reason().empty()) out << "  " << p.reason();
      if (p.low_count()) out << "  (low count)";
      out << "\n";
    }
  }
}

void PrintResultCsv(const v1::Result& result, std::ostream& out) {
  out << "key,quantity,i,j,first,last,d_low,d_high,count,low_count,value\n";
  for (int c = 0; c < result.segregation().classes_size(); ++c) {
    const auto& k = result.segregation().classes(c);
    out << SegregationKey(c + 1) << ",I_seg," << c + 1 << ",,,," << CsvNumber(k.d_low()) << ","
        << CsvNumber(k.d_high()) << "," << k.count() << "," << (k.low_count() ? "true" : "false")
        << "," << (k.has_segregation_index() ? CsvNumber(k.segregation_index()) : "") << "\n";
  }
  for (const auto& p : result.segregation().percolation()) {
    out << "\"" << PercolationKey(p) << "\",a," << p.i() << "," << p.j() << "," << p.first() << ","
        << p.last() << ",,," << p.points() << "," << (p.low_count() ? "true" : "false") << ","
        << (p.has_a() ? CsvNumber(p.a()) : "") << "\n";
  }
}

v1::JobState WatchUntilDone(const Connection& conn, int64_t job_id, bool quiet, std::ostream& out,
                            std::ostream& err) {
  const bool tty = !quiet && isatty(STDERR_FILENO);
  grpc::ClientContext ctx;
  conn.Prepare(&ctx, 0);
  v1::WatchJobRequest request;
  request.set_job_id(job_id);
  auto reader = conn.stub()->WatchJob(&ctx, request);
  v1::JobProgress p;
  v1::JobState last_state = v1::JOB_STATE_UNSPECIFIED;
  while (reader->Read(&p)) {
    last_state = p.state();
    if (quiet) continue;
    if (tty) {
      err << "\r\033[Kjob " << job_id << " " << StateText(p.state()) << " " << Bar(p.fraction())
          << " " << ProgressText(p) << std::flush;
    } else if (!IsFinalState(p.state())) {
      err << "job " << job_id << " " << StateText(p.state()) << " " << ProgressText(p) << "\n";
    }
  }
  if (tty) err << "\n";
  const grpc::Status status = reader->Finish();
  if (!status.ok()) {
    ReportRpcError(conn, status, err);
    return v1::JOB_STATE_UNSPECIFIED;
  }
  if (!quiet) out << "job " << job_id << " " << StateText(last_state) << "\n";
  return last_state;
}

}  // namespace segfill::cli
