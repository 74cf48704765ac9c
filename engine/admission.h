// Admission: the one decision whether a scene may run, made before anything
// is written (the daemon's SubmitJob and `segfilld run` both ask it). It
// validates the scene, compiles it without packing the chute (the packing is
// most of a compile's cost; its diameters are drawn, so the particle count is
// exact) and compares what the resolved run needs with the caller's limits.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "estimate.h"
#include "segfill/v1/scene.pb.h"
#include "validate.h"

namespace segfill {

// What one run may use. The daemon's defaults guard a shared lab machine;
// `segfilld run` uses RunCommandLimits().
struct AdmissionLimits {
  int64_t max_particles = 2'000'000;
  double max_simulated_time = 3600.0;  // s, feed and settling included
  int64_t max_steps = 1'000'000'000;
  double max_particle_steps = 1e13;
  int64_t max_memory_bytes = int64_t{8} << 30;  // the run's estimated peak
  int64_t max_output_files = 10'000;            // snapshots and result files
  int64_t max_output_bytes = int64_t{16} << 30;  // the files a run keeps, together
};

// Generous limits for one scene run by hand on the user's own machine.
AdmissionLimits RunCommandLimits();

// What a run needs, from its resolved scene.
struct ResourceNeeds {
  RunEstimate estimate;            // particles, dt, feed and simulated time, steps, particle-steps
  int64_t memory_bytes = 0;        // estimated peak of the run's process
  int64_t output_files = 0;        // files the run writes (snapshots included)
  int64_t largest_file_bytes = 0;  // bed, snapshot or checkpoint, the largest
  int64_t output_bytes = 0;        // the files the run keeps, together (its output quota)
};

// Bytes the engine holds per particle of a run (state, contact list, ledger,
// neighbour grid): 886-897 B measured on the 20k bed (bench/RESULTS.md),
// rounded up for beds that touch more neighbours.
constexpr double kMemoryPerParticle = 1536.0;

// Admits the scene: true when it may run within limits, with *needs filled.
// False with every problem, each with its field path, in *issues. scene_dir
// resolves particles_csv (the daemon refuses files before calling this).
bool AdmitScene(const v1::Scene& scene, const std::filesystem::path& scene_dir,
                const AdmissionLimits& limits, ResourceNeeds* needs,
                std::vector<SceneIssue>* issues);

// An upper estimate of the particles a scene creates, before any compiling:
// the explicit ones plus the chute's count, or its volume at the packing
// fraction filled with spheres of the distribution's geometric mean.
double EstimateParticleCount(const v1::Scene& scene);

}  // namespace segfill
