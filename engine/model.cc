#include "model.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <sstream>

#include "accuracy.h"
#include "contact_laws.h"
#include "heap_reach.h"
#include "model_feed.h"
#include "neighbor_search.h"
#include "restitution.h"
#include "scene_io.h"
#include "time_step.h"

namespace segfill {

namespace {

constexpr double kDefaultHoldTime = 0.05;        // s
constexpr double kRestSpeed = 0.005;             // m/s, of the default rest threshold
constexpr double kDefaultSettleTime = 10.0;      // s after the feed ends
constexpr double kDefaultInitialOverlap = 0.01;  // of the smaller diameter
// A heap that reaches the outlet holds the feed back (Feed): the default
// bound lets the feed wait as long again as it takes, then settle.
constexpr double kDefaultFeedAllowance = 2.0;  // of the feed time

Vec3 ToVec(const v1::Vec3& v) { return Vec3(v.x(), v.y(), v.z()); }

std::string Number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

void AddPlane(Model* model, const Vec3& point, const Vec3& normal, int material,
              std::string label) {
  WallPlane wall;
  wall.point = point;
  wall.normal = normal.normalized();
  wall.material = material;
  wall.label = std::move(label);
  model->walls.push_back(std::move(wall));
}

void AddBox(Model* model, const Vec3& lo, const Vec3& hi, bool open_top, int material,
            const std::string& label) {
  AddPlane(model, lo, Vec3::UnitX(), material, label + ".x_min");
  AddPlane(model, hi, -Vec3::UnitX(), material, label + ".x_max");
  AddPlane(model, lo, Vec3::UnitY(), material, label + ".y_min");
  AddPlane(model, hi, -Vec3::UnitY(), material, label + ".y_max");
  AddPlane(model, lo, Vec3::UnitZ(), material, label + ".floor");
  if (!open_top) AddPlane(model, hi, -Vec3::UnitZ(), material, label + ".top");
}

using MaterialIndex = std::map<std::string, int>;

// The coefficients of a pair of materials: a particle pair's shape and
// rolling coefficients are the mean of the two, a wall pair's the particle's.
PairCoefficients PairOf(const MaterialProperties& ma, const MaterialProperties& mb,
                        double restitution, double friction, bool particle_pair) {
  PairCoefficients c;
  c.youngs_star = contact::EffectiveYoungsModulus(ma.youngs_modulus, ma.poisson_ratio,
                                                  mb.youngs_modulus, mb.poisson_ratio);
  c.shear_star = contact::EffectiveShearModulus(ma.youngs_modulus, ma.poisson_ratio,
                                                mb.youngs_modulus, mb.poisson_ratio);
  c.restitution = restitution;
  c.damping_prefactor = contact::PrefactorForRestitution(restitution);
  c.tangential_damping_scale = std::sqrt(4.0 * c.shear_star / c.youngs_star);
  c.friction = friction;
  c.alpha = particle_pair ? 0.5 * (ma.alpha + mb.alpha) : ma.alpha;
  c.rolling_friction = particle_pair ? 0.5 * (ma.epsd_rolling_friction + mb.epsd_rolling_friction)
                                     : ma.epsd_rolling_friction;
  return c;
}

// The materials, stiffness scaled, and the pair table of the particle pairs
// (both orders) and the particle-wall pairs. Returns each material's index.
MaterialIndex CompileMaterials(const v1::Scene& scene, Model* model) {
  MaterialIndex index;
  for (const auto& m : scene.materials()) {
    index[m.name()] = static_cast<int>(model->materials.size());
    MaterialProperties p;
    p.name = m.name();
    p.density = m.density();
    p.youngs_modulus = m.youngs_modulus() * scene.numerics().stiffness_scale();
    p.poisson_ratio = m.poisson_ratio();
    p.alpha = m.alpha();
    p.epsd_rolling_friction = m.epsd_rolling_friction();
    model->materials.push_back(p);
  }
  const size_t nm = model->materials.size();
  model->pair_table.assign(nm * nm, PairCoefficients());
  auto fill = [&](int a, int b, double restitution, double friction, bool particle_pair) {
    const auto ua = static_cast<size_t>(a), ub = static_cast<size_t>(b);
    const PairCoefficients c =
        PairOf(model->materials[ua], model->materials[ub], restitution, friction, particle_pair);
    model->pair_table[ua * nm + ub] = c;
    if (particle_pair) model->pair_table[ub * nm + ua] = c;
  };
  for (const auto& p : scene.pairs()) {
    fill(index.at(p.material_a()), index.at(p.material_b()), p.restitution(), p.sliding_friction(),
         true);
  }
  for (const auto& p : scene.wall_pairs()) {
    fill(index.at(p.particle_material()), index.at(p.wall_material()), p.restitution(),
         p.sliding_friction(), false);
  }
  return index;
}

// The container's box (open at the top) and the scene's walls as planes.
// Returns the walls' materials.
std::vector<int> CompileWalls(const v1::Scene& scene, const MaterialIndex& index, Model* model) {
  std::vector<int> wall_materials;
  if (scene.has_container()) {
    const auto& c = scene.container();
    const int mat = index.at(c.wall_material());
    AddBox(model, Vec3::Zero(), Vec3(c.width(), c.depth(), c.height()), true, mat, "container");
    model->container_width = c.width();
    wall_materials.push_back(mat);
  }
  for (int i = 0; i < scene.walls_size(); ++i) {
    const auto& w = scene.walls(i);
    const int mat = index.at(w.material());
    wall_materials.push_back(mat);
    const std::string label = "walls[" + std::to_string(i) + "]";
    if (w.has_plane()) {
      AddPlane(model, ToVec(w.plane().point()), ToVec(w.plane().normal()), mat, label);
    } else {
      AddBox(model, ToVec(w.box().min()), ToVec(w.box().max()), w.box().open_top(), mat, label);
    }
  }
  return wall_materials;
}

// The explicit particles, inline then from particles_csv (relative to
// scene_dir); the CSV's rows are checked here, the inline ones by
// ValidateScene.
bool CompileExplicitParticles(const v1::Scene& scene, const std::filesystem::path& scene_dir,
                              const MaterialIndex& index, Model* model,
                              std::vector<SceneIssue>* issues) {
  std::vector<v1::Particle> explicit_particles(scene.particles().begin(), scene.particles().end());
  if (!scene.particles_csv().empty()) {
    std::filesystem::path csv = scene.particles_csv();
    if (csv.is_relative()) csv = scene_dir / csv;
    std::string error;
    const size_t before = explicit_particles.size();
    if (!ReadParticlesCsv(csv, scene.materials_size() > 0 ? scene.materials(0).name() : "",
                          &explicit_particles, &error)) {
      issues->push_back({"particles_csv", error});
      return false;
    }
    for (size_t i = before; i < explicit_particles.size(); ++i) {
      const auto& p = explicit_particles[i];
      const std::string f = "particles_csv row " + std::to_string(i - before + 1);
      if (!(p.diameter() > 0.0)) issues->push_back({f, "d must be > 0"});
      if (!index.count(p.material()))
        issues->push_back({f, "unknown material '" + p.material() + "'"});
    }
    if (!issues->empty()) return false;
  }
  model->particles.reserve(explicit_particles.size());
  for (const auto& p : explicit_particles) {
    InitialParticle ip;
    ip.position = ToVec(p.position());
    ip.velocity = ToVec(p.velocity());
    ip.angular_velocity = ToVec(p.angular_velocity());
    ip.diameter = p.diameter();
    ip.material = index.at(p.material());
    model->particles.push_back(ip);
  }
  return true;
}

// d_min and d_max over the explicit particles and the chute's column.
void SetDiameterRange(Model* model) {
  model->d_min = INFINITY;
  model->d_max = 0.0;
  for (const auto* particles : {&model->particles, &model->feeder.column}) {
    for (const auto& p : *particles) {
      model->d_min = std::min(model->d_min, p.diameter);
      model->d_max = std::max(model->d_max, p.diameter);
    }
  }
}

// The materials of the particles (explicit and the chute's), each once.
std::vector<int> ParticleMaterials(const v1::Scene& scene, const MaterialIndex& index,
                                   const Model& model) {
  std::vector<int> materials;
  for (const auto& p : model.particles) materials.push_back(p.material);
  if (scene.has_chute()) materials.push_back(index.at(scene.chute().material()));
  std::sort(materials.begin(), materials.end());
  materials.erase(std::unique(materials.begin(), materials.end()), materials.end());
  return materials;
}

// The mass of a typical particle, which sets the default rest threshold:
// the chute's at its geometric mean diameter, else the median explicit one.
double TypicalMass(const v1::Scene& scene, const MaterialIndex& index, const Model& model) {
  if (scene.has_chute()) {
    const auto& ch = scene.chute();
    return model.materials[static_cast<size_t>(index.at(ch.material()))].density *
           std::numbers::pi / 6.0 * std::pow(ch.size_distribution().geometric_mean(), 3);
  }
  if (model.particles.empty()) return 0.0;
  std::vector<double> d;
  for (const auto& p : model.particles) d.push_back(p.diameter);
  std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
  return model.materials[static_cast<size_t>(model.particles[0].material)].density *
         std::numbers::pi / 6.0 * std::pow(d[d.size() / 2], 3);
}

// The contact physics the particles' materials and the scene call for.
Effects CompileEffects(const Model& model, const std::vector<int>& particle_materials,
                       const std::vector<int>& wall_materials) {
  Effects fx;
  for (int a : particle_materials) {
    for (int b : particle_materials) fx.friction |= model.Pair(a, b).friction > 0.0;
    for (int w : wall_materials) fx.friction |= model.Pair(a, w).friction > 0.0;
  }
  const auto rolling = model.scene.rolling().model();
  bool any_alpha = false, any_epsd = false;
  for (int a : particle_materials) {
    any_alpha |= model.materials[static_cast<size_t>(a)].alpha > 0.0;
    any_epsd |= model.materials[static_cast<size_t>(a)].epsd_rolling_friction > 0.0;
  }
  if (rolling == v1::ROLLING_PAPER && any_alpha) fx.rolling = RollingKind::kPaper;
  if (rolling == v1::ROLLING_EPSD && any_epsd) fx.rolling = RollingKind::kEpsd;
  fx.energy_ledger = model.scene.output().energy_balance();
  return fx;
}

// The design impact, unless the scene sets its speed: the largest relative
// speed the scene can produce. A body falling from its start onto a wall or
// a bed at rest arrives at sqrt(v^2 + 2 g h) (h from its start down to the
// lowest wall); two explicit particles in free flight keep their relative
// velocity v_i - v_j (gravity moves both alike); a start in contact
// releases its elastic energy into the pair's relative motion.
struct DesignImpact {
  double speed = 0.0;  // m/s
  std::string source;  // TimeStepReport.impact_source
};

// m/s, the largest |v_i - v_j| over distinct velocities: every pair of up to
// 2048 of them, else the diagonal of their bounding box (an upper bound)
double LargestRelativeSpeed(std::vector<Vec3> velocities) {
  std::sort(velocities.begin(), velocities.end(), [](const Vec3& a, const Vec3& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  velocities.erase(std::unique(velocities.begin(), velocities.end()), velocities.end());
  if (velocities.size() > 2048) {
    Vec3 lo = velocities.front(), hi = velocities.front();
    for (const Vec3& v : velocities) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    return (hi - lo).norm();
  }
  double largest = 0.0;
  for (size_t i = 0; i < velocities.size(); ++i) {
    for (size_t j = i + 1; j < velocities.size(); ++j) {
      largest = std::max(largest, (velocities[i] - velocities[j]).norm());
    }
  }
  return largest;
}

DesignImpact DesignImpactOf(const Model& model, double release_speed) {
  const v1::Scene& scene = model.scene;
  if (scene.numerics().has_max_impact_speed())
    return {scene.numerics().max_impact_speed(), "numerics.max_impact_speed"};
  double bottom = INFINITY;
  for (const auto& w : model.walls) bottom = std::min(bottom, w.point.z());
  if (scene.has_chute()) bottom = std::min(bottom, 0.0);
  const double g = model.gravity.norm();
  // m/s, a body starting at height z with speed v when it reaches the bottom
  auto falling = [&](double v, double z) {
    return std::sqrt(v * v + 2.0 * g * (std::isfinite(bottom) ? std::max(0.0, z - bottom) : 0.0));
  };
  DesignImpact impact{0.0, "explicit particles"};
  std::vector<Vec3> velocities;
  velocities.reserve(model.particles.size());
  for (const auto& p : model.particles) {
    impact.speed = std::max(impact.speed, falling(p.velocity.norm(), p.position.z()));
    velocities.push_back(p.velocity);
  }
  if (const double pairs = LargestRelativeSpeed(std::move(velocities)); pairs > impact.speed)
    impact = {pairs, "explicit pairs"};
  if (release_speed > impact.speed) impact = {release_speed, "initial overlaps"};
  if (scene.has_chute()) {
    const double fed = falling(scene.chute().feed_velocity(), scene.chute().exit_height());
    if (fed > impact.speed) impact = {fed, "chute"};
  }
  impact.speed = std::max(0.1, impact.speed);
  return impact;
}

// The time step (the scene's, if stable, else the automatic one), the
// neighbour skin and the end conditions.
bool CompileNumerics(const std::vector<int>& particle_materials,
                     const std::vector<int>& wall_materials, double typical_mass,
                     double release_speed, Model* model, std::vector<SceneIssue>* issues) {
  const v1::Scene& scene = model->scene;
  const auto& num = scene.numerics();
  Numerics& n = model->numerics;
  const DesignImpact impact = DesignImpactOf(*model, release_speed);
  n.max_impact_speed = impact.speed;
  const TimeStepLimits limits = ComputeTimeStepLimits(
      *model, particle_materials, wall_materials, model->d_min, n.max_impact_speed,
      num.rayleigh_fraction(), num.restitution_tolerance(), !num.explicit_impacts());
  n.rayleigh_time = limits.rayleigh_time;
  n.stability_bound = limits.stability_bound;
  n.impact_overlap_ratio = limits.impact_overlap / model->d_min;
  if (num.has_time_step()) {
    if (num.time_step() > limits.stability_bound) {
      issues->push_back({"numerics.time_step",
                         Number(num.time_step()) + " s is above the stability bound " +
                             Number(limits.stability_bound) + " s (Rayleigh time " +
                             Number(limits.rayleigh_time) + " s, Hertz collision " +
                             Number(limits.collision_time) + " s at " + Number(n.max_impact_speed) +
                             " m/s for d = " + Number(model->d_min) + " m)"});
      return false;
    }
    n.time_step = num.time_step();
  } else {
    n.time_step = limits.automatic;
  }
  n.time_step_report =
      DescribeTimeStep(limits, n.time_step, num.has_time_step(), num.rayleigh_fraction(),
                       num.restitution_tolerance(), impact.speed, impact.source);
  if (!num.accept_coarse_time_step()) n.time_step_warnings = TimeStepWarnings(n.time_step_report);
  // the skin of a particle at rest: a moving one gets its own at every
  // rebuild (ParticleHalfSkin), so the default need not cover the impact
  // speed; the preset's 0.2 d_min runs the demo and draft paper glass
  // fillings 3-6 % faster than one that does (bench/RESULTS.md,
  // "Neighbour-list rebuilds in a filling")
  n.neighbor_skin = num.has_neighbor_skin()
                        ? num.neighbor_skin()
                        : PresetValues(num.accuracy()).skin_fraction * model->d_min;
  n.max_time = num.end().max_time();
  n.rest_kinetic_energy = num.end().has_rest_kinetic_energy()
                              ? num.end().rest_kinetic_energy()
                              : 0.5 * typical_mass * kRestSpeed * kRestSpeed;
  n.hold_time = num.end().hold_time();
  n.epsd_damping_ratio = scene.rolling().epsd_damping_ratio();
  n.spin_floor = scene.rolling().spin_floor();
  n.sub_cycle_impacts = !num.explicit_impacts();
  n.snapshot_interval = scene.output().snapshot_interval();
  n.write_vtk = scene.output().write_vtk();
  n.threads = num.threads();
  n.seed = num.seed();
  return true;
}

// The overlaps explicit particles start with: pairs (j >= 0) and walls.
struct InitialOverlap {
  size_t i = 0;
  int32_t j = -1;        // the other particle, -1 for a wall
  int32_t wall = -1;     // the wall, for j < 0
  double overlap = 0.0;  // m
};

std::vector<InitialOverlap> FindInitialOverlaps(const Model& model) {
  std::vector<Vec3> x;
  std::vector<double> r;
  for (const auto& p : model.particles) {
    x.push_back(p.position);
    r.push_back(0.5 * p.diameter);
  }
  ContactList list;
  BuildContactList(x, r, model.walls, 0.0, 1, HistoryKinds{false, false}, &list);
  std::vector<InitialOverlap> overlaps;
  for (size_t i = 0; i < x.size(); ++i) {
    for (int32_t k = list.row[i]; k < list.row[i + 1]; ++k) {
      const int32_t j = list.partner[static_cast<size_t>(k)];
      const double overlap =
          r[i] + r[static_cast<size_t>(j)] - (x[static_cast<size_t>(j)] - x[i]).norm();
      if (overlap > 0.0) overlaps.push_back({i, j, -1, overlap});
    }
    for (int32_t k = list.wall_row[i]; k < list.wall_row[i + 1]; ++k) {
      const int32_t wall = list.wall[static_cast<size_t>(k)];
      const double overlap = r[i] - WallDistance(model.walls[static_cast<size_t>(wall)], x[i]);
      if (overlap > 0.0) overlaps.push_back({i, -1, wall, overlap});
    }
  }
  return overlaps;
}

// m/s, the largest speed a start in contact gives a pair (or a particle on
// a wall) when its Hertz energy (8/15) E* sqrt(R*) delta^(5/2) is released
// into their relative motion: sqrt(2 E / m*)
double LargestReleaseSpeed(const Model& model, const std::vector<InitialOverlap>& overlaps) {
  double largest = 0.0;
  for (const InitialOverlap& o : overlaps) {
    const InitialParticle& a = model.particles[o.i];
    const double mass_a = model.materials[static_cast<size_t>(a.material)].density *
                          std::numbers::pi / 6.0 * a.diameter * a.diameter * a.diameter;
    double m_star = mass_a, r_star = 0.5 * a.diameter;
    int other_material = -1;
    if (o.j >= 0) {
      const InitialParticle& b = model.particles[static_cast<size_t>(o.j)];
      const double mass_b = model.materials[static_cast<size_t>(b.material)].density *
                            std::numbers::pi / 6.0 * b.diameter * b.diameter * b.diameter;
      m_star = mass_a * mass_b / (mass_a + mass_b);
      r_star = contact::EffectiveRadius(0.5 * a.diameter, 0.5 * b.diameter);
      other_material = b.material;
    } else {
      other_material = model.walls[static_cast<size_t>(o.wall)].material;
    }
    const double stored =
        contact::HertzEnergy(model.Pair(a.material, other_material).youngs_star, r_star, o.overlap);
    largest = std::max(largest, std::sqrt(2.0 * stored / m_star));
  }
  return largest;
}

// Explicit particles may start overlapping each other or a wall only as
// little as in a settled bed (numerics.max_initial_overlap); at most 20
// overlaps are reported.
void CheckInitialOverlaps(const Model& model, const std::vector<InitialOverlap>& overlaps,
                          std::vector<SceneIssue>* issues) {
  const auto& num = model.scene.numerics();
  const double allowed =
      num.has_max_initial_overlap() ? num.max_initial_overlap() : kDefaultInitialOverlap;
  for (const InitialOverlap& o : overlaps) {
    if (issues->size() >= 20) break;
    const double d_i = model.particles[o.i].diameter;
    if (o.j >= 0) {
      const double d = std::min(d_i, model.particles[static_cast<size_t>(o.j)].diameter);
      if (o.overlap > allowed * d + 1e-15) {
        issues->push_back({"particles[" + std::to_string(o.i) + "]",
                           "overlaps particles[" + std::to_string(o.j) + "] by " +
                               Number(o.overlap) + " m (" + Number(100 * o.overlap / d) +
                               " % of the smaller diameter, above numerics.max_initial_overlap = " +
                               Number(100 * allowed) + " %)"});
      }
    } else if (o.overlap > allowed * d_i + 1e-15) {
      const WallPlane& w = model.walls[static_cast<size_t>(o.wall)];
      issues->push_back({"particles[" + std::to_string(o.i) + "]",
                         "overlaps wall " + w.label + " by " + Number(o.overlap) + " m (" +
                             Number(100 * o.overlap / d_i) + " % of its diameter)"});
    }
  }
}

// The resolved scene records what was chosen: the time step, skin and
// design impact speed, the rest threshold and, without a container, the
// analysed x range (the explicit particles' extent).
void RecordResolvedScene(Model* model) {
  const Numerics& n = model->numerics;
  auto* resolved = model->scene.mutable_numerics();
  resolved->set_time_step(n.time_step);
  resolved->set_neighbor_skin(n.neighbor_skin);
  resolved->set_max_impact_speed(n.max_impact_speed);
  resolved->mutable_end()->set_rest_kinetic_energy(n.rest_kinetic_energy);
  if (!model->scene.has_container() && !model->scene.analysis().has_x_min()) {
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& p : model->particles) {
      lo = std::min(lo, p.position.x() - 0.5 * p.diameter);
      hi = std::max(hi, p.position.x() + 0.5 * p.diameter);
    }
    model->scene.mutable_analysis()->set_x_min(lo);
    model->scene.mutable_analysis()->set_x_max(hi);
  }
}

}  // namespace

v1::Scene NormalizeScene(const v1::Scene& in) {
  v1::Scene scene = in;
  if (!scene.has_gravity()) scene.mutable_gravity()->set_z(-9.81);
  if (scene.rolling().model() == v1::ROLLING_MODEL_UNSPECIFIED) {
    scene.mutable_rolling()->set_model(v1::ROLLING_PAPER);
  }
  auto* num = scene.mutable_numerics();
  // numerics.accuracy fills what the scene leaves unset; the skin needs d_min (CompileModel)
  const AccuracyPreset preset = PresetValues(num->accuracy());
  if (!num->has_rayleigh_fraction()) num->set_rayleigh_fraction(preset.rayleigh_fraction);
  if (!num->has_stiffness_scale()) num->set_stiffness_scale(preset.stiffness_scale);
  if (!num->has_restitution_tolerance())
    num->set_restitution_tolerance(preset.restitution_tolerance);
  auto* end = num->mutable_end();
  if (!end->has_hold_time()) end->set_hold_time(kDefaultHoldTime);
  if (scene.has_chute()) {
    auto* ch = scene.mutable_chute();
    if (ch->depth() == 0.0) ch->set_depth(scene.container().depth());
    if (!ch->has_exit_height()) ch->set_exit_height(scene.container().height());
    if (end->max_time() == 0.0 && ch->feed_velocity() > 0.0) {
      end->set_max_time(kDefaultFeedAllowance * ch->height() / ch->feed_velocity() +
                        kDefaultSettleTime);
    }
  }
  if (!scene.output().has_energy_balance()) scene.mutable_output()->set_energy_balance(true);
  if (scene.output().traces_size() > 0 && !scene.output().has_trace_interval())
    scene.mutable_output()->set_trace_interval(1);
  auto* an = scene.mutable_analysis();
  if (an->class_edges_size() == 0) {
    for (double mm : {0.0, 4.0, 8.0, 12.0, 16.0, 20.0}) an->add_class_edges(mm * 1e-3);
  }
  if (an->x_sections() == 0) an->set_x_sections(9);
  if (an->z_sections() == 0) an->set_z_sections(8);
  if (an->ranges_size() == 0) {
    auto* r1 = an->add_ranges();
    r1->set_first(1);
    r1->set_last(std::min(7, an->x_sections()));
    if (an->x_sections() >= 8) {
      auto* r2 = an->add_ranges();
      r2->set_first(7);
      r2->set_last(an->x_sections());
    }
  }
  if (an->normalization() == v1::NORMALIZATION_UNSPECIFIED)
    an->set_normalization(v1::NORMALIZATION_ROW);
  if (scene.has_container()) {
    if (!an->has_x_min()) an->set_x_min(0.0);
    if (!an->has_x_max()) an->set_x_max(scene.container().width());
  }
  return scene;
}

bool CompileModel(const v1::Scene& input, const std::filesystem::path& scene_dir, Model* model,
                  std::vector<SceneIssue>* issues, const CompileOptions& options) {
  *issues = ValidateScene(input);
  if (!issues->empty()) return false;
  *model = Model();
  model->scene = NormalizeScene(input);
  const v1::Scene& scene = model->scene;
  const MaterialIndex index = CompileMaterials(scene, model);
  model->gravity = ToVec(scene.gravity());
  const std::vector<int> wall_materials = CompileWalls(scene, index, model);
  if (!CompileExplicitParticles(scene, scene_dir, index, model, issues)) return false;
  if (scene.has_chute() &&
      !CompileFeeder(scene.chute(), index.at(scene.chute().material()), scene.numerics().seed(),
                     options.pack_chute, &model->feeder, issues)) {
    return false;
  }
  if (model->TotalParticles() == 0) {
    issues->push_back({"particles", "the scene has no particles"});
    return false;
  }
  if (!SceneCountsItsParticles(scene)) {
    CheckTracedParticleIds(scene, model->TotalParticles(), issues);
    if (!issues->empty()) return false;
  }
  SetDiameterRange(model);
  model->feeder.outlet_warning = OutletReachWarning(*model);
  const std::vector<int> particle_materials = ParticleMaterials(scene, index, *model);
  model->effects = CompileEffects(*model, particle_materials, wall_materials);
  const std::vector<InitialOverlap> overlaps = FindInitialOverlaps(*model);
  if (!CompileNumerics(particle_materials, wall_materials, TypicalMass(scene, index, *model),
                       LargestReleaseSpeed(*model, overlaps), model, issues)) {
    return false;
  }
  CheckInitialOverlaps(*model, overlaps, issues);
  if (!issues->empty()) return false;
  RecordResolvedScene(model);
  return true;
}

std::vector<std::string> SceneWarnings(const Model& model) {
  std::vector<std::string> warnings = model.numerics.time_step_warnings;
  if (!model.feeder.outlet_warning.empty()) warnings.push_back(model.feeder.outlet_warning);
  return warnings;
}

}  // namespace segfill
