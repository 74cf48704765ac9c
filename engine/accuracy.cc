#include "accuracy.h"

#include <string>

namespace segfill {

AccuracyPreset PresetValues(v1::Accuracy accuracy) {
  AccuracyPreset p;
  switch (accuracy) {
    case v1::ACCURACY_DRAFT:
      p.rayleigh_fraction = 0.35;
      p.stiffness_scale = 1e-3;
      p.restitution_tolerance = 0.3;
      break;
    case v1::ACCURACY_STANDARD:
      p.rayleigh_fraction = 0.2;
      p.stiffness_scale = 1e-2;
      p.restitution_tolerance = 0.1;
      break;
    case v1::ACCURACY_FINE:
      p.rayleigh_fraction = 0.2;
      p.stiffness_scale = 1e-1;
      p.restitution_tolerance = 0.03;
      break;
    default:
      break;
  }
  return p;
}

namespace {

// One setting of the study (docs/accuracy-cost.md, bench/accuracy), keyed by
// (rayleigh_fraction, stiffness_scale, restitution_tolerance): means over the
// materials run at it.
struct StudyRow {
  double rayleigh_fraction, stiffness_scale, restitution_tolerance;
  double iseg_deviation;  // pp, mean |dI_seg| over classes from the finest run
  double a_deviation;     // mean |da_ij| over indices
  double max_overlap_ratio;
  int materials;   // how many materials ran it
  int references;  // how many of them it was the finest run of (deviation 0 by definition)
};

// bench/accuracy/to_cc.py out/results.json
constexpr StudyRow kStudy[] = {
    // STUDY_ROWS_BEGIN
    {0.2, 0.1, 0.03, 0.00, 0.000, 0.019, 1, 1},     // glass-beads
    {0.2, 0.1, 0.1, 0.32, 0.060, 0.020, 3, 2},      // alumina, glass-beads, ise-sand
    {0.2, 0.1, 0.3, 0.85, 0.206, 0.019, 3, 0},      // alumina, glass-beads, ise-sand
    {0.2, 0.01, 0.03, 0.64, 0.147, 0.061, 3, 0},    // alumina, glass-beads, ise-sand
    {0.2, 0.01, 0.1, 0.78, 0.184, 0.046, 3, 0},     // alumina, glass-beads, ise-sand
    {0.2, 0.01, 0.3, 0.94, 0.168, 0.046, 3, 0},     // alumina, glass-beads, ise-sand
    {0.2, 0.001, 0.03, 1.04, 0.187, 0.107, 3, 0},   // alumina, glass-beads, ise-sand
    {0.2, 0.001, 0.1, 0.81, 0.140, 0.107, 2, 0},    // alumina, glass-beads
    {0.05, 0.001, 0.3, 1.10, 0.201, 0.147, 3, 0},   // alumina, glass-beads, ise-sand
    {0.099, 0.001, 0.3, 1.04, 0.235, 0.151, 3, 0},  // alumina, glass-beads, ise-sand
    {0.1, 0.001, 0.3, 1.14, 0.203, 0.139, 3, 0},    // alumina, glass-beads, ise-sand
    {0.2, 0.001, 0.3, 1.07, 0.210, 0.130, 3, 0},    // alumina, glass-beads, ise-sand
    {0.35, 0.001, 0.3, 1.07, 0.210, 0.130, 3, 0},   // alumina, glass-beads, ise-sand
                                                    // STUDY_ROWS_END
};
// std over seeds 1-3 at the draft setting (0.35, 1/1000, 0.3), mean over
// classes / indices and materials
constexpr double kSeedNoiseIseg = 1.16;
constexpr double kSeedNoiseA = 0.155;

}  // namespace

ExpectedAccuracy ExpectedAccuracyFor(double rayleigh_fraction, double stiffness_scale,
                                     double restitution_tolerance, bool explicit_impacts) {
  ExpectedAccuracy e;
  e.iseg_seed_noise = kSeedNoiseIseg;
  e.a_seed_noise = kSeedNoiseA;
  for (const StudyRow& r : kStudy) {
    if (r.rayleigh_fraction != rayleigh_fraction || r.stiffness_scale != stiffness_scale ||
        r.restitution_tolerance != restitution_tolerance)
      continue;
    e.measured = true;
    e.iseg_deviation = r.iseg_deviation;
    e.a_deviation = r.a_deviation;
    e.max_overlap_ratio = r.max_overlap_ratio;
    e.note = r.references > 0
                 ? "the study's finest setting (its reference) for " +
                       std::to_string(r.references) + " of " + std::to_string(r.materials) +
                       " materials: deviations there are 0 by definition"
                 : "measured on the study scene (docs/accuracy-cost.md)";
    if (!explicit_impacts) {
      e.measured = false;
      e.note =
          "the study ran this setting under the explicit law (numerics.explicit_impacts), "
          "whose rebound the sub-cycled impacts correct; not yet measured with them "
          "(docs/accuracy-cost.md)";
    }
    return e;
  }
  e.note =
      "the study has no row for this setting (rayleigh_fraction, stiffness_scale, "
      "restitution_tolerance): see "
      "docs/accuracy-cost.md";
  return e;
}

ExpectedAccuracy ExpectedAccuracyOf(v1::Accuracy accuracy, bool explicit_impacts) {
  const AccuracyPreset p = PresetValues(accuracy);
  return ExpectedAccuracyFor(p.rayleigh_fraction, p.stiffness_scale, p.restitution_tolerance,
                             explicit_impacts);
}

std::string PaperScaleNote(int64_t particles, double stiffness_scale) {
  if (particles < kPaperScaleParticles) return {};
  if (stiffness_scale == 1e-3) {
    return "at paper scale (28,600 particles) this stiffness gave a largest overlap of 19-25 % "
           "of the smaller diameter for glass beads and 23-29 % for Ise sand and alumina, past "
           "the Hertz range's 25 %; over three seeds its I_seg and a_ij stayed within the "
           "seeds' spread of stiffness 1/100's (a2(3,4) 0.02 lower, a1(1,5) 0.03 lower; "
           "docs/accuracy-cost.md): good enough for the indices, not where overlaps matter";
  }
  if (stiffness_scale == 1e-2) {
    return "at paper scale (28,600 glass beads, three seeds) this stiffness gave a largest "
           "overlap of 8.5-11.6 % of the smaller diameter, and I_seg and a_ij within the seeds' "
           "spread of stiffness 1/1000's (a2(3,4) 0.02 higher; docs/accuracy-cost.md)";
  }
  return {};
}

std::string AccuracyName(v1::Accuracy accuracy) {
  switch (accuracy) {
    case v1::ACCURACY_DRAFT:
      return "draft";
    case v1::ACCURACY_STANDARD:
      return "standard";
    case v1::ACCURACY_FINE:
      return "fine";
    default:
      return "unspecified";
  }
}

}  // namespace segfill
