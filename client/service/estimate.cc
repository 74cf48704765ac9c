// segfill estimate: what a scene would cost on segfilld's workers, and the
// accuracy its preset was measured to give (docs/accuracy-cost.md).
#include <cstdio>
#include <iostream>

#include "engine/step.h"
#include "service/commands.h"
#include "service/connection.h"
#include "service/present.h"
#include "service/scene_input.h"

namespace segfill::cli {
namespace {

CommandSpec EstimateSpec() {
  CommandSpec spec{"estimate",
                   "SCENE.json... [--json]",
                   "Asks segfilld what each scene would cost: time step, steps, particle-steps\n"
                   "and wall time on its workers (from the throughput of past jobs there, or\n"
                   "its start calibration), and the accuracy of the scene's preset from the\n"
                   "accuracy/cost study. Queues nothing.",
                   {{"json", "", "one JSON object per scene and line (JSON Lines)"}},
                   1,
                   -1};
  return WithConnection(spec);
}

std::string Duration(double s) {
  char buf[64];
  if (s <= 0) return "unknown (no past job and no calibration yet)";
  if (s < 120) {
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  } else if (s < 7200) {
    std::snprintf(buf, sizeof buf, "%.1f min", s / 60);
  } else {
    std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  }
  return buf;
}

}  // namespace

void PrintEstimate(const v1::JobEstimate& e, std::ostream& out) {
  char line[256];
  std::snprintf(line, sizeof line,
                "  particles %lld, dt %.3g s, simulated %.2f s%s (feed %.2f s)\n",
                static_cast<long long>(e.particles()), e.time_step(), e.simulated_time(),
                e.ends_at_max_time() ? " (max_time)" : "", e.feed_time());
  out << line;
  std::snprintf(line, sizeof line, "  steps %lld, particle-steps %.3g\n",
                static_cast<long long>(e.steps()), e.particle_steps());
  out << line;
  out << "  wall time " << Duration(e.wall_seconds());
  if (e.particle_steps_per_second() > 0) {
    std::snprintf(line, sizeof line, " at %.3g particle-steps/s on %d thread(s) (%s)",
                  e.particle_steps_per_second(), e.threads(), e.throughput_source().c_str());
    out << line;
  }
  out << "\n";
  if (!e.throughput_note().empty()) out << "  note: " << e.throughput_note() << "\n";
  const std::string preset = EnumWord(v1::Accuracy_descriptor()->FindValueByNumber(e.accuracy()));
  std::snprintf(line, sizeof line, "  accuracy %s: rayleigh_fraction %g, stiffness_scale %g\n",
                preset.c_str(), e.rayleigh_fraction(), e.stiffness_scale());
  out << line;
  if (e.accuracy_measured()) {
    std::snprintf(line, sizeof line,
                  "  expected: mean |dI_seg| %.2f pp, mean |da| %.3f from the finest run "
                  "(seed noise: I_seg %.2f pp, a %.3f); overlaps up to %.0f %% of d\n",
                  e.expected_iseg_deviation(), e.expected_a_deviation(), e.iseg_seed_noise(),
                  e.a_seed_noise(), 100 * e.expected_max_overlap_ratio());
    out << line;
  }
  if (!e.accuracy_note().empty()) out << "  " << e.accuracy_note() << "\n";
  if (e.impact_overlap_ratio() > 0) {
    std::snprintf(line, sizeof line,
                  "  design impact: the smallest sphere at %.2g m/s overlaps %.1f %% of its "
                  "diameter (undamped Hertz); beyond %.0f %% a contact is out of the Hertz "
                  "range (the run goes on and says so), beyond %.0f %% the run stops\n",
                  e.max_impact_speed(), 100 * e.impact_overlap_ratio(), 100 * kHertzRangeRatio,
                  100 * kOverlapAbortRatio);
    out << line;
  }
  for (const std::string& warning : e.warnings()) out << "  warning: " << warning << "\n";
}

int RunEstimate(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  ParsedArgs parsed;
  int exit = kExitOk;
  if (!ParseOrExit(args, EstimateSpec(), out, err, &parsed, &exit)) return exit;
  std::vector<v1::EstimateJobRequest> requests(parsed.positional.size());
  for (size_t k = 0; k < requests.size(); ++k) {
    std::string error;
    if (!LoadSceneForSubmit(parsed.positional[k], requests[k].mutable_scene(), &error)) {
      err << "segfill estimate: " << error << "\n";
      return kExitUsage;
    }
  }
  Connection conn;
  if (const int code = conn.Connect(parsed, "estimate", err); code != kExitOk) return code;
  for (size_t k = 0; k < requests.size(); ++k) {
    const std::string& path = parsed.positional[k];
    const v1::EstimateJobRequest& req = requests[k];
    grpc::ClientContext ctx;
    conn.Prepare(&ctx, 120.0);
    v1::JobEstimate estimate;
    if (grpc::Status s = conn.stub()->EstimateJob(&ctx, req, &estimate); !s.ok()) {
      return ReportRpcError(conn, s, err);
    }
    if (parsed.Has("json")) {  // JSON Lines: the scene file, then the estimate's fields
      const std::string json = ToJson(estimate);
      out << "{\"scene\":" << analysis::JsonString(path) << (json.size() > 2 ? "," : "")
          << json.substr(1) << "\n";
    } else {
      out << path << ":\n";
      PrintEstimate(estimate, out);
    }
  }
  return kExitOk;
}

}  // namespace segfill::cli
