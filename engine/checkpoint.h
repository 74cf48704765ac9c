// Checkpoints: the whole State in one binary file, written atomically
// (temporary file, fsync, rename). Restoring it continues a run bitwise
// identically, because the State is all a step depends on besides the Model.
#pragma once

#include <filesystem>
#include <string>

#include "state.h"

namespace segfill {

// Identifies the scene a checkpoint belongs to (hash of the resolved scene).
std::string SceneFingerprint(const Model& model);

bool WriteCheckpoint(const std::filesystem::path& path, const Model& model, const State& state,
                     std::string* error);

// Fails (with the reason) when the file is unreadable, truncated, or from
// another scene or engine version.
bool ReadCheckpoint(const std::filesystem::path& path, const Model& model, State* state,
                    std::string* error);

}  // namespace segfill
