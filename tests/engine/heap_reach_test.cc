// The heap a container holds below the chute's outlet (engine/heap_reach.h)
// against the closed forms of its triangles and trapezoids, and the warning
// on the shipped scenes.
#include "heap_reach.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "scene_io.h"
#include "test_scenes.h"

namespace segfill {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

// Apex against the wall at x = 0, the flank reaching the far wall: the area
// is the trapezoid W H - W^2 tan(theta) / 2.
TEST(HeapReach, AnApexAgainstAWallReachesTheOutletAtTheTrapezoidsAngle) {
  const double width = 0.75, height = 0.5, area = 0.228;  // m, m, m^2
  const double expected = std::atan(2.0 * (width * height - area) / (width * width)) / kDegree;
  EXPECT_NEAR(OutletReachAngle(width, 0.0, height, area), expected, 1e-9);
  EXPECT_NEAR(HeapArea(width, 0.0, height, std::tan(expected * kDegree)), area, 1e-12);
}

// Apex in the middle of a wide container, both flanks meeting the floor: two
// triangles of H^2 / (2 tan(theta)) each.
TEST(HeapReach, AnApexInTheMiddleReachesTheOutletAtTheTrianglesAngle) {
  const double width = 10.0, height = 0.5, area = 0.5;
  const double expected = std::atan(height * height / area) / kDegree;  // 26.57 degrees
  EXPECT_NEAR(OutletReachAngle(width, 5.0, height, area), expected, 1e-9);
}

TEST(HeapReach, ABedThatFillsTheContainerFlatReachesTheOutletAtAnyAngle) {
  EXPECT_EQ(OutletReachAngle(0.75, 0.1, 0.5, 0.75 * 0.5), 0.0);
  EXPECT_EQ(OutletReachAngle(0.75, 0.1, 0.5, 0.4), 0.0);
}

Model CompileShipped(const std::string& name) {
  v1::Scene scene;
  std::string error;
  EXPECT_TRUE(
      LoadSceneFile(std::string(SEGFILL_SOURCE_DIR) + "/scenes/" + name + ".json", &scene, &error))
      << error;
  Model model;
  std::vector<SceneIssue> issues;
  EXPECT_TRUE(CompileModel(scene, std::string(SEGFILL_SOURCE_DIR) + "/scenes", &model, &issues,
                           CompileOptions{.pack_chute = false}))
      << FormatIssues(issues);
  return model;
}

// The paper's container holds its feed below the outlet only as a heap
// flatter than 28.5 degrees (the apex under the chute at x = 0.015 m; the
// Ise sand and alumina fillings waited for their heaps: docs/validation.md);
// the demos' container holds theirs up to 42 degrees.
TEST(HeapReach, ThePaperScenesWarnOfTheOutletAndTheDemosDoNot) {
  for (const char* name : {"paper-glass-beads", "paper-ise-sand", "paper-alumina"}) {
    const Model model = CompileShipped(name);
    const std::string& warning = model.feeder.outlet_warning;
    EXPECT_NE(warning.find("flatter than about 28.5 degrees"), std::string::npos)
        << name << ": " << warning;
  }
  for (const char* name : {"demo-glass-beads", "demo-ise-sand", "demo-alumina"}) {
    EXPECT_EQ(CompileShipped(name).feeder.outlet_warning, "") << name;
  }
}

}  // namespace
}  // namespace segfill
