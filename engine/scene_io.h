// Reading scenes from JSON and particles from CSV; writing them back.
#pragma once

#include <google/protobuf/message.h>

#include <filesystem>
#include <string>
#include <vector>

#include "segfill/v1/scene.pb.h"

namespace segfill {

// Parses a scene from JSON text (protobuf JSON mapping). On failure returns
// false and sets *error to the parser's message, e.g. the unknown field.
bool ParseSceneJson(const std::string& json, v1::Scene* scene, std::string* error);

// Reads a scene file; *error names the file on failure.
bool LoadSceneFile(const std::filesystem::path& path, v1::Scene* scene, std::string* error);

// The scene as pretty JSON with proto field names, 64-bit integers as JSON
// numbers (ReadableJson).
std::string SceneToJson(const v1::Scene& scene);

// A message as pretty JSON for people and programs: proto field names,
// fields in name order, 64-bit integers as JSON numbers where a double holds
// them exactly (|v| <= 2^53; protobuf's JSON writes them as strings), every
// scalar field when all_fields. Protobuf's JSON reader takes it back.
std::string ReadableJson(const google::protobuf::Message& message, bool all_fields);

// A canonical one-line form: same scene, same bytes (defaults included).
std::string CanonicalSceneJson(const v1::Scene& scene);

// Reads particles from a CSV with a header holding at least x,y,z,d (m);
// vx..vz, wx..wz and material are optional. Appends to *out.
bool ReadParticlesCsv(const std::filesystem::path& path, const std::string& default_material,
                      std::vector<v1::Particle>* out, std::string* error);

}  // namespace segfill
