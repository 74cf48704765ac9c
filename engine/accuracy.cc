#include "accuracy.h"

namespace segfill {

AccuracyPreset PresetValues(v1::Accuracy accuracy) {
  AccuracyPreset p;
  switch (accuracy) {
    case v1::ACCURACY_DRAFT:
      p.rayleigh_fraction = 0.35;
      p.stiffness_scale = 1e-3;
      break;
    case v1::ACCURACY_STANDARD:
      p.rayleigh_fraction = 0.2;
      p.stiffness_scale = 1e-2;
      break;
    case v1::ACCURACY_FINE:
      p.rayleigh_fraction = 0.1;
      p.stiffness_scale = 1e-1;
      break;
    default:
      break;
  }
  return p;
}

ExpectedAccuracy ExpectedAccuracyOf(v1::Accuracy accuracy) {
  ExpectedAccuracy e;
  switch (accuracy) {
    case v1::ACCURACY_DRAFT:
      e.note = "draft";
      break;
    case v1::ACCURACY_STANDARD:
      e.note = "standard";
      break;
    case v1::ACCURACY_FINE:
      e.note = "fine";
      break;
    default:
      e.note = "no preset: the study has no row for full stiffness";
      break;
  }
  return e;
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
