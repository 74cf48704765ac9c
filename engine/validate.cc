#include "validate.h"

#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#include "size_distribution.h"

namespace segfill {

namespace {

std::string Number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

std::string Index(const std::string& list, int i) { return list + "[" + std::to_string(i) + "]"; }

class Checker {
 public:
  explicit Checker(std::vector<SceneIssue>* issues) : issues_(issues) {}
  void Add(const std::string& field, const std::string& reason) {
    issues_->push_back({field, reason});
  }
  bool Finite(const std::string& field, double v) {
    if (std::isfinite(v)) return true;
    Add(field, "must be a finite number");
    return false;
  }
  void Positive(const std::string& field, double v) {
    if (Finite(field, v) && !(v > 0.0)) Add(field, "must be > 0 (got " + Number(v) + ")");
  }
  void NonNegative(const std::string& field, double v) {
    if (Finite(field, v) && v < 0.0) Add(field, "must be >= 0 (got " + Number(v) + ")");
  }
  void InRange(const std::string& field, double v, double lo, double hi, bool lo_open,
               bool hi_open) {
    if (!Finite(field, v)) return;
    const bool ok = (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    if (!ok) {
      Add(field, std::string("must be in ") + (lo_open ? "(" : "[") + Number(lo) + ", " +
                     Number(hi) + (hi_open ? ")" : "]") + " (got " + Number(v) + ")");
    }
  }
  void Vector(const std::string& field, const v1::Vec3& v) {
    Finite(field + ".x", v.x());
    Finite(field + ".y", v.y());
    Finite(field + ".z", v.z());
  }
  // a position: finite and within kMaxCoordinate of the origin
  void Point(const std::string& field, const v1::Vec3& v) {
    const char* axes[] = {".x", ".y", ".z"};
    const double c[] = {v.x(), v.y(), v.z()};
    for (int a = 0; a < 3; ++a) {
      if (Finite(field + axes[a], c[a]) && std::abs(c[a]) > kMaxCoordinate)
        Add(field + axes[a], "must be within " + Number(kMaxCoordinate) + " m of the origin (got " +
                                 Number(c[a]) + ")");
    }
  }
  // a length of the rig: > 0 and at most kMaxLength
  void Length(const std::string& field, double v) {
    Positive(field, v);
    if (std::isfinite(v) && v > kMaxLength)
      Add(field, "must be <= " + Number(kMaxLength) + " m (got " + Number(v) + ")");
  }

 private:
  std::vector<SceneIssue>* issues_;
};

void CheckRestitutionAndFriction(Checker& check, const std::string& field, double restitution,
                                 double friction) {
  if (restitution == 0.0) {
    // the clamped dashpot's prefactor grows without bound as e -> 0
    check.Add(field + ".restitution",
              "0 (perfectly plastic) needs an unbounded normal dashpot under a force that never "
              "pulls; the smallest accepted is 0.001");
  } else {
    check.InRange(field + ".restitution", restitution, kMinRestitution, 1.0, false, false);
  }
  check.NonNegative(field + ".sliding_friction", friction);
}

// output.traces and output.trace_interval; the particle ids where the
// scene alone counts its particles
void CheckTraces(Checker& check, const v1::Scene& scene, std::vector<SceneIssue>* issues) {
  const v1::Output& out = scene.output();
  if (out.has_trace_interval() && out.trace_interval() <= 0) {
    check.Add("output.trace_interval",
              "must be > 0 steps (got " + std::to_string(out.trace_interval()) + ")");
  }
  if (out.traces_size() > kMaxTracedContacts) {
    check.Add("output.traces", std::to_string(out.traces_size()) + " traced contacts, more than " +
                                   std::to_string(kMaxTracedContacts));
    return;
  }
  const bool has_walls = scene.has_container() || scene.walls_size() > 0;
  for (int i = 0; i < out.traces_size(); ++i) {
    const v1::TracedContact& t = out.traces(i);
    const std::string f = Index("output.traces", i);
    if (t.particle() < 0)
      check.Add(f + ".particle",
                "must be a particle id >= 0 (got " + std::to_string(t.particle()) + ")");
    switch (t.partner_case()) {
      case v1::TracedContact::kOtherParticle:
        if (t.other_particle() < 0) {
          check.Add(f + ".other_particle",
                    "must be a particle id >= 0 (got " + std::to_string(t.other_particle()) + ")");
        } else if (t.other_particle() == t.particle()) {
          check.Add(f + ".other_particle",
                    "is the particle itself (" + std::to_string(t.particle()) + ")");
        }
        break;
      case v1::TracedContact::kWall:
        if (t.wall() < 0 || t.wall() >= scene.walls_size()) {
          check.Add(f + ".wall", "wall index " + std::to_string(t.wall()) + " is out of range: " +
                                     (scene.walls_size() == 0
                                          ? std::string("the scene has no walls (any_wall traces "
                                                        "the container's)")
                                          : "the scene has walls[0] to walls[" +
                                                std::to_string(scene.walls_size() - 1) + "]"));
        }
        break;
      case v1::TracedContact::kAnyWall:
        if (!t.any_wall()) check.Add(f + ".any_wall", "must be true (or name another partner)");
        if (!has_walls) check.Add(f + ".any_wall", "the scene has no walls and no container");
        break;
      case v1::TracedContact::kFirstContacts:
        if (t.first_contacts() <= 0)
          check.Add(f + ".first_contacts",
                    "must be > 0 (got " + std::to_string(t.first_contacts()) + ")");
        break;
      case v1::TracedContact::PARTNER_NOT_SET:
        check.Add(f, "needs a partner: other_particle, wall, any_wall or first_contacts");
        break;
    }
  }
  if (SceneCountsItsParticles(scene)) CheckTracedParticleIds(scene, scene.particles_size(), issues);
}

}  // namespace

bool SceneCountsItsParticles(const v1::Scene& scene) {
  return !scene.has_chute() && scene.particles_csv().empty();
}

void CheckTracedParticleIds(const v1::Scene& scene, int64_t particles,
                            std::vector<SceneIssue>* issues) {
  const auto unknown = [&](const std::string& field, int64_t id) {
    if (id < particles) return;  // (negative ids are ValidateScene's)
    const std::string known = particles == 0 ? std::string("the scene has no particles")
                                             : "the scene has " + std::to_string(particles) +
                                                   " particles (ids 0 to " +
                                                   std::to_string(particles - 1) + ")";
    issues->push_back({field, "unknown particle id " + std::to_string(id) + ": " + known});
  };
  for (int i = 0; i < scene.output().traces_size(); ++i) {
    const v1::TracedContact& t = scene.output().traces(i);
    const std::string f = Index("output.traces", i);
    unknown(f + ".particle", t.particle());
    if (t.has_other_particle()) unknown(f + ".other_particle", t.other_particle());
  }
}

std::vector<SceneIssue> ValidateScene(const v1::Scene& scene) {
  std::vector<SceneIssue> issues;
  Checker check(&issues);
  if (scene.name().size() > kMaxNameLength) {
    check.Add("name", "longer than " + std::to_string(kMaxNameLength) + " characters (" +
                          std::to_string(scene.name().size()) + ")");
  }
  if (scene.description().size() > kMaxDescriptionLength) {
    check.Add("description", "longer than " + std::to_string(kMaxDescriptionLength) +
                                 " characters (" + std::to_string(scene.description().size()) +
                                 ")");
  }
  // the pair table is materials^2 entries
  if (scene.materials_size() > kMaxMaterials) {
    check.Add("materials", std::to_string(scene.materials_size()) + " materials, more than " +
                               std::to_string(kMaxMaterials));
    return issues;
  }
  if (scene.walls_size() > kMaxWalls) {
    check.Add("walls", std::to_string(scene.walls_size()) + " walls, more than " +
                           std::to_string(kMaxWalls));
    return issues;
  }

  // materials
  std::set<std::string> names;
  for (int i = 0; i < scene.materials_size(); ++i) {
    const auto& m = scene.materials(i);
    const std::string f = Index("materials", i);
    if (m.name().empty()) check.Add(f + ".name", "must not be empty");
    if (!names.insert(m.name()).second && !m.name().empty()) {
      check.Add(f + ".name", "'" + m.name() + "' is defined twice");
    }
    check.Positive(f + ".density", m.density());
    check.Positive(f + ".youngs_modulus", m.youngs_modulus());
    check.InRange(f + ".poisson_ratio", m.poisson_ratio(), -1.0, 0.5, true, true);
    check.NonNegative(f + ".alpha", m.alpha());
    check.NonNegative(f + ".epsd_rolling_friction", m.epsd_rolling_friction());
  }
  auto known = [&](const std::string& field, const std::string& name) {
    if (name.empty()) {
      check.Add(field, "must name a material");
    } else if (!names.count(name)) {
      check.Add(field, "unknown material '" + name + "'");
    }
  };

  // which pairs the scene will need
  std::set<std::string> particle_materials, wall_materials;
  if (scene.has_chute()) particle_materials.insert(scene.chute().material());
  for (const auto& p : scene.particles()) particle_materials.insert(p.material());
  if (scene.has_container()) wall_materials.insert(scene.container().wall_material());
  for (const auto& w : scene.walls()) wall_materials.insert(w.material());

  std::set<std::pair<std::string, std::string>> pairs_seen;
  for (int i = 0; i < scene.pairs_size(); ++i) {
    const auto& p = scene.pairs(i);
    const std::string f = Index("pairs", i);
    known(f + ".material_a", p.material_a());
    known(f + ".material_b", p.material_b());
    CheckRestitutionAndFriction(check, f, p.restitution(), p.sliding_friction());
    const auto key = std::minmax(p.material_a(), p.material_b());
    if (!pairs_seen.insert(key).second) {
      check.Add(f, "pair '" + key.first + "'-'" + key.second + "' is defined twice");
    }
  }
  std::set<std::pair<std::string, std::string>> wall_pairs_seen;
  for (int i = 0; i < scene.wall_pairs_size(); ++i) {
    const auto& p = scene.wall_pairs(i);
    const std::string f = Index("wall_pairs", i);
    known(f + ".particle_material", p.particle_material());
    known(f + ".wall_material", p.wall_material());
    CheckRestitutionAndFriction(check, f, p.restitution(), p.sliding_friction());
    if (!wall_pairs_seen.insert({p.particle_material(), p.wall_material()}).second) {
      check.Add(
          f, "pair '" + p.particle_material() + "'-'" + p.wall_material() + "' is defined twice");
    }
  }
  for (const auto& a : particle_materials) {
    if (!names.count(a)) continue;
    for (const auto& b : particle_materials) {
      if (names.count(b) && !pairs_seen.count(std::minmax(a, b)) && a <= b) {
        check.Add("pairs", "no entry for particle materials '" + a + "' and '" + b + "'");
      }
    }
    for (const auto& w : wall_materials) {
      if (names.count(w) && !wall_pairs_seen.count({a, w})) {
        check.Add("wall_pairs",
                  "no entry for particle material '" + a + "' on wall material '" + w + "'");
      }
    }
  }

  if (scene.has_gravity()) check.Vector("gravity", scene.gravity());

  // container and chute
  if (scene.has_container()) {
    const auto& c = scene.container();
    check.Length("container.width", c.width());
    check.Length("container.depth", c.depth());
    check.Length("container.height", c.height());
    known("container.wall_material", c.wall_material());
  }
  if (scene.has_chute()) {
    const auto& ch = scene.chute();
    if (!scene.has_container()) check.Add("chute", "a chute needs a container to fill");
    check.Length("chute.width", ch.width());
    check.NonNegative("chute.depth", ch.depth());
    check.Length("chute.height", ch.height());
    check.NonNegative("chute.x_offset", ch.x_offset());
    if (ch.depth() != 0.0) check.Length("chute.depth", ch.depth());
    if (ch.has_exit_height()) check.Finite("chute.exit_height", ch.exit_height());
    check.Positive("chute.feed_velocity", ch.feed_velocity());
    check.InRange("chute.packing_fraction", ch.packing_fraction(), 0.0, 0.45, true, false);
    if (ch.particle_count() < 0) check.Add("chute.particle_count", "must be >= 0");
    known("chute.material", ch.material());
    const auto& sd = ch.size_distribution();
    check.Positive("chute.size_distribution.geometric_mean", sd.geometric_mean());
    if (check.Finite("chute.size_distribution.geometric_std", sd.geometric_std()) &&
        sd.geometric_std() < 1.0) {
      check.Add("chute.size_distribution.geometric_std",
                "must be >= 1 (got " + Number(sd.geometric_std()) + ")");
    }
    check.InRange("chute.size_distribution.d_min", sd.d_min(), kMinDiameter, kMaxDiameter, false,
                  false);
    check.InRange("chute.size_distribution.d_max", sd.d_max(), kMinDiameter, kMaxDiameter, false,
                  false);
    if (sd.d_min() > sd.d_max()) {
      check.Add("chute.size_distribution.d_max", "must be >= d_min (" + Number(sd.d_min()) + " m)");
    }
    if (scene.has_container()) {
      const auto& c = scene.container();
      const double depth = ch.depth() > 0.0 ? ch.depth() : c.depth();
      if (ch.x_offset() + ch.width() > c.width() + 1e-12) {
        check.Add("chute.x_offset", "chute spans x up to " + Number(ch.x_offset() + ch.width()) +
                                        " m, beyond the container width " + Number(c.width()) +
                                        " m");
      }
      if (depth > c.depth() + 1e-12) {
        check.Add("chute.depth", "must not exceed the container depth " + Number(c.depth()) + " m");
      }
      if (sd.d_max() > 0.0 && (sd.d_max() >= ch.width() || sd.d_max() >= depth)) {
        check.Add("chute.size_distribution.d_max",
                  "a " + Number(sd.d_max()) + " m sphere does not fit the chute cross-section " +
                      Number(ch.width()) + " x " + Number(depth) + " m");
      }
      if (ch.has_exit_height() && ch.exit_height() <= 0.0) {
        check.Add("chute.exit_height", "must be > 0 (above the container floor)");
      }
      // physical consistency: chute capacity and the container's
      const bool sizes_ok = sd.geometric_mean() > 0 && sd.geometric_std() >= 1 && sd.d_min() > 0 &&
                            sd.d_min() <= sd.d_max() && ch.packing_fraction() > 0;
      if (sizes_ok && ch.width() > 0 && ch.height() > 0 && depth > 0) {
        const LogNormalSizes sizes{sd.geometric_mean(), sd.geometric_std(), sd.d_min(), sd.d_max()};
        const double mean_volume = MeanSphereVolume(sizes);
        const double chute_solid = ch.packing_fraction() * ch.width() * depth * ch.height();
        const double solid = ch.particle_count() > 0
                                 ? static_cast<double>(ch.particle_count()) * mean_volume
                                 : chute_solid;
        if (ch.particle_count() > 0 && solid > chute_solid * 1.0001) {
          check.Add("chute.particle_count",
                    std::to_string(ch.particle_count()) +
                        " particles of this size distribution are about " + Number(solid) +
                        " m^3 of solid, but the chute (" + Number(ch.height()) + " x " +
                        Number(ch.width()) + " x " + Number(depth) + " m) at " +
                        Number(100 * ch.packing_fraction()) + " % packing holds " +
                        Number(chute_solid) + " m^3 (about " +
                        std::to_string(static_cast<int64_t>(chute_solid / mean_volume)) +
                        " particles)");
        }
        const double exit = ch.has_exit_height() ? ch.exit_height() : c.height();
        const double capacity = 0.6 * c.width() * c.depth() * std::min(exit, c.height());
        if (c.width() > 0 && c.depth() > 0 && solid > capacity) {
          check.Add("chute", "the fed solid, " + Number(solid) +
                                 " m^3, exceeds what the container holds below the "
                                 "chute exit at 60 % packing, " +
                                 Number(capacity) + " m^3");
        }
      }
    }
  }

  // explicit particles and walls
  for (int i = 0; i < scene.particles_size(); ++i) {
    const auto& p = scene.particles(i);
    const std::string f = Index("particles", i);
    check.Point(f + ".position", p.position());
    check.Vector(f + ".velocity", p.velocity());
    check.Vector(f + ".angular_velocity", p.angular_velocity());
    check.InRange(f + ".diameter", p.diameter(), kMinDiameter, kMaxDiameter, false, false);
    known(f + ".material", p.material());
  }
  for (int i = 0; i < scene.walls_size(); ++i) {
    const auto& w = scene.walls(i);
    const std::string f = Index("walls", i);
    known(f + ".material", w.material());
    if (w.has_plane()) {
      check.Point(f + ".plane.point", w.plane().point());
      check.Vector(f + ".plane.normal", w.plane().normal());
      const auto& n = w.plane().normal();
      if (n.x() == 0 && n.y() == 0 && n.z() == 0)
        check.Add(f + ".plane.normal", "must not be zero");
    } else if (w.has_box()) {
      const auto& b = w.box();
      check.Point(f + ".box.min", b.min());
      check.Point(f + ".box.max", b.max());
      if (!(b.min().x() < b.max().x() && b.min().y() < b.max().y() && b.min().z() < b.max().z())) {
        check.Add(f + ".box", "min must be below max on every axis");
      }
    } else {
      check.Add(f, "needs a plane or a box");
    }
  }
  if (!scene.has_chute() && scene.particles_size() == 0 && scene.particles_csv().empty()) {
    check.Add("particles", "the scene has no particles: give a chute, particles or particles_csv");
  }

  // rolling and numerics
  if (!v1::RollingModel_IsValid(scene.rolling().model()))
    check.Add("rolling.model", "unknown rolling model");
  check.InRange("rolling.epsd_damping_ratio", scene.rolling().epsd_damping_ratio(), 0.0, 1.0, false,
                false);
  if (scene.rolling().spin_floor() != 0.0)
    check.Positive("rolling.spin_floor", scene.rolling().spin_floor());
  const auto& num = scene.numerics();
  if (!v1::Accuracy_IsValid(num.accuracy()))
    check.Add("numerics.accuracy", "unknown accuracy preset");
  if (num.has_time_step()) check.Positive("numerics.time_step", num.time_step());
  if (num.has_rayleigh_fraction()) {
    check.InRange("numerics.rayleigh_fraction", num.rayleigh_fraction(), 0.0, 1.0, true, false);
  }
  if (num.has_restitution_tolerance()) {
    check.InRange("numerics.restitution_tolerance", num.restitution_tolerance(), 0.0, 1.0, true,
                  false);
  }
  if (num.has_stiffness_scale())
    check.InRange("numerics.stiffness_scale", num.stiffness_scale(), 0.0, 1.0, true, false);
  if (num.has_neighbor_skin()) check.Positive("numerics.neighbor_skin", num.neighbor_skin());
  if (num.threads() < 0) check.Add("numerics.threads", "must be >= 0 (0 = all cores)");
  if (num.has_max_impact_speed())
    check.Positive("numerics.max_impact_speed", num.max_impact_speed());
  if (num.has_max_initial_overlap()) {
    check.InRange("numerics.max_initial_overlap", num.max_initial_overlap(), 0.0, 0.1, false,
                  false);
  }
  check.NonNegative("numerics.end.max_time", num.end().max_time());
  if (num.end().max_time() == 0.0 && !scene.has_chute()) {
    check.Add("numerics.end.max_time", "must be > 0 for a scene without a chute");
  }
  if (num.end().has_rest_kinetic_energy()) {
    check.NonNegative("numerics.end.rest_kinetic_energy", num.end().rest_kinetic_energy());
  }
  if (num.end().has_hold_time()) check.NonNegative("numerics.end.hold_time", num.end().hold_time());
  check.NonNegative("output.snapshot_interval", scene.output().snapshot_interval());
  CheckTraces(check, scene, &issues);

  // analysis
  const auto& an = scene.analysis();
  if (an.class_edges_size() > kMaxSizeClasses + 1) {
    check.Add("analysis.class_edges", std::to_string(an.class_edges_size()) +
                                          " edges, more than the " +
                                          std::to_string(kMaxSizeClasses + 1) + " of " +
                                          std::to_string(kMaxSizeClasses) + " size classes");
    return issues;
  }
  if (!v1::Normalization_IsValid(an.normalization()))
    check.Add("analysis.normalization",
              "unknown normalization " + std::to_string(an.normalization()));
  if (an.x_sections() > kMaxSections)
    check.Add("analysis.x_sections", "must be <= " + std::to_string(kMaxSections));
  if (an.z_sections() > kMaxSections)
    check.Add("analysis.z_sections", "must be <= " + std::to_string(kMaxSections));
  for (int i = 0; i < an.class_edges_size(); ++i) {
    check.NonNegative(Index("analysis.class_edges", i), an.class_edges(i));
    if (i > 0 && !(an.class_edges(i) > an.class_edges(i - 1))) {
      check.Add(Index("analysis.class_edges", i), "edges must be strictly ascending");
    }
  }
  if (an.class_edges_size() == 1) check.Add("analysis.class_edges", "need at least two edges");
  if (an.x_sections() < 0) check.Add("analysis.x_sections", "must be > 0");
  if (an.z_sections() < 0) check.Add("analysis.z_sections", "must be > 0");
  const int x_sections = an.x_sections() > 0 ? an.x_sections() : 9;
  for (int i = 0; i < an.ranges_size(); ++i) {
    const auto& r = an.ranges(i);
    const std::string f = Index("analysis.ranges", i);
    if (r.first() < 1 || r.last() > x_sections || r.first() >= r.last()) {
      check.Add(f, "must satisfy 1 <= first < last <= x_sections (" + std::to_string(x_sections) +
                       "), got " + std::to_string(r.first()) + "-" + std::to_string(r.last()));
    }
  }
  if (an.has_x_min() && an.has_x_max() && !(an.x_min() < an.x_max())) {
    check.Add("analysis.x_max", "must be > analysis.x_min");
  }
  return issues;
}

std::string FormatIssues(const std::vector<SceneIssue>& issues) {
  std::string text;
  for (const auto& issue : issues) text += issue.ToString() + "\n";
  return text;
}

}  // namespace segfill
