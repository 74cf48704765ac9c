// What a run will cost before it runs: the model is compiled (the chute
// packing is fast), then steps = expected simulated time / dt and
// particle-steps = the sum over steps of the free particles, from the chute's
// release schedule. Wall time follows from a measured throughput
// (particle-steps per second) of the machine that will run it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "accuracy.h"
#include "segfill/v1/scene.pb.h"
#include "validate.h"

namespace segfill {

struct RunEstimate {
  int64_t particles = 0;          // all particles of the run
  double time_step = 0.0;         // s, as resolved
  double feed_time = 0.0;         // s, release of the last chute particle
  double simulated_time = 0.0;    // s, expected end (at rest, or max_time)
  bool ends_at_max_time = false;  // no settling estimate: max_time is the bound
  int64_t steps = 0;
  double particle_steps = 0.0;  // sum over steps of the free particles
  v1::Accuracy accuracy = v1::ACCURACY_UNSPECIFIED;
  AccuracyPreset
      resolved;  // rayleigh fraction, stiffness scale and skin (fraction of d_min) in use
  bool preset_as_is = false;  // the scene uses its preset's values unchanged
  ExpectedAccuracy expected;  // from the study; measured = false off the presets
  // the design impact (smallest sphere at max_impact_speed on a wall or its
  // like, undamped Hertz): peak overlap / d_min; past kHertzRangeRatio a
  // contact is out of the Hertz range, and a run stops beyond
  // kOverlapAbortRatio (engine/step.h)
  double impact_overlap_ratio = 0.0;
  double max_impact_speed = 0.0;  // m/s, as resolved
  bool energy_ledger = true;      // output.energy_balance, as resolved (a run without is faster)
  std::vector<std::string> warnings;  // what the scene warns of before it runs (SceneWarnings)
};

// Settling after the last release, s of simulated time: the fall from the
// chute exit to the floor plus the time the study's beds took to come to rest
// (docs/accuracy-cost.md).
double ExpectedSettleTime(double fall_height, double gravity);

// Compiles the scene and estimates its run. False with the scene's problems
// in *issues when it does not compile.
bool EstimateRun(const v1::Scene& scene, const std::filesystem::path& scene_dir,
                 RunEstimate* estimate, std::vector<SceneIssue>* issues);

struct Model;

// The estimate of a compiled model's run (scene: as given, before defaults).
RunEstimate EstimateModelRun(const v1::Scene& scene, const Model& model);

// The daemon's throughput calibration: a short filling (about 1,000 glass
// beads fed from a 0.1 m wide chute at E/1000, 0.3 s of simulated time, about
// 4 million particle-steps).
v1::Scene CalibrationScene();

// Wall seconds at a throughput in particle-steps per second (0 when unknown).
double EstimatedWallSeconds(const RunEstimate& estimate, double particle_steps_per_second);

}  // namespace segfill
