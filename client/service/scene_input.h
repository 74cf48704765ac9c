// Reading a scene for submission: the file, with particles_csv read and
// inlined (the server reads no client files).
#pragma once

#include <filesystem>
#include <string>

#include "segfill/v1/scene.pb.h"

namespace segfill::cli {

bool LoadSceneForSubmit(const std::filesystem::path& path, v1::Scene* scene, std::string* error);
// particles_csv resolved against dir, appended to particles and cleared
bool InlineParticles(const std::filesystem::path& dir, v1::Scene* scene, std::string* error);

}  // namespace segfill::cli
