#include "estimate.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "model.h"
#include "scene_io.h"

namespace segfill {

namespace {

// s: the median time the beds of the study (bench/accuracy, 18 runs: 0.32 to
// 0.99 s) took after the fall of the last particle to end at rest.
constexpr double kRestAfterFall = 0.6;

}  // namespace

double ExpectedSettleTime(double fall_height, double gravity) {
  return std::sqrt(2.0 * std::max(0.0, fall_height) / std::max(gravity, 1e-9)) + kRestAfterFall;
}

bool EstimateRun(const v1::Scene& scene, const std::filesystem::path& scene_dir,
                 RunEstimate* estimate, std::vector<SceneIssue>* issues) {
  Model model;
  if (!CompileModel(scene, scene_dir, &model, issues)) return false;
  *estimate = EstimateModelRun(scene, model);
  return true;
}

RunEstimate EstimateModelRun(const v1::Scene& scene, const Model& model) {
  RunEstimate e;
  const auto& num = model.scene.numerics();
  e.particles = model.TotalParticles();
  e.time_step = model.numerics.time_step;
  e.impact_overlap_ratio = model.numerics.impact_overlap_ratio;
  e.max_impact_speed = model.numerics.max_impact_speed;
  e.energy_ledger = model.effects.energy_ledger;
  e.warnings = SceneWarnings(model);
  e.accuracy = num.accuracy();
  e.resolved.rayleigh_fraction = num.rayleigh_fraction();
  e.resolved.stiffness_scale = num.stiffness_scale();
  e.resolved.skin_fraction = model.numerics.neighbor_skin / model.d_min;
  const AccuracyPreset preset = PresetValues(e.accuracy);
  const v1::Numerics& given = scene.numerics();
  e.preset_as_is = !given.has_time_step() && num.rayleigh_fraction() == preset.rayleigh_fraction &&
                   num.stiffness_scale() == preset.stiffness_scale &&
                   num.restitution_tolerance() == preset.restitution_tolerance;
  e.expected = ExpectedAccuracyFor(given.has_time_step() ? -1.0 : num.rayleigh_fraction(),
                                   num.stiffness_scale(), num.restitution_tolerance(),
                                   num.explicit_impacts());
  if (const std::string at_scale = PaperScaleNote(e.particles, num.stiffness_scale());
      !at_scale.empty()) {
    e.expected.note += "; " + at_scale;
  }

  const double max_time = model.numerics.max_time;
  const std::vector<double>& release = model.feeder.release_time;
  if (model.feeder.active && !release.empty()) {
    e.feed_time = std::max(0.0, release.back());
    const double settle =
        ExpectedSettleTime(model.feeder.exit_height - model.floor_height, model.gravity.norm());
    e.simulated_time = e.feed_time + settle;
  } else {
    e.simulated_time = max_time;
    e.ends_at_max_time = true;
  }
  if (max_time > 0.0 && e.simulated_time >= max_time) {
    e.simulated_time = max_time;
    e.ends_at_max_time = true;
  }
  const double dt = e.time_step;
  // a step too small to count in an int64 saturates (admission refuses it)
  const double steps = std::ceil(e.simulated_time / dt);
  e.steps = steps < 9e18 ? static_cast<int64_t>(steps) : std::numeric_limits<int64_t>::max();
  const double end = steps * dt;
  // explicit particles are free from the first step; a chute particle from its release
  double ps = static_cast<double>(model.particles.size()) * steps;
  for (double t : release) ps += std::max(0.0, end - std::max(0.0, t)) / dt;
  e.particle_steps = ps;
  return e;
}

v1::Scene CalibrationScene() {
  static const char* const kJson = R"({
    "name": "calibration",
    "materials": [
      {"name": "glass_beads", "density": 2650, "youngs_modulus": 4.9e9, "poisson_ratio": 0.23, "alpha": 4e-6},
      {"name": "acryl", "density": 1180, "youngs_modulus": 2.94e9, "poisson_ratio": 0.3}],
    "pairs": [{"material_a": "glass_beads", "material_b": "glass_beads", "restitution": 0.0799,
               "sliding_friction": 0.13}],
    "wall_pairs": [{"particle_material": "glass_beads", "wall_material": "acryl", "restitution": 0.182,
                    "sliding_friction": 0.396}],
    "chute": {"material": "glass_beads", "feed_velocity": 0.5, "packing_fraction": 0.38, "x_offset": 0.1,
              "size_distribution": {"geometric_mean": 0.0084, "geometric_std": 1.38, "d_min": 0.002,
                                    "d_max": 0.02},
              "width": 0.1, "depth": 0.04, "height": 0.2},
    "container": {"width": 0.3, "depth": 0.04, "height": 0.1, "wall_material": "acryl"},
    "numerics": {"seed": 1, "accuracy": "ACCURACY_DRAFT", "end": {"max_time": 0.3}}
  })";
  v1::Scene scene;
  std::string error;
  ParseSceneJson(kJson, &scene, &error);
  return scene;
}

double EstimatedWallSeconds(const RunEstimate& estimate, double particle_steps_per_second) {
  if (!(particle_steps_per_second > 0.0)) return 0.0;
  return estimate.particle_steps / particle_steps_per_second;
}

}  // namespace segfill
