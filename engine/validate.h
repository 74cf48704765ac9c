// Scene validation: every problem at once, each with its field path.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "segfill/v1/scene.pb.h"

namespace segfill {

struct SceneIssue {
  std::string field;   // e.g. "materials[1].youngs_modulus"
  std::string reason;  // e.g. "must be > 0"
  std::string ToString() const { return field + ": " + reason; }
};

// Bounds on the size of a scene, whatever the daemon's limits: beyond them a
// table (materials^2 pairs, x * z * classes bins) outgrows any machine.
constexpr size_t kMaxNameLength = 256;
constexpr size_t kMaxDescriptionLength = 64 * 1024;
constexpr int kMaxMaterials = 256;
constexpr int kMaxWalls = 10'000;
constexpr int kMaxSizeClasses = 100;
constexpr int kMaxSections = 10'000;
constexpr double kMaxLength = 1000.0;       // m, a container or chute side
constexpr double kMaxCoordinate = 10000.0;  // m, a particle's or a wall's position
// m: a sphere diameter's range; the neighbour grid has a level per factor two
// of size, and the time step scales with the smallest sphere
constexpr double kMinDiameter = 1e-6;
constexpr double kMaxDiameter = 10.0;
// below it the dashpot's time-step limit vanishes (and solving for its
// coefficient diverges)
constexpr double kMinRestitution = 1e-3;

// At most this many output.traces entries: each is matched against every
// contact of its particle in a step that traces.
constexpr int kMaxTracedContacts = 1000;

// Checks values and physical consistency (e.g. a chute that cannot hold the
// requested particle count, a bed that overflows the container). Empty when
// the scene can run.
std::vector<SceneIssue> ValidateScene(const v1::Scene& scene);

// The particle ids output.traces names against a run of `particles`
// particles (ids 0 to particles - 1): one issue per unknown id. ValidateScene
// checks them where the scene alone gives the count (no chute, no
// particles_csv); CompileModel once the particles are drawn.
void CheckTracedParticleIds(const v1::Scene& scene, int64_t particles,
                            std::vector<SceneIssue>* issues);
// Whether ValidateScene can know the particle count (and checks the ids).
bool SceneCountsItsParticles(const v1::Scene& scene);

// All issues, one per line.
std::string FormatIssues(const std::vector<SceneIssue>& issues);

}  // namespace segfill
