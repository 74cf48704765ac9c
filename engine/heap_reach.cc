#include "heap_reach.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace segfill {

namespace {

// Area, m^2, of one flank of length (m) from an apex at height (m), slope
// tan_angle: a triangle when it meets the floor before the wall, else a
// trapezoid.
double FlankArea(double length, double height, double tan_angle) {
  if (length <= 0.0) return 0.0;
  if (height <= length * tan_angle) return 0.5 * height * height / tan_angle;
  return length * height - 0.5 * length * length * tan_angle;
}

}  // namespace

double HeapArea(double width, double apex_x, double height, double tan_angle) {
  const double x = std::clamp(apex_x, 0.0, width);
  return FlankArea(x, height, tan_angle) + FlankArea(width - x, height, tan_angle);
}

double OutletReachAngle(double width, double apex_x, double height, double area) {
  if (width * height <= area) return 0.0;
  // HeapArea falls as the flanks steepen: bisection on the angle
  double lo = 0.0, hi = 90.0;  // degrees
  const double degree = std::numbers::pi / 180.0;
  if (HeapArea(width, apex_x, height, std::tan((hi - 1e-9) * degree)) >= area) return 90.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (HeapArea(width, apex_x, height, std::tan(mid * degree)) >= area ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::string OutletReachWarning(const Model& model) {
  const v1::Scene& scene = model.scene;
  if (!model.feeder.active || !scene.has_container()) return "";
  const auto& container = scene.container();
  double solid = 0.0;  // m^3
  for (const InitialParticle& p : model.feeder.column)
    solid += std::numbers::pi / 6.0 * p.diameter * p.diameter * p.diameter;
  for (const InitialParticle& p : model.particles)
    solid += std::numbers::pi / 6.0 * p.diameter * p.diameter * p.diameter;
  const double bed = solid / kSettledPackingFraction;  // m^3
  const double height = model.feeder.exit_height;      // m, the container's floor at z = 0
  const double apex_x = 0.5 * (model.feeder.x_min + model.feeder.x_max);
  const double angle = OutletReachAngle(container.width(), apex_x, height, bed / container.depth());
  if (angle >= kOutletWarningAngle) return "";
  char text[400];
  if (angle == 0.0) {
    std::snprintf(text, sizeof text,
                  "the feed's bed (%.3g m^3 at %.0f %% packing) fills the container above the "
                  "chute's outlet (%.3g m^3 below it): the heap will block the outlet and "
                  "particles stay in the chute",
                  bed, 100.0 * kSettledPackingFraction,
                  container.width() * container.depth() * height);
  } else {
    std::snprintf(text, sizeof text,
                  "the container holds the feed's bed (%.3g m^3 at %.0f %% packing) below the "
                  "chute's outlet (%.3g m^3) only as a heap flatter than about %.1f degrees: a "
                  "steeper heap, or the steeper apex of the pour, reaches the outlet, the feed "
                  "then waits for it, and particles may stay in the chute",
                  bed, 100.0 * kSettledPackingFraction,
                  container.width() * container.depth() * height, angle);
  }
  return text;
}

}  // namespace segfill
