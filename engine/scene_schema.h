// Strict reading of scene JSON: every value is checked against the Scene
// message's schema before protobuf's parser sees it, so that each problem is
// reported with its field path. Protobuf's own JSON parser is lenient where a
// lab user needs strictness (it takes "true" and 1 for a bool, "0.5" for a
// double, any number for an open enum) and names no path for an unknown field.
#pragma once

#include <string>
#include <vector>

#include "validate.h"

namespace segfill {

// The type problems of json read as a scene, each with its field path:
// unknown fields (with the nearest known name), a value of the wrong JSON
// type (a bool is only true or false; a double only a JSON number), integers
// that are fractional or out of their field's range, enum names or numbers
// the schema does not define. A text that is no JSON object is one issue with
// field "json". Empty when protobuf's parser may read the text.
std::vector<SceneIssue> CheckSceneJson(const std::string& json);

}  // namespace segfill
