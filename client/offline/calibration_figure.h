// The figure of `segfill calibrate`: the angle of repose against the fitted
// parameter, every run and each value's mean ± sd, the measured angle's
// band, the fitted line and the fitted value with its interval.
#pragma once

#include <string>
#include <vector>

#include "offline/calibration_search.h"

namespace segfill::cli {

// title: e.g. "calibration-heap"; parameter: the x axis label, e.g. "α (s²)";
// sorted: the points by value.
std::string CalibrationSvg(const std::string& title, const std::string& parameter,
                           const CalibrationSearch& search,
                           const std::vector<CalibrationPoint>& sorted, const CalibrationFit& fit);

}  // namespace segfill::cli
