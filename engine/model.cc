#include "model.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numbers>
#include <random>
#include <sstream>

#include "accuracy.h"
#include "chute_packing.h"
#include "contact_laws.h"
#include "neighbor_search.h"
#include "restitution.h"
#include "scene_io.h"
#include "size_distribution.h"
#include "time_step.h"

namespace segfill {

namespace {

constexpr double kDefaultHoldTime = 0.05;        // s
constexpr double kRestSpeed = 0.005;             // m/s, of the default rest threshold
constexpr double kDefaultSettleTime = 10.0;      // s after the feed ends
constexpr double kDefaultInitialOverlap = 0.01;  // of the smaller diameter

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

}  // namespace

// The diameters' centres in the chute's middle, spaced up the column by
// solid volume in the order drawn (a packed column mixes the sizes over its
// height): what an estimate needs of a column without packing it.
static PackingResult EvenColumn(const Vec3& lo, const Vec3& hi,
                                const std::vector<double>& diameters) {
  PackingResult out;
  out.diameters = diameters;
  double total = 0.0;
  for (double d : out.diameters) total += d * d * d;
  const Vec3 middle = 0.5 * (lo + hi);
  double below = 0.0;
  out.centres.reserve(out.diameters.size());
  for (double d : out.diameters) {
    below += d * d * d;
    const double z = lo.z() + (hi.z() - lo.z()) * (total > 0.0 ? below / total : 0.0);
    out.centres.emplace_back(middle.x(), middle.y(), z);
  }
  const double box = (hi - lo).prod();
  out.packing_fraction = box > 0.0 ? std::numbers::pi / 6.0 * total / box : 0.0;
  return out;
}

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
      end->set_max_time(ch->height() / ch->feed_velocity() + kDefaultSettleTime);
    }
  }
  if (!scene.output().has_energy_balance()) scene.mutable_output()->set_energy_balance(true);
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
  const auto& num = scene.numerics();

  // materials and pair tables
  std::map<std::string, int> index;
  for (const auto& m : scene.materials()) {
    index[m.name()] = static_cast<int>(model->materials.size());
    MaterialProperties p;
    p.name = m.name();
    p.density = m.density();
    p.youngs_modulus = m.youngs_modulus() * num.stiffness_scale();
    p.poisson_ratio = m.poisson_ratio();
    p.alpha = m.alpha();
    p.epsd_rolling_friction = m.epsd_rolling_friction();
    model->materials.push_back(p);
  }
  const size_t nm = model->materials.size();
  model->pair_table.assign(nm * nm, PairCoefficients());
  auto fill_pair = [&](int a, int b, double restitution, double friction, bool particle_pair) {
    const MaterialProperties& ma = model->materials[static_cast<size_t>(a)];
    const MaterialProperties& mb = model->materials[static_cast<size_t>(b)];
    PairCoefficients c;
    c.youngs_star = contact::EffectiveYoungsModulus(ma.youngs_modulus, ma.poisson_ratio,
                                                    mb.youngs_modulus, mb.poisson_ratio);
    c.shear_star = contact::EffectiveShearModulus(ma.youngs_modulus, ma.poisson_ratio,
                                                  mb.youngs_modulus, mb.poisson_ratio);
    c.restitution = restitution;
    c.damping_prefactor = contact::PrefactorForRestitution(restitution);
    c.tangential_damping_scale = std::sqrt(4.0 * c.shear_star / c.youngs_star);
    c.friction = friction;
    // particle pairs: mean shape coefficient; walls: the particle's own
    c.alpha = particle_pair ? 0.5 * (ma.alpha + mb.alpha) : ma.alpha;
    c.rolling_friction = particle_pair ? 0.5 * (ma.epsd_rolling_friction + mb.epsd_rolling_friction)
                                       : ma.epsd_rolling_friction;
    model->pair_table[static_cast<size_t>(a) * nm + static_cast<size_t>(b)] = c;
    if (particle_pair) model->pair_table[static_cast<size_t>(b) * nm + static_cast<size_t>(a)] = c;
  };
  for (const auto& p : scene.pairs()) {
    fill_pair(index[p.material_a()], index[p.material_b()], p.restitution(), p.sliding_friction(),
              true);
  }
  for (const auto& p : scene.wall_pairs()) {
    fill_pair(index[p.particle_material()], index[p.wall_material()], p.restitution(),
              p.sliding_friction(), false);
  }

  model->gravity = ToVec(scene.gravity());

  // walls
  std::vector<int> wall_materials, particle_materials;
  if (scene.has_container()) {
    const auto& c = scene.container();
    const int mat = index[c.wall_material()];
    AddBox(model, Vec3::Zero(), Vec3(c.width(), c.depth(), c.height()), true, mat, "container");
    model->container_width = c.width();
    wall_materials.push_back(mat);
  }
  for (int i = 0; i < scene.walls_size(); ++i) {
    const auto& w = scene.walls(i);
    const int mat = index[w.material()];
    wall_materials.push_back(mat);
    const std::string label = "walls[" + std::to_string(i) + "]";
    if (w.has_plane()) {
      AddPlane(model, ToVec(w.plane().point()), ToVec(w.plane().normal()), mat, label);
    } else {
      AddBox(model, ToVec(w.box().min()), ToVec(w.box().max()), w.box().open_top(), mat, label);
    }
  }

  // explicit particles, inline and from CSV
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
  model->d_min = INFINITY;
  model->d_max = 0.0;
  model->particles.reserve(static_cast<size_t>(explicit_particles.size()));
  for (const auto& p : explicit_particles) {
    InitialParticle ip;
    ip.position = ToVec(p.position());
    ip.velocity = ToVec(p.velocity());
    ip.angular_velocity = ToVec(p.angular_velocity());
    ip.diameter = p.diameter();
    ip.material = index[p.material()];
    particle_materials.push_back(ip.material);
    model->d_min = std::min(model->d_min, ip.diameter);
    model->d_max = std::max(model->d_max, ip.diameter);
    model->particles.push_back(ip);
  }

  // the feed chute
  std::mt19937_64 rng(num.seed());
  double rest_mass = 0.0;
  if (scene.has_chute()) {
    const auto& ch = scene.chute();
    const auto& sd = ch.size_distribution();
    const LogNormalSizes sizes{sd.geometric_mean(), sd.geometric_std(), sd.d_min(), sd.d_max()};
    const Vec3 lo(ch.x_offset(), 0.0, ch.exit_height());
    const Vec3 hi(ch.x_offset() + ch.width(), ch.depth(), ch.exit_height() + ch.height());
    const double box_volume = ch.width() * ch.depth() * ch.height();
    const std::vector<double> diameters =
        SampleDiameters(sizes, ch.packing_fraction() * box_volume, ch.particle_count(), rng);
    PackingResult packing =
        options.pack_chute ? PackSpheres(lo, hi, diameters, rng) : EvenColumn(lo, hi, diameters);
    if (!packing.error.empty()) {
      issues->push_back({"chute.packing_fraction", "cannot pack " +
                                                       Number(100 * ch.packing_fraction()) +
                                                       " % at random: " + packing.error});
      return false;
    }
    Feeder& f = model->feeder;
    f.active = true;
    f.exit_height = ch.exit_height();
    f.feed_velocity = ch.feed_velocity();
    f.packing_fraction = packing.packing_fraction;
    f.x_min = lo.x();
    f.x_max = hi.x();
    f.y_max = hi.y();
    std::vector<size_t> order(packing.centres.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      return packing.centres[a].z() < packing.centres[b].z();
    });
    const int mat = index[ch.material()];
    particle_materials.push_back(mat);
    f.column.reserve(order.size());
    f.release_time.reserve(order.size());
    for (size_t k : order) {
      InitialParticle p;
      p.position = packing.centres[k];
      p.velocity = Vec3(0.0, 0.0, -ch.feed_velocity());
      p.diameter = packing.diameters[k];
      p.material = mat;
      f.column.push_back(p);
      f.release_time.push_back((p.position.z() - f.exit_height) / f.feed_velocity);
      model->d_min = std::min(model->d_min, p.diameter);
      model->d_max = std::max(model->d_max, p.diameter);
    }
    rest_mass = model->materials[static_cast<size_t>(mat)].density * std::numbers::pi / 6.0 *
                std::pow(sd.geometric_mean(), 3);
  } else if (!model->particles.empty()) {
    std::vector<double> d;
    for (const auto& p : model->particles) d.push_back(p.diameter);
    std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
    rest_mass = model->materials[static_cast<size_t>(model->particles[0].material)].density *
                std::numbers::pi / 6.0 * std::pow(d[d.size() / 2], 3);
  }
  if (model->TotalParticles() == 0) {
    issues->push_back({"particles", "the scene has no particles"});
    return false;
  }
  std::sort(particle_materials.begin(), particle_materials.end());
  particle_materials.erase(std::unique(particle_materials.begin(), particle_materials.end()),
                           particle_materials.end());

  // effects the scene calls for
  Effects& fx = model->effects;
  for (int a : particle_materials) {
    for (int b : particle_materials) fx.friction |= model->Pair(a, b).friction > 0.0;
    for (int w : wall_materials) fx.friction |= model->Pair(a, w).friction > 0.0;
  }
  const auto rolling = scene.rolling().model();
  bool any_alpha = false, any_epsd = false;
  for (int a : particle_materials) {
    any_alpha |= model->materials[static_cast<size_t>(a)].alpha > 0.0;
    any_epsd |= model->materials[static_cast<size_t>(a)].epsd_rolling_friction > 0.0;
  }
  if (rolling == v1::ROLLING_PAPER && any_alpha) fx.rolling = RollingKind::kPaper;
  if (rolling == v1::ROLLING_EPSD && any_epsd) fx.rolling = RollingKind::kEpsd;
  fx.energy_ledger = model->scene.output().energy_balance();

  // numerics
  Numerics& n = model->numerics;
  double max_speed = 0.0, top = -INFINITY, bottom = INFINITY;
  for (const auto& p : model->particles) {
    max_speed = std::max(max_speed, p.velocity.norm());
    top = std::max(top, p.position.z());
    bottom = std::min(bottom, p.position.z());
  }
  if (scene.has_chute()) {
    top = std::max(top, scene.chute().exit_height());
    bottom = 0.0;
  }
  for (const auto& w : model->walls) bottom = std::min(bottom, w.point.z());
  const double fall = std::max(0.0, top - bottom);
  // two explicit particles may meet head on: their approach speed is up to
  // twice the fastest one's (the chute's particles fall onto a bed at rest)
  const double explicit_speed = max_speed;
  if (scene.has_chute()) max_speed = std::max(explicit_speed, scene.chute().feed_velocity());
  n.max_impact_speed = num.has_max_impact_speed()
                           ? num.max_impact_speed()
                           : std::max(0.1, std::max(2.0 * explicit_speed, max_speed) +
                                               std::sqrt(2.0 * model->gravity.norm() * fall));
  const TimeStepLimits limits = ComputeTimeStepLimits(
      *model, particle_materials, wall_materials, model->d_min, n.max_impact_speed,
      num.rayleigh_fraction(), num.restitution_tolerance());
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
  // the skin of a particle at rest: a moving one gets its own at every
  // rebuild (ParticleHalfSkin), so the default need not cover the impact
  // speed; 0.2 d_min ran the draft fillings 5-10 % faster than a skin that
  // did (bench/RESULTS.md, "Thirteenth session")
  n.neighbor_skin = num.has_neighbor_skin()
                        ? num.neighbor_skin()
                        : PresetValues(num.accuracy()).skin_fraction * model->d_min;
  n.max_time = num.end().max_time();
  n.rest_kinetic_energy = num.end().has_rest_kinetic_energy()
                              ? num.end().rest_kinetic_energy()
                              : 0.5 * rest_mass * kRestSpeed * kRestSpeed;
  n.hold_time = num.end().hold_time();
  n.epsd_damping_ratio = scene.rolling().epsd_damping_ratio();
  n.snapshot_interval = scene.output().snapshot_interval();
  n.write_vtk = scene.output().write_vtk();
  n.threads = num.threads();
  n.seed = num.seed();

  // explicit particles may start overlapping only as little as a settled bed
  {
    const double allowed =
        num.has_max_initial_overlap() ? num.max_initial_overlap() : kDefaultInitialOverlap;
    std::vector<Vec3> x;
    std::vector<double> r;
    for (const auto& p : model->particles) {
      x.push_back(p.position);
      r.push_back(0.5 * p.diameter);
    }
    ContactList list;
    BuildContactList(x, r, model->walls, 0.0, 1, HistoryKinds{false, false}, &list);
    for (size_t i = 0; i < x.size() && issues->size() < 20; ++i) {
      for (int32_t k = list.row[i]; k < list.row[i + 1]; ++k) {
        const auto j = static_cast<size_t>(list.partner[static_cast<size_t>(k)]);
        const double overlap = r[i] + r[j] - (x[j] - x[i]).norm();
        if (overlap > allowed * 2.0 * std::min(r[i], r[j]) + 1e-15) {
          issues->push_back(
              {"particles[" + std::to_string(i) + "]",
               "overlaps particles[" + std::to_string(j) + "] by " + Number(overlap) + " m (" +
                   Number(100 * overlap / (2 * std::min(r[i], r[j]))) +
                   " % of the smaller diameter, above numerics.max_initial_overlap = " +
                   Number(100 * allowed) + " %)"});
        }
      }
      for (int32_t k = list.wall_row[i]; k < list.wall_row[i + 1]; ++k) {
        const WallPlane& w = model->walls[static_cast<size_t>(list.wall[static_cast<size_t>(k)])];
        const double overlap = r[i] - WallDistance(w, x[i]);
        if (overlap > allowed * 2.0 * r[i] + 1e-15) {
          issues->push_back({"particles[" + std::to_string(i) + "]",
                             "overlaps wall " + w.label + " by " + Number(overlap) + " m (" +
                                 Number(100 * overlap / (2 * r[i])) + " % of its diameter)"});
        }
      }
    }
    if (!issues->empty()) return false;
  }

  // the resolved scene records what was chosen
  auto* resolved = model->scene.mutable_numerics();
  resolved->set_time_step(n.time_step);
  resolved->set_neighbor_skin(n.neighbor_skin);
  resolved->set_max_impact_speed(n.max_impact_speed);
  resolved->mutable_end()->set_rest_kinetic_energy(n.rest_kinetic_energy);
  if (!scene.has_container() && !model->scene.analysis().has_x_min()) {
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& p : model->particles) {
      lo = std::min(lo, p.position.x() - 0.5 * p.diameter);
      hi = std::max(hi, p.position.x() + 0.5 * p.diameter);
    }
    model->scene.mutable_analysis()->set_x_min(lo);
    model->scene.mutable_analysis()->set_x_max(hi);
  }
  return true;
}

}  // namespace segfill
