// Reading a scene for submission: the file, with particles_csv read and
// inlined (the server reads no client files).
#pragma once

#include <filesystem>
#include <string>

#include "segfill/v1/scene.pb.h"

namespace segfill::cli {

// *particles_sha256 (when given): SHA-256 of the particles_csv file, "" without one
bool LoadSceneForSubmit(const std::filesystem::path& path, v1::Scene* scene, std::string* error,
                        std::string* particles_sha256 = nullptr);
// particles_csv resolved against dir, appended to particles and cleared
bool InlineParticles(const std::filesystem::path& dir, v1::Scene* scene, std::string* error,
                     std::string* particles_sha256 = nullptr);

}  // namespace segfill::cli
