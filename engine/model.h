// The compiled, immutable model of a scene: materials resolved into pair
// tables, walls as planes, the feed chute's packing, numerics with every
// default filled in, and the set of effects this scene needs.
#pragma once

#include <Eigen/Dense>
#include <filesystem>
#include <string>
#include <vector>

#include "segfill/v1/result.pb.h"
#include "segfill/v1/scene.pb.h"
#include "validate.h"

namespace segfill {

using Vec3 = Eigen::Vector3d;

enum class RollingKind { kNone, kPaper, kEpsd };

// Which contact physics the step must compute; the step is specialised on it.
struct Effects {
  bool friction = false;  // any pair with sliding friction > 0
  RollingKind rolling = RollingKind::kNone;
  // book the dissipation by mechanism (output.energy_balance): a ledger,
  // not a force, so the motion is the same without it
  bool energy_ledger = true;
  bool rotation() const { return friction || rolling != RollingKind::kNone; }
};

// Contact coefficients of one pair of materials (particle-particle or
// particle-wall), derived once at compile time.
struct PairCoefficients {
  double youngs_star = 0.0;               // E*, Pa (stiffness scale applied)
  double shear_star = 0.0;                // G*, Pa
  double restitution = 1.0;               // -
  double damping_prefactor = 0.0;         // c0 in eta = c0 sqrt(S m*), normal and tangential
  double tangential_damping_scale = 0.0;  // eta_t / eta_n = sqrt(S_t / S_n) = sqrt(4 G* / E*)
  double friction = 0.0;                  // Coulomb coefficient
  double alpha = 0.0;                     // s^2, paper rolling: mu_rol = alpha w^2
  double rolling_friction = 0.0;          // EPSD rolling coefficient
};

struct MaterialProperties {
  std::string name;
  double density = 0.0;         // kg/m^3
  double youngs_modulus = 0.0;  // Pa, scaled
  double poisson_ratio = 0.0;
  double alpha = 0.0;
  double epsd_rolling_friction = 0.0;
};

// An infinite plane wall: particles on the side of the unit normal.
struct WallPlane {
  Vec3 point = Vec3::Zero();    // m
  Vec3 normal = Vec3::UnitZ();  // unit
  int material = 0;             // index into Model::materials
  std::string label;            // e.g. "container.floor"
};

// A particle as it starts: explicit ones free at t = 0, chute ones released
// when the column brings their centre below the chute exit.
struct InitialParticle {
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  Vec3 angular_velocity = Vec3::Zero();
  double diameter = 0.0;
  int material = 0;
};

struct Feeder {
  bool active = false;
  // packed column at t = 0, sorted by release time (lowest centre first)
  std::vector<InitialParticle> column;
  std::vector<double> release_time;        // s, when each centre reaches exit_height
  double exit_height = 0.0;                // m
  double feed_velocity = 0.0;              // m/s, downward
  double packing_fraction = 0.0;           // as achieved
  double x_min = 0, x_max = 0, y_max = 0;  // chute cross-section, m
  // a heap of a common angle of repose reaches the outlet (engine/heap_reach.h)
  std::string outlet_warning;
};

struct Numerics {
  double time_step = 0.0;             // s
  double rayleigh_time = 0.0;         // s, smallest particle, scaled stiffness
  double stability_bound = 0.0;       // s, largest stable step
  double max_impact_speed = 0.0;      // m/s
  double impact_overlap_ratio = 0.0;  // the design impact's overlap / d_min (TimeStepLimits)
  // every limit on the step and which binds (engine/time_step.h), and what
  // an explicit step beyond one costs, unless the scene accepts it
  v1::TimeStepReport time_step_report;
  std::vector<std::string> time_step_warnings;
  double neighbor_skin = 0.0;        // m
  double max_time = 0.0;             // s
  double rest_kinetic_energy = 0.0;  // J per particle
  double hold_time = 0.0;            // s
  double epsd_damping_ratio = 0.0;
  double spin_floor = 0.0;         // rad/s, the paper's law below it holds at alpha spin_floor^2
  bool sub_cycle_impacts = true;   // impacts' normal law sub-cycled (engine/impact_cycle.h)
  double snapshot_interval = 0.0;  // s, 0 = none
  bool write_vtk = false;
  int threads = 0;
  uint64_t seed = 0;
};

struct Model {
  v1::Scene scene;  // normalised: every default filled in
  std::vector<MaterialProperties> materials;
  std::vector<PairCoefficients> pair_table;  // [a * materials + b]
  Effects effects;
  Vec3 gravity = Vec3(0, 0, -9.81);  // m/s^2
  std::vector<WallPlane> walls;
  std::vector<InitialParticle> particles;  // explicit, free at t = 0
  Feeder feeder;
  Numerics numerics;
  double d_min = 0.0, d_max = 0.0;  // m, over every particle of the run
  double container_width = 0.0;     // m, 0 without a container
  double floor_height = 0.0;        // m

  const PairCoefficients& Pair(int a, int b) const {
    return pair_table[static_cast<size_t>(a) * materials.size() + static_cast<size_t>(b)];
  }
  int64_t TotalParticles() const {
    return static_cast<int64_t>(particles.size() + feeder.column.size());
  }
};

struct CompileOptions {
  // false: the chute's diameters are drawn (the same as a run's) but not
  // packed; their centres are spaced up the column by solid volume, so the
  // release times are those of an even column. For admission and estimates
  // (packing is most of a compile's time), never for a run.
  bool pack_chute = true;
};

// Validates the scene and compiles it. On failure returns false with every
// problem in *issues. scene_dir resolves particles_csv.
bool CompileModel(const v1::Scene& scene, const std::filesystem::path& scene_dir, Model* model,
                  std::vector<SceneIssue>* issues, const CompileOptions& options = {});

// The scene with every default written out (what scene.json holds).
v1::Scene NormalizeScene(const v1::Scene& scene);

// What the compiled scene warns of before it runs, one sentence each: a
// coarse explicit time step, a container whose heap reaches the chute's
// outlet (the run's summary repeats them).
std::vector<std::string> SceneWarnings(const Model& model);

}  // namespace segfill
