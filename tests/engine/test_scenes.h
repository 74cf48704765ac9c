// Small scenes for engine tests, written as JSON like a user would.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>

#include "model.h"
#include "runner.h"
#include "state.h"
#include "step.h"

namespace segfill::testing {

// Parses JSON into a scene; fails the test on a parse error.
v1::Scene SceneFromJson(const std::string& json);

// Compiles a scene; fails the test with the issues when it does not compile.
Model CompileOrDie(const v1::Scene& scene);

// One material "m" (and "wall"), pair and wall pair coefficients, zero
// gravity, no particles: a base to add particles and walls to.
// E in Pa, restitution e, friction mu, alpha in s^2.
v1::Scene TwoMaterialScene(double youngs, double restitution, double friction, double alpha);

v1::Particle* AddParticle(v1::Scene* scene, double x, double y, double z, double diameter);

// The floor z = 0 (an infinite plane of material "wall", normal +z): where
// the impact, rolling and settling tests drop their spheres.
void AddFloor(v1::Scene* scene);

// One sphere of TwoMaterialScene's "m" 1 um above the floor z = 0
// (AddFloor), moving at velocity (m/s, its z below 0), with the quantities
// of Hertz theory for it: m* = m, R* = r, E* of "m" on "wall" and the
// duration of the undamped impact at its normal speed. The run ends three
// such durations after the touch; steps_per_contact > 0 sets the time step
// to duration / steps_per_contact, 0 leaves it automatic with
// numerics.max_impact_speed the sphere's speed.
struct FloorImpact {
  v1::Scene scene;
  double m_star = 0.0, r_star = 0.0, e_star = 0.0;  // kg, m, Pa
  double contact_time = 0.0;                        // s
};
FloorImpact FloorImpactScene(double youngs, double restitution, double friction, double diameter,
                             const Vec3& velocity, int steps_per_contact);

// A small filling: 4-8 mm spheres fed from a 2 x 2 cm chute into a 12 x 2 cm
// box, E/1000, to rest or 0.6 s.
v1::Scene TinyFilling();

// A RunScene control of one thread and nothing else.
RunControl OneThread();

// The control of the first part of a resumed run: on threads threads, a
// checkpoint at checkpoint requested (and the run stopped after it) once the
// simulated time passes stop_after (s); request is the flag it sets, which
// must outlive the run. Reports progress at every poll.
RunControl StopAtCheckpoint(const std::filesystem::path& checkpoint, double stop_after,
                            std::atomic<bool>* request, int threads);

// The control that resumes the run first stopped (StopAtCheckpoint), on
// one thread, writing its snapshots and traces where first did.
RunControl ResumeAfter(const RunControl& first);

// Runs a compiled model for steps steps from a fresh state.
struct Simulation {
  Model model;
  State state;
  Workspace ws;
  // spatial_sort_min_particles: reorder the particles from this count on
  // (0: always, as in a large bed)
  explicit Simulation(Model m, int threads = 1, bool force_general = false,
                      size_t spatial_sort_min_particles = kSpatialSortMinParticles);
  void Run(int64_t steps);
};

// One impact followed step by step until the bodies separate: peak overlap
// (m), peak force on one particle (N), and time in contact (s).
struct ImpactTrace {
  double peak_overlap = 0.0;
  double peak_force = 0.0;
  double duration = 0.0;
};
ImpactTrace TraceImpact(Simulation& sim, const std::function<double()>& overlap,
                        size_t force_particle, int max_steps = 4000);

// Makes the checkpoint at path look written by another engine version: the
// version it names (EngineVersion) gets another last digit of its hash.
void PretendWrittenByAnotherEngine(const std::filesystem::path& path);

}  // namespace segfill::testing

// The tests live in namespace segfill and call these by their short names.
namespace segfill {
using testing::AddFloor;
using testing::AddParticle;
using testing::CompileOrDie;
using testing::Simulation;
using testing::TwoMaterialScene;
}  // namespace segfill
