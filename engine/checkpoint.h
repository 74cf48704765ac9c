// Checkpoints: the whole State in one binary file, written atomically
// (temporary file, fsync, rename). Restoring it continues a run bitwise
// identically, because the State is all a step depends on besides the Model.
#pragma once

#include <filesystem>
#include <string>

#include "state.h"

namespace segfill {

// Identifies the scene a checkpoint belongs to (hash of the resolved scene);
// the file also names the engine version that wrote it.
std::string SceneFingerprint(const Model& model);

bool WriteCheckpoint(const std::filesystem::path& path, const Model& model, const State& state,
                     std::string* error);

// Why ReadCheckpoint refused a file.
enum class CheckpointRefusal {
  kNone,
  kOtherEngine,  // another format or engine version: its state means nothing here
  kOtherScene,   // this engine's, of another scene
  kUnreadable,   // missing, not a checkpoint, truncated or corrupt
};

// Which engine versions' checkpoints ReadCheckpoint takes. A run resumes
// only its own engine's (another's state continues a different trajectory);
// a profiling tool comparing two binaries on one state takes any of this
// format (bench/checkpoint_probe --any-engine).
enum class EngineCheck { kSameEngine, kAnyOfThisFormat };

// Fails (with the reason in error, and its kind in refusal when given) when
// the file is unreadable, truncated, or from another scene or engine.
bool ReadCheckpoint(const std::filesystem::path& path, const Model& model, State* state,
                    std::string* error, CheckpointRefusal* refusal = nullptr,
                    EngineCheck engine_check = EngineCheck::kSameEngine);

}  // namespace segfill
