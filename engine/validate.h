// Scene validation: every problem at once, each with its field path.
#pragma once

#include <string>
#include <vector>

#include "segfill/v1/scene.pb.h"

namespace segfill {

struct SceneIssue {
  std::string field;   // e.g. "materials[1].youngs_modulus"
  std::string reason;  // e.g. "must be > 0"
  std::string ToString() const { return field + ": " + reason; }
};

// Checks values and physical consistency (e.g. a chute that cannot hold the
// requested particle count, a bed that overflows the container). Empty when
// the scene can run.
std::vector<SceneIssue> ValidateScene(const v1::Scene& scene);

// All issues, one per line.
std::string FormatIssues(const std::vector<SceneIssue>& issues);

}  // namespace segfill
