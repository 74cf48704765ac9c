// Stability of hard cases, each with a pass criterion (docs/validation.md):
// size ratio 10:1, real stiffness at 10 m/s, very low restitution, high
// rolling resistance at high spin, initially overlapping particles, a resting
// pile held for 10 s, and the run summary's energy balance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "chute_packing.h"
#include "contact_laws.h"
#include "energy_helpers.h"
#include "restitution.h"
#include "runner.h"
#include "scene_io.h"
#include "size_distribution.h"
#include "test_scenes.h"
#include "time_step.h"

namespace segfill {
namespace {

using testing::MeasureBalance;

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

// An impact at closing speed v (m/s) along z of spheres of diameter d (m),
// just apart: one on the floor plane z = 0, or two head on at +-v/2.
void AddHeadOnImpact(v1::Scene* scene, bool wall, double d, double v) {
  const double r = 0.5 * d;
  if (wall) {
    auto* w = scene->add_walls();
    w->set_material("wall");
    w->mutable_plane()->mutable_normal()->set_z(1.0);
    AddParticle(scene, 0, 0, r + 1e-6, d)->mutable_velocity()->set_z(-v);
  } else {
    AddParticle(scene, 0, 0, -r - 1e-6, d)->mutable_velocity()->set_z(0.5 * v);
    AddParticle(scene, 0, 0, r + 1e-6, d)->mutable_velocity()->set_z(-0.5 * v);
  }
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

int64_t StepsFor(const Simulation& sim, double seconds) {
  return static_cast<int64_t>(std::llround(seconds / sim.model.numerics.time_step));
}

// Hertz contacts in series (massless between): they carry the same force F,
// each contact's overlap is (F / K)^(2/3) with K = (4/3) E* sqrt(R*), and the
// stored energy (2/5) F^(5/3) sum K^(-2/3). For a stored energy U: the
// overlap of each contact, and the whole chain as one Hertz contact of
// K_s = (sum K^(-2/3))^(-3/2).
struct SeriesHertz {
  std::vector<double> overlap;  // m, per contact
  double stiffness = 0.0;       // K_s, N/m^1.5
};
SeriesHertz SeriesHertzAt(const std::vector<double>& k, double energy) {
  double compliance = 0.0;
  for (double ki : k) compliance += std::pow(ki, -2.0 / 3.0);
  const double force = std::pow(energy / (0.4 * compliance), 0.6);
  SeriesHertz out;
  for (double ki : k) out.overlap.push_back(std::pow(force / ki, 2.0 / 3.0));
  out.stiffness = std::pow(compliance, -1.5);
  return out;
}
double HertzK(double e_star, double r_star) { return 4.0 / 3.0 * e_star * std::sqrt(r_star); }

const double kGlassPair = contact::EffectiveYoungsModulus(4.9e9, 0.23, 4.9e9, 0.23);
const double kGlassWall = contact::EffectiveYoungsModulus(4.9e9, 0.23, 2.94e9, 0.3);
double GlassMass(double d) { return 2650 * std::numbers::pi / 6 * d * d * d; }

// --- size ratio 10:1 ---------------------------------------------------------

// a 20 mm sphere dropped at 1 m/s onto two layers of 2 mm spheres (a simple
// cubic stack in a 24 mm box), real stiffness, followed through its first
// impact. The ball lands between four spheres of the top layer: four columns
// (ball-sphere, sphere-sphere, sphere-floor) share its energy, each a Hertz
// series (the small spheres' inertia, 1/1000 of the ball's, neglected). The
// peak overlaps lie between that series' overlaps at the rebound energy (the
// stored energy at the turning point is at least what comes back) and at the
// impact energy (undamped). At 1 m/s they are 2.0-2.4 % of the small
// diameter (Hertz, not a numerical error: the issue's 1 % holds up to
// ~0.3 m/s here). The pair dashpots scale with the small spheres' m*, so the
// ball rebounds at e_eff ~ 0.86 (not the pair's 0.08) and bounces on for
// about a second: the bed's coming to rest is the pile case below.
TEST(SizeRatio, BigSphereOnABedOfSmallOnesStaysWithinHertzAndDoesNotPassThrough) {
  v1::Scene scene = GlassBeads(1.0);
  constexpr double d = 0.002, big = 0.02, width = 0.024, gap = 0.001, v0 = 1.0;
  AddBox(&scene, width, width, 0.1);
  const int n = static_cast<int>(width / d);
  for (int k = 0; k < 2; ++k) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i)
        AddParticle(&scene, (i + 0.5) * d, (j + 0.5) * d, (k + 0.5) * d, d);
    }
  }
  const double bed_top = 2 * d;
  AddParticle(&scene, 0.5 * width, 0.5 * width, bed_top + 0.5 * big + gap, big)
      ->mutable_velocity()
      ->set_z(-v0);
  Simulation sim(CompileOrDie(scene), 2);
  const size_t ball = sim.state.size() - 1, layer = static_cast<size_t>(n * n);
  // the ball and the bed are few enough to follow every contact class
  double peak_ball = 0, peak_pair = 0, peak_floor = 0, lowest = 1;
  bool touched = false;
  const int64_t limit = StepsFor(sim, 0.005);
  int64_t step = 0;
  for (; step < limit; ++step) {
    sim.Run(1);
    const State& st = sim.state;
    double ball_overlap = -1;
    for (size_t i = 0; i < ball; ++i) {
      ball_overlap =
          std::max(ball_overlap, st.radius[i] + st.radius[ball] - (st.x[ball] - st.x[i]).norm());
      peak_floor = std::max(peak_floor, st.radius[i] - st.x[i].z());
      if (i < layer) {
        peak_pair = std::max(peak_pair, 2 * st.radius[i] - (st.x[i + layer] - st.x[i]).norm());
      }
    }
    peak_ball = std::max(peak_ball, ball_overlap);
    lowest = std::min(lowest, st.x[ball].z() - 0.5 * big);
    touched |= ball_overlap > 0;
    if (touched && ball_overlap <= 0) break;
  }
  ASSERT_TRUE(touched && step < limit) << "the ball did not leave the bed within 5 ms";
  const double v_in = std::sqrt(v0 * v0 + 2 * kG * gap), v_out = sim.state.v[ball].z();
  const double m_ball = GlassMass(big);
  const std::vector<double> k = {HertzK(kGlassPair, contact::EffectiveRadius(0.5 * big, 0.5 * d)),
                                 HertzK(kGlassPair, 0.25 * d), HertzK(kGlassWall, 0.5 * d)};
  const SeriesHertz in = SeriesHertzAt(k, 0.5 * m_ball * v_in * v_in / 4);
  const SeriesHertz out = SeriesHertzAt(k, 0.5 * m_ball * v_out * v_out / 4);
  const double measured[] = {peak_ball, peak_pair, peak_floor};
  const char* names[] = {"ball", "pair", "floor"};
  for (int c = 0; c < 3; ++c) {
    SCOPED_TRACE(names[c]);
    RecordProperty(std::string(names[c]) + "_overlap_over_d", testing::Num(measured[c] / d));
    RecordProperty(std::string(names[c]) + "_over_series_hertz",
                   testing::Num(measured[c] / in.overlap[c]));
    EXPECT_LE(measured[c], 1.02 * in.overlap[c]);  // 2 %: the contacts lean 7 deg, preload
    EXPECT_GE(measured[c], out.overlap[c]);
  }
  RecordProperty("max_overlap_ratio", testing::Num(sim.state.max_overlap_ratio));
  RecordProperty("rebound_over_impact", testing::Num(v_out / v_in));
  EXPECT_GT(v_out, 0.0);
  EXPECT_LE(v_out, v_in);  // no energy gained
  // no pass-through: the ball never reaches below the top layer's spheres'
  // centres, and nothing is left deep in anything or in a wall (after the
  // ball has left, the bed's own contacts at <= 1 m/s are < 0.5 % deep)
  EXPECT_GT(lowest, 1.5 * d);
  EXPECT_EQ(OutsideBox(sim.state, width, width, 0.01), 0);
  EXPECT_EQ(DeepOverlaps(sim.state, 0.01), 0);
}

// the paper's 2-20 mm log-normal distribution poured into a box from a loose
// random packing, at E/100 (the standard preset's stiffness: at E the 0.25 s
// take 1.8 million steps of 0.14 us, over 5 min of CPU). 40 spheres drawn
// from the distribution, the smallest set to 2 mm and the largest to 20 mm
// (the distribution's bounds, so that the 10:1 ratio is in the pile: only
// 1.1 % of the spheres are below 4 mm, and a 60-sphere draw had none). The
// deepest overlap a pour can make is bounded by the worst single impact: the
// 20 mm sphere falling the whole packing height onto the 2 mm sphere on the
// floor, a Hertz series (sphere-sphere, sphere-floor) storing m g h.
constexpr double kPileScale = 1e-2, kPileWidth = 0.08, kPileDepth = 0.04, kPileHeight = 0.05;

v1::Scene PapersDistributionInABox() {
  v1::Scene scene = GlassBeads(kPileScale);
  AddBox(&scene, kPileWidth, kPileDepth, 0.3);
  std::mt19937_64 rng(5);
  const LogNormalSizes sizes{0.0084, 1.38, 0.002, 0.02};
  std::vector<double> d = SampleDiameters(sizes, 0.0, 40, rng);
  std::sort(d.begin(), d.end());
  d.front() = 0.002;
  d.back() = 0.02;
  const auto packing =
      PackSpheres(Vec3(0, 0, 0), Vec3(kPileWidth, kPileDepth, kPileHeight), d, rng);
  EXPECT_TRUE(packing.error.empty()) << packing.error;
  for (size_t i = 0; i < packing.centres.size(); ++i) {
    const Vec3& c = packing.centres[i];
    AddParticle(&scene, c.x(), c.y(), c.z(), packing.diameters[i]);
  }
  return scene;
}

TEST(SizeRatio, PapersDistributionPiledInABoxStaysWithinHertzAndDoesNotPassThrough) {
  constexpr double scale = kPileScale, width = kPileWidth, depth = kPileDepth;
  constexpr double height = kPileHeight;
  Simulation sim(CompileOrDie(PapersDistributionInABox()), 1);
  sim.Run(StepsFor(sim, 0.25));
  const SeriesHertz worst =
      SeriesHertzAt({HertzK(scale * kGlassPair, contact::EffectiveRadius(0.01, 0.001)),
                     HertzK(scale * kGlassWall, 0.001)},
                    GlassMass(0.02) * kG * height);
  const double bound = std::max(worst.overlap[0], worst.overlap[1]) / 0.002;
  RecordProperty("max_overlap_ratio", testing::Num(sim.state.max_overlap_ratio));
  RecordProperty("worst_impact_bound_ratio", testing::Num(bound));
  EXPECT_LE(sim.state.max_overlap_ratio, bound);
  // at rest, the deepest static contact (2 mm under 20 mm on the floor) is
  // 0.06 % x 100^(2/3) = 1.3 % deep at E/100: 2 % is a pass-through
  EXPECT_EQ(OutsideBox(sim.state, width, depth, 0.02), 0);
  EXPECT_EQ(DeepOverlaps(sim.state, 0.02), 0);
}

// Open finding (docs/validation.md): the same pile does not come to rest.
// The mean kinetic energy falls to 2.1e-8 J per sphere by 1.5 s and stays
// (2.0e-8 at 2 s, 3x numerics.rest_kinetic_energy, fastest 3.9 mm/s): spheres
// rolling on the floor, which the paper's rolling law barely resists
// (mu_rol = alpha w^2; a 20 mm sphere at 3.9 mm/s halves its spin in ~900 s).
TEST(SizeRatio, DISABLED_PapersDistributionPiledInABoxComesToRest) {
  Simulation sim(CompileOrDie(PapersDistributionInABox()), 1);
  sim.Run(StepsFor(sim, 2.0));
  RecordProperty("mean_kinetic_energy_J", testing::Num(MeanKineticEnergy(sim.state)));
  EXPECT_LT(MeanKineticEnergy(sim.state), sim.model.numerics.rest_kinetic_energy);
}

// The opt-in remedy (rolling.spin_floor, docs/model.md): with the paper's
// coefficient held at alpha (10 rad/s)^2 below 10 rad/s, and twisting
// resisted by it too, the same pile comes to rest within the same 2 s
// (mean kinetic energy 9.3e-11 J at 2 s, 1.5e-21 J at 3 s; without the
// twisting term a sphere spinning about the vertical kept 8.6e-9 J)
TEST(SizeRatio, WithASpinFloorThePapersDistributionPiledInABoxComesToRest) {
  v1::Scene scene = PapersDistributionInABox();
  scene.mutable_rolling()->set_spin_floor(10.0);
  Simulation sim(CompileOrDie(scene), 1);
  sim.Run(StepsFor(sim, 2.0));
  RecordProperty("mean_kinetic_energy_J", testing::Num(MeanKineticEnergy(sim.state)));
  EXPECT_LT(MeanKineticEnergy(sim.state), sim.model.numerics.rest_kinetic_energy);
}

// --- real stiffness with the automatic time step -----------------------------

// 2 mm spheres (the smallest of the paper, E = 4.9 GPa) at 10 m/s, pair and
// wall, with the step CompileModel chooses: the peak overlap lies between the
// damped and the undamped Hertz peak (the damped one from the same
// dimensionless impact that calibrates c0, engine/restitution.h), less the
// dashpot's lag: its force is off by at most dt / (2 tau_d) (time_step.h);
// the rebound at the input e (pair 0.0799, wall 0.182); no NaN
TEST(RealStiffness, TenMetresPerSecondImpactsStayBoundedWithTheAutomaticStep) {
  EXPECT_NEAR(contact::PeakOverlapRatioForPrefactor(0.0), 1.0, 1e-3);
  for (bool wall : {false, true}) {
    v1::Scene scene = GlassBeads(1.0);
    scene.mutable_gravity()->set_z(0.0);
    scene.mutable_pairs(0)->set_sliding_friction(0.0);
    scene.mutable_wall_pairs(0)->set_sliding_friction(0.0);
    constexpr double d = 0.002, r = 0.001, v = 10.0;
    AddHeadOnImpact(&scene, wall, d, v);
    Simulation sim(CompileOrDie(scene));
    const double e = wall ? 0.182 : 0.0799;
    const double e_star = wall ? kGlassWall : kGlassPair;
    const double m_star = wall ? GlassMass(d) : 0.5 * GlassMass(d), r_star = wall ? r : 0.5 * r;
    const double c0 = contact::PrefactorForRestitution(e);
    const double undamped = contact::HertzPeakOverlap(m_star, e_star, r_star, v);
    const double damped = contact::PeakOverlapRatioForPrefactor(c0) * undamped;
    const double omega =
        std::sqrt(contact::HertzNormalStiffness(e_star, r_star, undamped) / m_star);
    const double lag = 0.5 * sim.model.numerics.time_step * c0 * omega;  // dt / (2 tau_d)
    sim.Run(StepsFor(sim, 5 * contact::HertzContactDuration(m_star, e_star, r_star, v)));
    SCOPED_TRACE(wall ? "wall" : "pair");
    const std::string name = wall ? "wall" : "pair";
    const double peak = sim.state.max_overlap_ratio * 2 * r;
    const double rebound = wall ? sim.state.v[0].z() : sim.state.v[1].z() - sim.state.v[0].z();
    RecordProperty(name + "_peak_over_damped_hertz", testing::Num(peak / damped));
    RecordProperty(name + "_damped_over_undamped", testing::Num(damped / undamped));
    RecordProperty(name + "_restitution", testing::Num(rebound / v));
    EXPECT_LE(peak, 1.01 * undamped);
    EXPECT_GE(peak, (1 - lag) * damped);
    EXPECT_NEAR(rebound / v, e, kRestitutionTolerance * e);
    for (size_t i = 0; i < sim.state.size(); ++i) {
      EXPECT_TRUE(sim.state.x[i].allFinite() && sim.state.v[i].allFinite());
    }
  }
}

// a 20 mm sphere at 5 m/s squeezes a 2 mm sphere against the floor: two
// Hertz contacts in series carry the same force F (the small sphere's
// inertia, 1/1000 of the ball's, neglected): (1/2) M v^2 = (2/5) F^(5/3)
// (K1^(-2/3) + K2^(-2/3)), each overlap (F/K)^(2/3), and the chain is one
// Hertz contact of K_s = (K1^(-2/3) + K2^(-2/3))^(-3/2), so it lasts the Hertz
// duration of M on K_s. Elastic (e = 1); followed until the ball separates.
TEST(RealStiffness, SandwichedSmallSphereStaysWithinTheSeriesHertzBound) {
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
  const double mass = GlassMass(big);
  const SeriesHertz theory =
      SeriesHertzAt({HertzK(kGlassPair, contact::EffectiveRadius(0.5 * d, 0.5 * big)),
                     HertzK(kGlassWall, 0.5 * d)},
                    0.5 * mass * v * v);
  // K_s = (4/3) E* sqrt(R*): any E*, R* with that product
  const double duration = contact::HertzContactDuration(mass, 0.75 * theory.stiffness, 1.0, v);
  double peak_pair = 0, peak_wall = 0;
  int64_t in_contact = 0;
  bool touched = false;
  const int64_t limit = StepsFor(sim, 5 * duration);
  for (int64_t i = 0; i < limit; ++i) {
    sim.Run(1);
    const double pair = 0.5 * (d + big) - (sim.state.x[1] - sim.state.x[0]).norm();
    peak_wall = std::max(peak_wall, 0.5 * d - sim.state.x[0].z());
    peak_pair = std::max(peak_pair, pair);
    if (pair > 0) {
      touched = true;
      ++in_contact;
    } else if (touched) {
      break;
    }
  }
  ASSERT_TRUE(touched);
  const double measured_duration = static_cast<double>(in_contact) * sim.model.numerics.time_step;
  RecordProperty("pair_overlap_over_theory", testing::Num(peak_pair / theory.overlap[0]));
  RecordProperty("wall_overlap_over_theory", testing::Num(peak_wall / theory.overlap[1]));
  RecordProperty("duration_over_theory", testing::Num(measured_duration / duration));
  EXPECT_NEAR(peak_pair, theory.overlap[0], 0.05 * theory.overlap[0]);
  EXPECT_NEAR(peak_wall, theory.overlap[1], 0.05 * theory.overlap[1]);
  EXPECT_NEAR(measured_duration, duration, 0.05 * duration);
  EXPECT_GT(sim.state.v[1].z(), 0.0);  // rebounded
  EXPECT_LE(sim.state.v[1].norm(), v * 1.001);
}

// --- very low restitution -----------------------------------------------------

// e = 0.01 and the paper's 0.0799, pair and wall, automatic step: the contact
// force never pulls, the spheres separate (no sticking) at the input e within
// the automatic step's kRestitutionTolerance (3 %; before the step resolved
// the dashpot: 0.0068 for 0.01, 0.069 for 0.0799), and a sphere resting on
// the floor under gravity holds Hertz's static overlap
class LowRestitution : public ::testing::TestWithParam<double> {};

TEST_P(LowRestitution, NeverPullsNeverSticksAndRestsStably) {
  const double e = GetParam();
  constexpr double d = 0.002, r = 0.001, v = 1.0;
  for (bool wall : {false, true}) {
    SCOPED_TRACE(wall ? "wall" : "pair");
    v1::Scene scene = GlassBeads(1.0, e);
    scene.mutable_gravity()->set_z(0.0);
    scene.mutable_wall_pairs(0)->set_restitution(e);
    AddHeadOnImpact(&scene, wall, d, v);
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
    EXPECT_NEAR(-approach / v, e, kRestitutionTolerance * e);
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

// 40 spheres of the paper's distribution poured into a box at E/1000 (the
// demo scenes' stiffness), settled for 1 s, then held for 10 s:
// - energy: the mechanical energy never rises by more than 1e-3 of the
//   engine's rest energy of one particle (numerics.rest_kinetic_energy, the
//   end condition's "at rest"), and is not higher at the end than at the start;
// - creep: every sphere at rest when the hold starts (slower than 1e-5 m/s,
//   50 times the mean speed of a 1e-3 d_min creep in 10 s) moves less than
//   1e-3 d_min. The paper's rolling law resists slow rolling hardly at all
//   (mu_rol = alpha w^2: a sphere rolling at 0.3 rad/s loses half its spin in
//   ~300 s) and nothing resists spin about a contact normal, so a sphere left
//   rolling on the floor by the pour rolls on: those are counted and
//   reported, and the energy bound covers them;
// - no sphere leaves the box: none deeper in a wall than Hertz's static
//   overlap under the whole pile's weight (at E/1000 a 2 mm sphere under a
//   20 mm one sits 6 % deep, so a fixed 1 % is no criterion).
TEST(RestingPile, HeldForTenSecondsNeverGainsEnergyCreepsOrLeaks) {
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
  // by id: the state may reorder particles
  const size_t n = sim.state.size();
  std::vector<Vec3> settled(n);
  std::vector<bool> resting(n);
  int rolling = 0;
  double fastest = 0, d_min = 1, weight = 0;
  for (size_t i = 0; i < n; ++i) {
    const auto id = static_cast<size_t>(sim.state.id[i]);
    settled[id] = sim.state.x[i];
    const double speed = sim.state.v[i].norm();
    resting[id] = speed < 1e-5;
    rolling += resting[id] ? 0 : 1;
    fastest = std::max(fastest, speed);
    d_min = std::min(d_min, 2 * sim.state.radius[i]);
    weight += sim.state.mass[i] * kG;
  }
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
  const double end = mechanical();
  double creep = 0, deepest_over_bound = 0;
  const double wall_star = kGlassWall * 1e-3;
  for (size_t i = 0; i < n; ++i) {
    const auto id = static_cast<size_t>(sim.state.id[i]);
    if (resting[id]) creep = std::max(creep, (sim.state.x[i] - settled[id]).norm());
    const double r = sim.state.radius[i];
    const Vec3& p = sim.state.x[i];
    const double deepest =
        std::max({r - p.x(), p.x() - (width - r), r - p.y(), p.y() - (depth - r), r - p.z()});
    const double bound = std::pow(weight / HertzK(wall_star, r), 2.0 / 3.0);
    deepest_over_bound = std::max(deepest_over_bound, deepest / bound);
  }
  const double rest_energy = sim.model.numerics.rest_kinetic_energy;
  RecordProperty("worst_rise_J", testing::Num(worst_rise));
  RecordProperty("worst_rise_over_rest_energy", testing::Num(worst_rise / rest_energy));
  RecordProperty("end_minus_start_J", testing::Num(end - start));
  RecordProperty("creep_of_resting_over_d_min", testing::Num(creep / d_min));
  RecordProperty("moving_at_start", testing::Num(rolling));
  RecordProperty("fastest_at_start_m_s", testing::Num(fastest));
  RecordProperty("wall_overlap_over_static_bound", testing::Num(deepest_over_bound));
  EXPECT_LE(worst_rise, 1e-3 * rest_energy);
  EXPECT_LE(end, start);
  EXPECT_LT(creep, 1e-3 * d_min);
  EXPECT_LT(deepest_over_bound, 1.0);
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
  // about 75 particles, fed in 0.16 s, landed by 0.45 s (140 particles for
  // 1 s before the step resolved the dashpot: 9.5x the steps since)
  scene.mutable_chute()->set_height(0.08);
  scene.mutable_numerics()->mutable_end()->set_max_time(0.6);
  RunControl control;
  control.threads = 1;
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
