#include "test_scenes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <numbers>

#include "contact_laws.h"
#include "runner.h"
#include "scene_io.h"

namespace segfill::testing {

v1::Scene SceneFromJson(const std::string& json) {
  v1::Scene scene;
  std::string error;
  EXPECT_TRUE(ParseSceneJson(json, &scene, &error)) << error;
  return scene;
}

Model CompileOrDie(const v1::Scene& scene) {
  Model model;
  std::vector<SceneIssue> issues;
  EXPECT_TRUE(CompileModel(scene, ".", &model, &issues)) << FormatIssues(issues);
  return model;
}

v1::Scene TwoMaterialScene(double youngs, double restitution, double friction, double alpha) {
  v1::Scene scene;
  auto* m = scene.add_materials();
  m->set_name("m");
  m->set_density(2500);
  m->set_youngs_modulus(youngs);
  m->set_poisson_ratio(0.25);
  m->set_alpha(alpha);
  auto* w = scene.add_materials();
  w->set_name("wall");
  w->set_density(7800);
  w->set_youngs_modulus(youngs);
  w->set_poisson_ratio(0.25);
  auto* p = scene.add_pairs();
  p->set_material_a("m");
  p->set_material_b("m");
  p->set_restitution(restitution);
  p->set_sliding_friction(friction);
  auto* wp = scene.add_wall_pairs();
  wp->set_particle_material("m");
  wp->set_wall_material("wall");
  wp->set_restitution(restitution);
  wp->set_sliding_friction(friction);
  scene.mutable_gravity();  // zero
  scene.mutable_numerics()->mutable_end()->set_max_time(1.0);
  return scene;
}

void AddFloor(v1::Scene* scene) {
  auto* floor = scene->add_walls();
  floor->set_material("wall");
  floor->mutable_plane()->mutable_normal()->set_z(1.0);
}

v1::Particle* AddParticle(v1::Scene* scene, double x, double y, double z, double diameter) {
  auto* p = scene->add_particles();
  p->mutable_position()->set_x(x);
  p->mutable_position()->set_y(y);
  p->mutable_position()->set_z(z);
  p->set_diameter(diameter);
  p->set_material("m");
  return p;
}

FloorImpact FloorImpactScene(double youngs, double restitution, double friction, double diameter,
                             const Vec3& velocity, int steps_per_contact) {
  FloorImpact impact;
  impact.scene = TwoMaterialScene(youngs, restitution, friction, 0.0);
  AddFloor(&impact.scene);
  const double r = 0.5 * diameter, gap = 1e-6;
  auto* p = AddParticle(&impact.scene, 0, 0, r + gap, diameter);
  p->mutable_velocity()->set_x(velocity.x());
  p->mutable_velocity()->set_y(velocity.y());
  p->mutable_velocity()->set_z(velocity.z());
  impact.m_star = 2500 * std::numbers::pi / 6 * diameter * diameter * diameter;
  impact.r_star = r;
  impact.e_star = contact::EffectiveYoungsModulus(youngs, 0.25, youngs, 0.25);
  const double v_n = -velocity.z();
  impact.contact_time =
      contact::HertzContactDuration(impact.m_star, impact.e_star, impact.r_star, v_n);
  auto* numerics = impact.scene.mutable_numerics();
  numerics->mutable_end()->set_max_time(gap / v_n + 3.0 * impact.contact_time);
  if (steps_per_contact > 0) {
    numerics->set_time_step(impact.contact_time / steps_per_contact);
  } else {
    numerics->set_max_impact_speed(velocity.norm());
  }
  return impact;
}

RunControl OneThread() {
  RunControl control;
  control.threads = 1;
  return control;
}

v1::Scene TinyFilling() {
  return SceneFromJson(R"({
  "name": "tiny-filling",
  "materials": [
    {"name": "sand", "density": 2650, "youngs_modulus": 4.9e9, "poisson_ratio": 0.23, "alpha": 4e-5},
    {"name": "acryl", "density": 1180, "youngs_modulus": 2.94e9, "poisson_ratio": 0.3}],
  "pairs": [{"material_a": "sand", "material_b": "sand", "restitution": 0.0799, "sliding_friction": 0.351}],
  "wall_pairs": [{"particle_material": "sand", "wall_material": "acryl", "restitution": 0.182,
                  "sliding_friction": 0.618}],
  "container": {"width": 0.12, "depth": 0.02, "height": 0.08, "wall_material": "acryl"},
  "chute": {"width": 0.02, "height": 0.10, "x_offset": 0.0, "feed_velocity": 0.5,
            "packing_fraction": 0.3, "material": "sand",
            "size_distribution": {"geometric_mean": 0.005, "geometric_std": 1.3, "d_min": 0.004,
                                  "d_max": 0.008}},
  "numerics": {"stiffness_scale": 0.001, "seed": 4, "end": {"max_time": 0.6}},
  "analysis": {"class_edges": [0.004, 0.005, 0.006, 0.008], "x_sections": 4, "z_sections": 2,
               "ranges": [{"first": 1, "last": 4}]}
})");
}

RunControl StopAtCheckpoint(const std::filesystem::path& checkpoint, double stop_after,
                            std::atomic<bool>* request, int threads) {
  RunControl control;
  control.threads = threads;
  control.checkpoint_path = checkpoint;
  control.checkpoint_request = request;
  control.stop_after_checkpoint_request = true;
  control.progress_interval_s = 0.0;
  control.on_progress = [request, stop_after](const Progress& p) {
    if (p.simulated_time > stop_after) request->store(true);
  };
  return control;
}

RunControl ResumeAfter(const RunControl& first) {
  RunControl second;
  second.threads = 1;
  second.checkpoint_path = first.checkpoint_path;
  second.snapshot_dir = first.snapshot_dir;
  second.trace_path = first.trace_path;
  return second;
}

Simulation::Simulation(Model m, int threads, bool force_general, size_t spatial_sort_min_particles)
    : model(std::move(m)) {
  ws.threads = threads;
  ws.force_general = force_general;
  ws.spatial_sort_min_particles = spatial_sort_min_particles;
  InitializeState(model, &state, &ws);
}

void Simulation::Run(int64_t steps) {
  for (int64_t i = 0; i < steps; ++i) {
    auto error = Step(model, &state, &ws);
    ASSERT_FALSE(error.has_value()) << error->message;
  }
}

ImpactTrace TraceImpact(Simulation& sim, const std::function<double()>& overlap,
                        size_t force_particle, int max_steps) {
  ImpactTrace trace;
  bool touched = false;
  int64_t steps_in_contact = 0;
  for (int i = 0; i < max_steps; ++i) {
    sim.Run(1);
    const double o = overlap();
    if (o > 0) {
      touched = true;
      ++steps_in_contact;
      trace.peak_overlap = std::max(trace.peak_overlap, o);
      trace.peak_force = std::max(trace.peak_force, sim.state.force[force_particle].norm());
    } else if (touched) {
      break;
    }
  }
  trace.duration = static_cast<double>(steps_in_contact) * sim.model.numerics.time_step;
  return trace;
}

void PretendWrittenByAnotherEngine(const std::filesystem::path& path) {
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string version = EngineVersion();
  const size_t at = bytes.find(version);
  ASSERT_NE(at, std::string::npos) << path << " names no engine version " << version;
  char& last = bytes[at + version.size() - 1];
  last = last == '0' ? '1' : '0';
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

}  // namespace segfill::testing
