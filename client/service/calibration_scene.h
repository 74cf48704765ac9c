// scenes/calibration-heap.json, built into segfill as the default test of
// `segfill calibrate` (the build generates calibration_scene.cc from it).
#pragma once

namespace segfill::cli {

extern const char* const kCalibrationSceneJson;

}  // namespace segfill::cli
