// Accuracy presets (numerics.accuracy): what each sets, and what the study of
// docs/accuracy-cost.md measured it to cost in accuracy.
#pragma once

#include <cstdint>
#include <string>

#include "segfill/v1/scene.pb.h"

namespace segfill {

struct AccuracyPreset {
  double rayleigh_fraction = 0.2;  // -, of the Rayleigh time of the smallest particle
  double stiffness_scale = 1.0;    // -, factor on every Young's modulus
  double skin_fraction = 0.2;      // -, neighbour skin as a fraction of d_min
  // -, relative restitution error the automatic step allows (time_step.h)
  double restitution_tolerance = 0.03;
};

// The values a preset fills in where the scene leaves them unset.
// ACCURACY_UNSPECIFIED gives the engine defaults.
AccuracyPreset PresetValues(v1::Accuracy accuracy);

// What the study (bench/accuracy, docs/accuracy-cost.md) measured for a
// preset's setting on the study-scale filling of the three paper materials:
// deviations from the finest run, and the run-to-run noise over seeds.
struct ExpectedAccuracy {
  bool measured = false;           // false: the study has no row for this setting
  double iseg_deviation = 0.0;     // percentage points, mean |dI_seg| over classes and materials
  double a_deviation = 0.0;        // mean |da_ij| over indices and materials
  double iseg_seed_noise = 0.0;    // percentage points, std of I_seg over seeds, mean over classes
  double a_seed_noise = 0.0;       // std of a_ij over seeds, mean over indices
  double max_overlap_ratio = 0.0;  // largest overlap / smaller diameter seen
  std::string note;                // one line for users
};

// The study's numbers for a resolved (rayleigh_fraction, stiffness_scale,
// restitution_tolerance): measured = false, with a note, for a setting the
// study did not run. The study ran the explicit law
// (numerics.explicit_impacts): with impacts sub-cycled its row is given, as
// the explicit law's, with measured = false and a note that says so.
ExpectedAccuracy ExpectedAccuracyFor(double rayleigh_fraction, double stiffness_scale,
                                     double restitution_tolerance, bool explicit_impacts);

// The same for a preset's values.
ExpectedAccuracy ExpectedAccuracyOf(v1::Accuracy accuracy, bool explicit_impacts);

// A bed of at least kPaperScaleParticles particles piles a heap of the
// paper's height (about 0.4 m), whose weight presses the fines harder than
// the study scene's heap of about 1,800 particles does.
inline constexpr int64_t kPaperScaleParticles = 10000;

// What the paper-scale glass and Ise sand fillings (28,600 particles)
// measured at a stiffness scale (docs/accuracy-cost.md, "Draft against
// standard at paper scale"), as a line for the estimate of a bed of at least
// kPaperScaleParticles; empty for a smaller bed or a stiffness those runs
// did not use.
std::string PaperScaleNote(int64_t particles, double stiffness_scale);

// "draft", "standard", "fine", "unspecified".
std::string AccuracyName(v1::Accuracy accuracy);

}  // namespace segfill
