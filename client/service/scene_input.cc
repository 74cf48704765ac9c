#include "service/scene_input.h"

#include "engine/scene_io.h"
#include "server/sha256.h"

namespace segfill::cli {

bool InlineParticles(const std::filesystem::path& dir, v1::Scene* scene, std::string* error,
                     std::string* particles_sha256) {
  if (particles_sha256) particles_sha256->clear();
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
  // the daemon names the job whose bed this is (its parent)
  if (particles_sha256) *particles_sha256 = server::Sha256FileHex(csv).value_or("");
  for (auto& p : particles) *scene->add_particles() = std::move(p);
  scene->clear_particles_csv();
  return true;
}

bool LoadSceneForSubmit(const std::filesystem::path& path, v1::Scene* scene, std::string* error,
                        std::string* particles_sha256) {
  if (!LoadSceneFile(path, scene, error)) return false;
  return InlineParticles(path.parent_path(), scene, error, particles_sha256);
}

}  // namespace segfill::cli
