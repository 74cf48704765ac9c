#include "service/scene_input.h"

#include "engine/scene_io.h"

namespace segfill::cli {

bool InlineParticles(const std::filesystem::path& dir, v1::Scene* scene, std::string* error) {
  if (scene->particles_csv().empty()) return true;
  std::filesystem::path csv = scene->particles_csv();
  if (csv.is_relative()) csv = dir / csv;
  std::vector<v1::Particle> particles;
  // rows without a material column take the first material, as the runner does
  const std::string material = scene->materials_size() > 0 ? scene->materials(0).name() : "";
  if (!ReadParticlesCsv(csv, material, &particles, error)) {
    *error = "particles_csv: " + *error;
    return false;
  }
  for (auto& p : particles) *scene->add_particles() = std::move(p);
  scene->clear_particles_csv();
  return true;
}

bool LoadSceneForSubmit(const std::filesystem::path& path, v1::Scene* scene, std::string* error) {
  if (!LoadSceneFile(path, scene, error)) return false;
  return InlineParticles(path.parent_path(), scene, error);
}

}  // namespace segfill::cli
