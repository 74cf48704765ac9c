#include "admission.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "model.h"
#include "size_distribution.h"
#include "trace.h"

namespace segfill {

namespace {

constexpr double kMiB = 1024.0 * 1024.0;
// A process's own footprint before any particle: binary, libraries, stacks
// of the OpenMP team (bytes).
constexpr double kBaseMemory = 64.0 * kMiB;
// Bytes per particle of the largest file a run writes: a checkpoint holds
// the state and the contact history, bed.csv about 200 B per row.
constexpr double kFileBytesPerParticle = 1024.0;
constexpr double kFileBytesBase = 1.0 * kMiB;
// the paper's figures the daemon draws of a completed job, and their page
constexpr double kFigureFiles = 10.0;
// A row of traces.csv at most: 24 numbers of up to 24 characters, the step,
// ids and a wall label (engine/trace.cc).
constexpr double kTraceRowBytes = 768.0;
// Contacts a particle touches at once at most, for the traces' bound: a
// sphere among equal spheres touches 12.
constexpr double kTracedContactsPerParticle = 12.0;

std::string Number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

std::string Count(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", v);
  return text;
}

std::string Bytes(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g GiB", v / (1024.0 * kMiB));
  return text;
}

// The field a user changes to feed fewer particles.
std::string ParticleField(const v1::Scene& scene) {
  if (!scene.has_chute()) return "particles";
  return scene.chute().particle_count() > 0 ? "chute.particle_count" : "chute";
}

int AnalysisClasses(const v1::Scene& scene) {
  const int edges = scene.analysis().class_edges_size();
  return edges >= 2 ? edges - 1 : 5;
}

// An upper bound of the contacts output.traces has at any step: a pair is
// one, a wall as many as its planes (any_wall every plane), the first N
// contacts N, never more than its particle touches at once.
double TracedContactsAtOnce(const Model& model) {
  double contacts = 0.0;
  const auto walls = static_cast<double>(model.walls.size());
  for (const v1::TracedContact& t : model.scene.output().traces()) {
    double each = static_cast<double>(t.first_contacts());
    if (t.has_other_particle()) each = 1.0;
    if (t.has_wall()) each = static_cast<double>(PlanesOfSceneWall(model, t.wall()).size());
    if (t.has_any_wall()) each = walls;
    contacts += std::min(each, kTracedContactsPerParticle);
  }
  return contacts;
}

}  // namespace

AdmissionLimits RunCommandLimits() {
  AdmissionLimits l;
  l.max_particles = 20'000'000;
  l.max_simulated_time = 1e5;
  l.max_steps = 20'000'000'000;
  l.max_particle_steps = 1e15;
  l.max_memory_bytes = int64_t{256} << 30;
  l.max_output_files = 100'000;
  l.max_output_bytes = int64_t{1} << 40;
  return l;
}

double EstimateParticleCount(const v1::Scene& scene) {
  double n = scene.particles_size();
  if (!scene.has_chute()) return n;
  const v1::Chute& c = scene.chute();
  if (c.particle_count() > 0) return n + static_cast<double>(c.particle_count());
  const auto& sd = c.size_distribution();
  const double depth = c.depth() > 0 ? c.depth() : scene.container().depth();
  const double volume =
      MeanSphereVolume({sd.geometric_mean(), sd.geometric_std(), sd.d_min(), sd.d_max()});
  if (!(volume > 0.0)) return n;
  return n + c.width() * depth * c.height() * c.packing_fraction() / volume;
}

bool AdmitScene(const v1::Scene& scene, const std::filesystem::path& scene_dir,
                const AdmissionLimits& limits, ResourceNeeds* needs,
                std::vector<SceneIssue>* issues) {
  *issues = ValidateScene(scene);
  if (!issues->empty()) return false;
  auto refuse = [&](const std::string& field, const std::string& reason) {
    issues->push_back({field, reason});
  };
  // before compiling: drawing the diameters of a huge chute would exhaust memory
  // (a guard with a margin: the count of the drawn diameters decides below)
  const double expected_particles = EstimateParticleCount(scene);
  if (!(expected_particles <= 1.5 * static_cast<double>(limits.max_particles) + 100.0)) {
    refuse(ParticleField(scene), "about " + Count(expected_particles) +
                                     " particles exceed the limit of " +
                                     std::to_string(limits.max_particles));
    return false;
  }
  Model model;
  if (!CompileModel(scene, scene_dir, &model, issues, CompileOptions{.pack_chute = false}))
    return false;
  const Numerics& n = model.numerics;
  if (!(n.time_step > 0.0) || !std::isfinite(n.time_step)) {
    refuse("numerics.time_step",
           "the time step resolves to " + Number(n.time_step) + " s (Rayleigh time " +
               Number(n.rayleigh_time) + " s, stability bound " + Number(n.stability_bound) +
               " s): the scene's gravity, stiffness, density or restitution tolerance leave no "
               "finite step");
    return false;
  }
  ResourceNeeds out;
  RunEstimate& e = out.estimate;
  e = EstimateModelRun(scene, model);
  if (e.particles > limits.max_particles) {
    refuse(ParticleField(scene), std::to_string(e.particles) + " particles exceed the limit of " +
                                     std::to_string(limits.max_particles));
  }
  const double max_time = scene.numerics().end().max_time();
  if (max_time > limits.max_simulated_time) {
    refuse("numerics.end.max_time", Number(max_time) + " s exceeds the limit of " +
                                        Number(limits.max_simulated_time) + " s of simulated time");
  } else if (model.feeder.active && !(max_time > 0.0) &&
             !(e.feed_time <= limits.max_simulated_time)) {
    refuse("chute.feed_velocity", "the feed takes " + Number(e.feed_time) +
                                      " s (chute height / feed velocity), above the limit of " +
                                      Number(limits.max_simulated_time) + " s of simulated time");
  } else if (!(e.simulated_time <= limits.max_simulated_time)) {
    refuse(e.ends_at_max_time ? "numerics.end.max_time" : "chute.feed_velocity",
           "the feed and settling take " + Number(e.simulated_time) +
               " s of simulated time, above the limit of " + Number(limits.max_simulated_time) +
               " s");
  }
  const double steps = std::ceil(e.simulated_time / e.time_step);
  if (!(steps <= static_cast<double>(limits.max_steps))) {
    refuse("numerics.time_step", Number(e.simulated_time) + " s at dt = " + Number(e.time_step) +
                                     " s is " + Count(steps) + " steps, above the limit of " +
                                     Count(static_cast<double>(limits.max_steps)));
  }
  if (!(e.particle_steps <= limits.max_particle_steps)) {
    refuse("numerics.time_step", Count(e.particle_steps) + " particle-steps exceed the limit of " +
                                     Count(limits.max_particle_steps) +
                                     " (fewer particles, a larger step or a shorter run)");
  }
  // memory: the engine's per-particle state, the chute column, the analysis bins
  const double particles = static_cast<double>(e.particles);
  const double bins = static_cast<double>(model.scene.analysis().x_sections()) *
                      static_cast<double>(model.scene.analysis().z_sections()) *
                      static_cast<double>(AnalysisClasses(scene));
  const double bin_bytes = 3.0 * sizeof(double) * bins;
  const double memory = kBaseMemory + kMemoryPerParticle * particles +
                        sizeof(InitialParticle) * particles + bin_bytes;
  out.memory_bytes = static_cast<int64_t>(std::min(memory, 9e18));
  if (!(memory <= static_cast<double>(limits.max_memory_bytes))) {
    const auto& an = model.scene.analysis();
    const std::string bins_field =
        an.x_sections() >= an.z_sections() ? "analysis.x_sections" : "analysis.z_sections";
    refuse(bin_bytes > kMemoryPerParticle * particles ? bins_field : ParticleField(scene),
           "the run needs about " + Bytes(memory) + " of memory (" + Count(particles) +
               " particles, " + Count(bins) + " analysis bins), above the limit of " +
               Bytes(static_cast<double>(limits.max_memory_bytes)));
  }
  // files: bed.csv, scene.json, summary.json, the daemon's figures; bed.vtp,
  // geometry.vtp and bed.pvd;
  // the snapshots, their geometry.vtp and snapshots.pvd
  double files = 3.0 + kFigureFiles + (n.write_vtk ? 3.0 : 0.0) +
                 (model.scene.output().traces_size() > 0 ? 1.0 : 0.0);
  if (n.snapshot_interval > 0.0) files += std::floor(e.simulated_time / n.snapshot_interval) + 3.0;
  out.output_files = static_cast<int64_t>(std::min(files, 9e18));
  if (!(files <= static_cast<double>(limits.max_output_files))) {
    refuse("output.snapshot_interval", Count(files) + " files (a snapshot every " +
                                           Number(n.snapshot_interval) + " s of " +
                                           Number(e.simulated_time) + " s) exceed the limit of " +
                                           std::to_string(limits.max_output_files));
  }
  out.largest_file_bytes =
      static_cast<int64_t>(std::min(kFileBytesBase + kFileBytesPerParticle * particles, 9e18));
  // bytes: the bed (CSV, and VTK when asked) and every snapshot, each at most
  // the largest file's size
  const double snapshots =
      n.snapshot_interval > 0.0 ? std::floor(e.simulated_time / n.snapshot_interval) + 1.0 : 0.0;
  // and traces.csv: a row per traced contact every trace_interval steps
  const v1::Output& output = model.scene.output();
  const double traced = TracedContactsAtOnce(model);
  const double trace_rows =
      output.traces_size() > 0
          ? (steps / static_cast<double>(output.trace_interval()) + 1.0) * traced
          : 0.0;
  const double trace_bytes = trace_rows * kTraceRowBytes;
  const double bytes =
      (1.0 + (n.write_vtk ? 1.0 : 0.0) + snapshots) * static_cast<double>(out.largest_file_bytes) +
      trace_bytes;
  out.output_bytes = static_cast<int64_t>(std::min(bytes, 9e18));
  if (!(bytes <= static_cast<double>(limits.max_output_bytes)) && trace_bytes > 0.5 * bytes) {
    refuse("output.trace_interval",
           "the contact traces come to about " + Bytes(trace_bytes) + " (" + Count(traced) +
               " contacts at most, every " + std::to_string(output.trace_interval()) +
               " steps of " + Count(steps) + ": " + Count(trace_rows) + " rows of up to " +
               Number(kTraceRowBytes) + " B), above the output quota of " +
               Bytes(static_cast<double>(limits.max_output_bytes)) +
               "; trace every more steps, fewer contacts or a shorter run");
  } else if (!(bytes <= static_cast<double>(limits.max_output_bytes))) {
    refuse(snapshots > 0.0 ? "output.snapshot_interval" : "output.write_vtk",
           "the run's files come to about " + Bytes(bytes) + " (" + Count(snapshots) +
               " snapshots of " + Count(particles) + " particles), above the output quota of " +
               Bytes(static_cast<double>(limits.max_output_bytes)));
  }
  *needs = out;
  return issues->empty();
}

}  // namespace segfill
