// Stability of hard cases, each with a pass criterion (docs/validation.md):
// size ratio 10:1, real stiffness at 10 m/s, very low restitution, high
// rolling resistance at high spin, initially overlapping particles, a resting
// pile held for 10 s, and the run summary's energy balance.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "chute_packing.h"
#include "contact_laws.h"
#include "energy_helpers.h"
#include "runner.h"
#include "scene_io.h"
#include "size_distribution.h"
#include "test_scenes.h"

namespace segfill {
namespace {

using testing::AddParticle;
using testing::CompileOrDie;
using testing::MeasureBalance;
using testing::Simulation;
using testing::TwoMaterialScene;

constexpr double kG = 9.81;

// the paper's glass beads (Table 1) on acryl walls, with gravity
v1::Scene GlassBeads(double stiffness_scale, double restitution = 0.0799) {
  v1::Scene scene = TwoMaterialScene(4.9e9, restitution, 0.13, 4e-6);
  scene.mutable_materials(0)->set_density(2650);
  scene.mutable_materials(0)->set_poisson_ratio(0.23);
  scene.mutable_materials(1)->set_density(1180);
  scene.mutable_materials(1)->set_youngs_modulus(2.94e9);
  scene.mutable_materials(1)->set_poisson_ratio(0.3);
  scene.mutable_wall_pairs(0)->set_restitution(0.182);
  scene.mutable_wall_pairs(0)->set_sliding_friction(0.396);
  scene.mutable_gravity()->set_z(-kG);
  scene.mutable_rolling()->set_model(v1::ROLLING_PAPER);
  scene.mutable_numerics()->set_stiffness_scale(stiffness_scale);
  return scene;
}

void AddBox(v1::Scene* scene, double x, double y, double z) {
  auto* box = scene->add_walls();
  box->set_material("wall");
  box->mutable_box()->mutable_max()->set_x(x);
  box->mutable_box()->mutable_max()->set_y(y);
  box->mutable_box()->mutable_max()->set_z(z);
  box->mutable_box()->set_open_top(true);
}

// every particle centre inside the open box [0, x] x [0, y] x [0, inf)
// by at least its radius less the allowed overlap
int64_t OutsideBox(const State& s, double x, double y, double slack) {
  int64_t out = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    const double r = s.radius[i] - slack * 2 * s.radius[i];
    const Vec3& p = s.x[i];
    if (p.x() < r || p.x() > x - r || p.y() < r || p.y() > y - r || p.z() < r) ++out;
  }
  return out;
}

// pairs whose overlap is beyond `ratio` of the smaller diameter: a particle
// passing through another shows as a deep overlap at the end
int64_t DeepOverlaps(const State& s, double ratio) {
  int64_t deep = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    for (size_t j = i + 1; j < s.size(); ++j) {
      const double overlap = s.radius[i] + s.radius[j] - (s.x[j] - s.x[i]).norm();
      if (overlap > ratio * 2 * std::min(s.radius[i], s.radius[j])) ++deep;
    }
  }
  return deep;
}

double MaxSpeed(const State& s) {
  double v = 0;
  for (size_t i = 0; i < s.size(); ++i) v = std::max(v, s.v[i].norm());
  return v;
}

int64_t StepsFor(const Simulation& sim, double seconds) {
  return static_cast<int64_t>(std::llround(seconds / sim.model.numerics.time_step));
}

// --- size ratio 10:1 ---------------------------------------------------------

// a 20 mm sphere dropped at 1 m/s onto two layers of 2 mm spheres (a simple
// cubic stack in a 24 mm box), real stiffness
TEST(SizeRatio, DISABLED_BigSphereOnABedOfSmallOnesNeitherPassesThroughNorOverlapsDeeply) {
  v1::Scene scene = GlassBeads(1.0);
  constexpr double d = 0.002, big = 0.02, width = 0.024;
  AddBox(&scene, width, width, 0.1);
  const int n = static_cast<int>(width / d);
  for (int k = 0; k < 2; ++k) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i)
        AddParticle(&scene, (i + 0.5) * d, (j + 0.5) * d, (k + 0.5) * d, d);
    }
  }
  const double bed_top = 2 * d;
  AddParticle(&scene, 0.5 * width, 0.5 * width, bed_top + 0.5 * big + 0.001, big)
      ->mutable_velocity()
      ->set_z(-1.0);
  Simulation sim(CompileOrDie(scene), 2);
  const size_t ball = sim.state.size() - 1;
  sim.Run(StepsFor(sim, 0.06));
  RecordProperty("max_overlap_ratio", testing::Num(sim.state.max_overlap_ratio));
  EXPECT_LT(sim.state.max_overlap_ratio, 0.01);
  EXPECT_EQ(OutsideBox(sim.state, width, width, 0.01), 0);
  EXPECT_EQ(DeepOverlaps(sim.state, 0.01), 0);
  // the ball rests on the bed: above the floor by more than a small sphere
  EXPECT_GT(sim.state.x[ball].z() - 0.5 * big, 0.5 * d);
  EXPECT_LT(MaxSpeed(sim.state), 0.01);
}

// the paper's 2-20 mm log-normal distribution poured into a box from a loose
// random packing; real stiffness
TEST(SizeRatio, DISABLED_PapersDistributionPiledInABoxComesToRestWithinOnePercentOverlap) {
  v1::Scene scene = GlassBeads(1.0);
  constexpr double width = 0.08, depth = 0.04;
  AddBox(&scene, width, depth, 0.3);
  std::mt19937_64 rng(5);
  const LogNormalSizes sizes{0.0084, 1.38, 0.002, 0.02};
  const std::vector<double> d = SampleDiameters(sizes, 0.0, 60, rng);
  const auto packing = PackSpheres(Vec3(0, 0, 0), Vec3(width, depth, 0.06), d, rng);
  ASSERT_TRUE(packing.error.empty()) << packing.error;
  double d_min = 1;
  for (size_t i = 0; i < packing.centres.size(); ++i) {
    const Vec3& c = packing.centres[i];
    AddParticle(&scene, c.x(), c.y(), c.z(), packing.diameters[i]);
    d_min = std::min(d_min, packing.diameters[i]);
  }
  ASSERT_LT(d_min, 0.004);
  Simulation sim(CompileOrDie(scene), 2);
  sim.Run(StepsFor(sim, 0.25));
  RecordProperty("max_overlap_ratio", testing::Num(sim.state.max_overlap_ratio));
  EXPECT_LT(sim.state.max_overlap_ratio, 0.01);
  EXPECT_EQ(OutsideBox(sim.state, width, depth, 0.01), 0);
  EXPECT_EQ(DeepOverlaps(sim.state, 0.01), 0);
  EXPECT_LT(MeanKineticEnergy(sim.state), sim.model.numerics.rest_kinetic_energy);
}

// --- real stiffness with the automatic time step -----------------------------

// 2 mm spheres (the smallest of the paper, E = 4.9 GPa) at 10 m/s, pair and
// wall, with the step CompileModel chooses: the peak overlap is Hertz's, the
// rebound at most the input speed, no NaN
TEST(RealStiffness, DISABLED_TenMetresPerSecondImpactsStayBoundedWithTheAutomaticStep) {
  for (bool wall : {false, true}) {
    v1::Scene scene = GlassBeads(1.0);
    scene.mutable_gravity()->set_z(0.0);
    scene.mutable_pairs(0)->set_sliding_friction(0.0);
    scene.mutable_wall_pairs(0)->set_sliding_friction(0.0);
    constexpr double d = 0.002, r = 0.001, v = 10.0;
    if (wall) {
      auto* w = scene.add_walls();
      w->set_material("wall");
      w->mutable_plane()->mutable_normal()->set_z(1.0);
      AddParticle(&scene, 0, 0, r + 1e-6, d)->mutable_velocity()->set_z(-v);
    } else {
      AddParticle(&scene, 0, 0, -r - 1e-6, d)->mutable_velocity()->set_z(0.5 * v);
      AddParticle(&scene, 0, 0, r + 1e-6, d)->mutable_velocity()->set_z(-0.5 * v);
    }
    Simulation sim(CompileOrDie(scene));
    const double mass = 2650 * std::numbers::pi / 6 * d * d * d;
    const double e_star = wall ? contact::EffectiveYoungsModulus(4.9e9, 0.23, 2.94e9, 0.3)
                               : contact::EffectiveYoungsModulus(4.9e9, 0.23, 4.9e9, 0.23);
    const double m_star = wall ? mass : 0.5 * mass, r_star = wall ? r : 0.5 * r;
    // undamped peak: the damped one is lower
    const double peak = contact::HertzPeakOverlap(m_star, e_star, r_star, v);
    sim.Run(StepsFor(sim, 5 * contact::HertzContactDuration(m_star, e_star, r_star, v)));
    SCOPED_TRACE(wall ? "wall" : "pair");
    RecordProperty(std::string(wall ? "wall" : "pair") + "_peak_over_hertz",
                   testing::Num(sim.state.max_overlap_ratio * 2 * r / peak));
    EXPECT_LE(sim.state.max_overlap_ratio * 2 * r, 1.01 * peak);
    EXPECT_GT(sim.state.max_overlap_ratio * 2 * r, 0.5 * peak);
    EXPECT_LE(MaxSpeed(sim.state), (wall ? 1.0 : 0.5) * v * 0.3);  // e = 0.18 / 0.08: well below
    for (size_t i = 0; i < sim.state.size(); ++i) {
      EXPECT_TRUE(sim.state.x[i].allFinite() && sim.state.v[i].allFinite());
    }
  }
}

// a 20 mm sphere at 5 m/s squeezes a 2 mm sphere against the floor: two
// Hertz contacts in series carry the same force F, so
// (1/2) M v^2 = (2/5) F^(5/3) (K1^(-2/3) + K2^(-2/3)), K = (4/3) E* sqrt(R*),
// and each overlap is (F/K)^(2/3) (the small sphere's inertia neglected)
TEST(RealStiffness, DISABLED_SandwichedSmallSphereStaysWithinTheSeriesHertzBound) {
  v1::Scene scene = GlassBeads(1.0, 1.0);
  scene.mutable_gravity()->set_z(0.0);
  scene.mutable_wall_pairs(0)->set_restitution(1.0);
  scene.mutable_pairs(0)->set_sliding_friction(0.0);
  scene.mutable_wall_pairs(0)->set_sliding_friction(0.0);
  auto* w = scene.add_walls();
  w->set_material("wall");
  w->mutable_plane()->mutable_normal()->set_z(1.0);
  constexpr double d = 0.002, big = 0.02, v = 5.0;
  AddParticle(&scene, 0, 0, 0.5 * d, d);
  AddParticle(&scene, 0, 0, d + 0.5 * big + 1e-6, big)->mutable_velocity()->set_z(-v);
  Simulation sim(CompileOrDie(scene));
  const double mass = 2650 * std::numbers::pi / 6 * big * big * big;
  const double k_pair = 4.0 / 3.0 * contact::EffectiveYoungsModulus(4.9e9, 0.23, 4.9e9, 0.23) *
                        std::sqrt(contact::EffectiveRadius(0.5 * d, 0.5 * big));
  const double k_wall =
      4.0 / 3.0 * contact::EffectiveYoungsModulus(4.9e9, 0.23, 2.94e9, 0.3) * std::sqrt(0.5 * d);
  const double force = std::pow(
      0.5 * mass * v * v / (0.4 * (std::pow(k_pair, -2.0 / 3.0) + std::pow(k_wall, -2.0 / 3.0))),
      0.6);
  const double pair_overlap = std::pow(force / k_pair, 2.0 / 3.0);
  const double wall_overlap = std::pow(force / k_wall, 2.0 / 3.0);
  double peak_pair = 0, peak_wall = 0;
  const int64_t steps = StepsFor(sim, 1e-4);
  for (int64_t i = 0; i < steps; ++i) {
    sim.Run(1);
    peak_wall = std::max(peak_wall, 0.5 * d - sim.state.x[0].z());
    peak_pair = std::max(peak_pair, 0.5 * (d + big) - (sim.state.x[1] - sim.state.x[0]).norm());
  }
  RecordProperty("pair_overlap_over_theory", testing::Num(peak_pair / pair_overlap));
  RecordProperty("wall_overlap_over_theory", testing::Num(peak_wall / wall_overlap));
  EXPECT_NEAR(peak_pair, pair_overlap, 0.05 * pair_overlap);
  EXPECT_NEAR(peak_wall, wall_overlap, 0.05 * wall_overlap);
  EXPECT_GT(sim.state.v[1].z(), 0.0);  // rebounded
  EXPECT_LE(sim.state.v[1].norm(), v * 1.001);
}

// --- very low restitution -----------------------------------------------------

// e = 0.01 and the paper's 0.0799, pair and wall, automatic step: the contact
// force never pulls, the spheres separate (no sticking) at the input e, and a
// sphere resting on the floor under gravity holds Hertz's static overlap
class LowRestitution : public ::testing::TestWithParam<double> {};

TEST_P(LowRestitution, DISABLED_NeverPullsNeverSticksAndRestsStably) {
  const double e = GetParam();
  constexpr double d = 0.002, r = 0.001, v = 1.0;
  for (bool wall : {false, true}) {
    SCOPED_TRACE(wall ? "wall" : "pair");
    v1::Scene scene = GlassBeads(1.0, e);
    scene.mutable_gravity()->set_z(0.0);
    scene.mutable_wall_pairs(0)->set_restitution(e);
    if (wall) {
      auto* w = scene.add_walls();
      w->set_material("wall");
      w->mutable_plane()->mutable_normal()->set_z(1.0);
      AddParticle(&scene, 0, 0, r + 1e-6, d)->mutable_velocity()->set_z(-v);
    } else {
      AddParticle(&scene, 0, 0, -r - 1e-6, d)->mutable_velocity()->set_z(0.5 * v);
      AddParticle(&scene, 0, 0, r + 1e-6, d)->mutable_velocity()->set_z(-0.5 * v);
    }
    Simulation sim(CompileOrDie(scene));
    const size_t top = sim.state.size() - 1;
    bool touched = false, separated = false;
    for (int i = 0; i < 20000 && !separated; ++i) {
      sim.Run(1);
      // the force on the upper sphere points up (or is zero) at every step
      ASSERT_GE(sim.state.force[top].z(), 0.0) << "pulled at step " << i;
      const double gap =
          wall ? sim.state.x[0].z() - r : (sim.state.x[1] - sim.state.x[0]).norm() - d;
      touched |= gap < 0;
      separated = touched && gap > 0;
    }
    ASSERT_TRUE(separated) << "stuck";
    const double approach = wall ? -sim.state.v[0].z() : sim.state.v[0].z() - sim.state.v[1].z();
    RecordProperty(std::string(wall ? "wall" : "pair") + "_restitution",
                   testing::Num(-approach / v));
    EXPECT_NEAR(-approach / v, e, std::max(0.03 * e, 1e-3));
  }
  // resting on the floor under gravity: Hertz's static overlap, no creep
  v1::Scene scene = GlassBeads(1.0, e);
  scene.mutable_wall_pairs(0)->set_restitution(e);
  auto* w = scene.add_walls();
  w->set_material("wall");
  w->mutable_plane()->mutable_normal()->set_z(1.0);
  AddParticle(&scene, 0, 0, r, d);
  Simulation sim(CompileOrDie(scene));
  sim.Run(StepsFor(sim, 0.02));
  const double mass = 2650 * std::numbers::pi / 6 * d * d * d;
  const double k =
      4.0 / 3.0 * contact::EffectiveYoungsModulus(4.9e9, 0.23, 2.94e9, 0.3) * std::sqrt(r);
  const double overlap = std::pow(mass * kG / k, 2.0 / 3.0);
  EXPECT_NEAR(r - sim.state.x[0].z(), overlap, 0.01 * overlap);
  EXPECT_LT(std::abs(sim.state.v[0].z()), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Restitution, LowRestitution, ::testing::Values(0.01, 0.0799));

// --- high rolling resistance at high spin -------------------------------------

// alumina's alpha (8e-5 s^2 in the demo scenes' scale: 20x glass beads') at
// 1000 rad/s, on a floor and in a corner (three contacts share the limiter):
// the spin falls monotonically to rest, never flips sign, and the mechanical
// energy never rises
TEST(HighRollingResistance, LimiterHoldsWithoutOscillationOrEnergyGain) {
  for (bool corner : {false, true}) {
    SCOPED_TRACE(corner ? "corner" : "floor");
    v1::Scene scene = GlassBeads(1.0);
    scene.mutable_materials(0)->set_alpha(8e-5);
    scene.mutable_wall_pairs(0)->set_sliding_friction(0.0);  // spin against rolling only
    constexpr double d = 0.01, r = 0.005;
    if (corner) {
      AddBox(&scene, 0.05, 0.05, 0.05);
      AddParticle(&scene, r, r, r, d)->mutable_angular_velocity()->set_z(0.0);
    } else {
      auto* w = scene.add_walls();
      w->set_material("wall");
      w->mutable_plane()->mutable_normal()->set_z(1.0);
      AddParticle(&scene, 0, 0, r, d);
    }
    scene.mutable_particles(0)->mutable_angular_velocity()->set_x(1000.0);
    Simulation sim(CompileOrDie(scene));
    sim.Run(StepsFor(sim, 0.005));  // settle the contacts
    auto mechanical = [&]() {
      const EnergySnapshot e = MeasureEnergy(sim.model, sim.state);
      return e.kinetic + e.potential + e.elastic;
    };
    double previous_w = sim.state.w[0].x(), previous_e = mechanical();
    const double scale = 0.5 * 0.4 * sim.state.mass[0] * r * r * 1e6;  // spin energy at 1000 rad/s
    int flips = 0;
    const int64_t steps = StepsFor(sim, 0.5);
    for (int64_t i = 0; i < steps; ++i) {
      sim.Run(1);
      const double w = sim.state.w[0].x(), e = mechanical();
      if (w < 0) ++flips;
      ASSERT_LE(w, previous_w + 1e-9) << "spin grew at t = " << sim.state.time;
      ASSERT_LE(e, previous_e + 1e-9 * scale) << "energy rose at t = " << sim.state.time;
      previous_w = w;
      previous_e = e;
    }
    EXPECT_EQ(flips, 0);
    EXPECT_LT(sim.state.w[0].x(), 1000.0 / (1 + 2.5 * 8e-5 * kG / r * 1000 * 0.4));
  }
}

// --- initially overlapping particles -------------------------------------------

// a bad packing is refused with the overlap reported; one within
// numerics.max_initial_overlap (settable) is released, and its separation
// speed is bounded by the stored Hertz energy: v <= sqrt(2 U / m*)
TEST(InitialOverlap, RefusedWithTheOverlapOrReleasedAtABoundedSpeed) {
  constexpr double d = 0.004, r = 0.002;
  {
    v1::Scene scene = GlassBeads(1.0);
    AddParticle(&scene, 0, 0, 0, d);
    AddParticle(&scene, 0, 0, d - 0.05 * d, d);  // 5 % of the diameter
    Model model;
    std::vector<SceneIssue> issues;
    EXPECT_FALSE(CompileModel(scene, ".", &model, &issues));
    ASSERT_FALSE(issues.empty());
    EXPECT_NE(issues[0].reason.find("overlaps particles[1] by 0.0002 m (5 %"), std::string::npos)
        << issues[0].reason;
  }
  for (double allowed : {0.01, 0.1}) {
    SCOPED_TRACE(allowed);
    v1::Scene scene = GlassBeads(1.0);
    scene.mutable_gravity()->set_z(0.0);
    scene.mutable_numerics()->set_max_initial_overlap(allowed);
    const double overlap = 0.999 * allowed * d;
    AddParticle(&scene, 0, 0, 0, d);
    AddParticle(&scene, 0, 0, d - overlap, d);
    Simulation sim(CompileOrDie(scene));
    const double mass = 2650 * std::numbers::pi / 6 * d * d * d;
    const double stored = contact::HertzEnergy(
        contact::EffectiveYoungsModulus(4.9e9, 0.23, 4.9e9, 0.23), 0.5 * r, overlap);
    const double bound = std::sqrt(2 * stored / (0.5 * mass));  // relative speed
    double fastest = 0;
    for (int i = 0; i < 20000; ++i) {
      sim.Run(1);
      fastest = std::max(fastest, (sim.state.v[1] - sim.state.v[0]).norm());
    }
    RecordProperty("speed_over_bound_" + std::to_string(allowed), testing::Num(fastest / bound));
    EXPECT_LE(fastest, 1.01 * bound);
    EXPECT_GT((sim.state.x[1] - sim.state.x[0]).norm(), d);  // released
  }
}

// --- a resting pile held for 10 s --------------------------------------------

TEST(RestingPile, DISABLED_HeldForTenSecondsNeverGainsEnergyCreepsOrLeaks) {
  v1::Scene scene = GlassBeads(1e-3);
  constexpr double width = 0.06, depth = 0.03;
  AddBox(&scene, width, depth, 0.2);
  std::mt19937_64 rng(11);
  const LogNormalSizes sizes{0.0084, 1.38, 0.002, 0.02};
  const std::vector<double> d = SampleDiameters(sizes, 0.0, 40, rng);
  const auto packing = PackSpheres(Vec3(0, 0, 0), Vec3(width, depth, 0.06), d, rng);
  ASSERT_TRUE(packing.error.empty()) << packing.error;
  for (size_t i = 0; i < packing.centres.size(); ++i) {
    const Vec3& c = packing.centres[i];
    AddParticle(&scene, c.x(), c.y(), c.z(), packing.diameters[i]);
  }
  Simulation sim(CompileOrDie(scene), 1);
  sim.Run(StepsFor(sim, 1.0));  // pour and settle
  ASSERT_LT(MeanKineticEnergy(sim.state), sim.model.numerics.rest_kinetic_energy);
  const std::vector<Vec3> settled = sim.state.x;
  auto mechanical = [&]() {
    const EnergySnapshot e = MeasureEnergy(sim.model, sim.state);
    return e.kinetic + e.potential + e.elastic;
  };
  const double start = mechanical();
  double lowest = start, worst_rise = 0;
  const int64_t steps = StepsFor(sim, 10.0);
  for (int64_t i = 0; i < steps; i += 100) {
    sim.Run(100);
    const double e = mechanical();
    worst_rise = std::max(worst_rise, e - lowest);
    lowest = std::min(lowest, e);
  }
  double d_min = 1, creep = 0;
  for (size_t i = 0; i < sim.state.size(); ++i) {
    d_min = std::min(d_min, 2 * sim.state.radius[i]);
    creep = std::max(creep, (sim.state.x[i] - settled[i]).norm());
  }
  // energy: a rise of 1e-9 of m g d of the smallest particle at most
  EXPECT_LE(worst_rise, 1e-9 * 2650 * std::numbers::pi / 6 * std::pow(0.002, 4) * kG);
  RecordProperty("worst_rise_J", testing::Num(worst_rise));
  RecordProperty("creep_m", testing::Num(creep));
  EXPECT_LT(creep, 1e-3 * d_min);
  EXPECT_EQ(OutsideBox(sim.state, width, depth, 0.01), 0);
}

// --- the run summary's energy balance ----------------------------------------

// a small filling from the chute: the summary reports the balance, and it
// closes to the tolerance docs/validation.md states (2 %)
TEST(EnergyBalance, RunSummaryBalancesWithinTwoPercent) {
  v1::Scene scene;
  std::string error;
  ASSERT_TRUE(LoadSceneFile(std::string(SEGFILL_SOURCE_DIR) + "/scenes/demo-glass-beads.json",
                            &scene, &error))
      << error;
  scene.mutable_chute()->set_height(0.15);  // about 140 particles
  scene.mutable_numerics()->mutable_end()->set_max_time(1.0);
  RunControl control;
  control.threads = 2;
  const RunOutcome out = RunScene(scene, control);
  ASSERT_EQ(out.status, RunStatus::kCompleted) << out.error.message();
  const auto& e = out.summary.energy();
  RecordProperty("relative_error", testing::Num(e.relative_error()));
  EXPECT_LT(e.relative_error(), 0.02)
      << "injected " << e.injected() << " J, potential " << e.potential() << " J, damping "
      << e.dissipated_damping() << " J, friction " << e.dissipated_friction() << " J, rolling "
      << e.dissipated_rolling() << " J";
}

}  // namespace
}  // namespace segfill
