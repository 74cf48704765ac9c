// How steep a heap the container holds below the chute's outlet: the feed,
// settled, is a heap with its apex under the chute and flanks at the angle
// of repose down to the container's walls or its floor. At and above the
// angle this returns, the apex reaches the outlet: the feed then waits for
// the heap (feed_blocked_time) and may end with particles in the chute
// (docs/model.md, "End condition").
#pragma once

#include <string>

#include "model.h"

namespace segfill {

// The settled bed's packing fraction the estimate assumes: random packing
// of polydisperse spheres; the paper-scale beds' apex heights follow from it
// within 0.02 m (docs/model.md, "Feed chute").
inline constexpr double kSettledPackingFraction = 0.6;

// Angles of repose up to this are common for powders: an outlet a heap
// under this steepness reaches is warned of.
inline constexpr double kOutletWarningAngle = 40.0;  // degrees

// Area, m^2, of a heap across a container of width (m) whose apex stands
// height (m) above the floor at apex_x (m, within [0, width]), its flanks at
// slope tan_angle and cut off by the walls at 0 and width.
double HeapArea(double width, double apex_x, double height, double tan_angle);

// The angle of repose, degrees in (0, 90), at and above which a heap of
// area (m^2, the bed's volume over the container's depth) reaches height
// (m) at apex_x in a container of width (m); 0 when even a flat bed of that
// area reaches it, 90 when no heap does.
double OutletReachAngle(double width, double apex_x, double height, double area);

// The scene's warning of a heap that reaches the chute's outlet at an angle
// of repose below kOutletWarningAngle (empty: none, or no chute and
// container).
std::string OutletReachWarning(const Model& model);

}  // namespace segfill
