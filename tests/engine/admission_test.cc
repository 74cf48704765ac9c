#include "admission.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>

#include "chute_packing.h"
#include "model.h"
#include "scene_io.h"
#include "test_scenes.h"

namespace segfill {
namespace {

v1::Scene ShippedScene(const std::string& name) {
  v1::Scene scene;
  std::string error;
  EXPECT_TRUE(
      LoadSceneFile(std::string(SEGFILL_SOURCE_DIR) + "/scenes/" + name + ".json", &scene, &error))
      << error;
  return scene;
}

// about 1,900 particles fed from a 2 m chute at 0.5 m/s
v1::Scene Demo() { return ShippedScene("demo-glass-beads"); }

struct Admission {
  bool admitted = false;
  ResourceNeeds needs;
  std::vector<SceneIssue> issues;
};

Admission Admit(const v1::Scene& scene, const AdmissionLimits& limits = {}) {
  Admission a;
  a.admitted = AdmitScene(scene, ".", limits, &a.needs, &a.issues);
  for (const auto& issue : a.issues) {
    EXPECT_FALSE(issue.field.empty()) << issue.ToString();
    EXPECT_FALSE(issue.reason.empty()) << issue.ToString();
  }
  return a;
}

// Admits the scene under the default limits; fails the test otherwise.
ResourceNeeds NeedsOf(const v1::Scene& scene) {
  const Admission a = Admit(scene);
  EXPECT_TRUE(a.admitted) << FormatIssues(a.issues);
  return a.needs;
}

bool HasField(const Admission& a, const std::string& field) {
  for (const auto& issue : a.issues) {
    if (issue.field == field) return true;
  }
  return false;
}

// The refusal names field (and is not an admission).
#define EXPECT_REFUSED_AT(admission, field_path)                                  \
  do {                                                                            \
    const Admission& a_ = (admission);                                            \
    EXPECT_FALSE(a_.admitted);                                                    \
    EXPECT_TRUE(HasField(a_, field_path)) << "want " << (field_path) << ", got\n" \
                                          << FormatIssues(a_.issues);             \
  } while (0)

#define EXPECT_ADMITTED(admission)                       \
  do {                                                   \
    const Admission& a_ = (admission);                   \
    EXPECT_TRUE(a_.admitted) << FormatIssues(a_.issues); \
  } while (0)

TEST(Admission, EstimateOfAChuteMatchesTheFullCompile) {
  const v1::Scene scene = Demo();
  const ResourceNeeds needs = NeedsOf(scene);
  const Model full = testing::CompileOrDie(scene);  // packs the chute
  const RunEstimate packed = EstimateModelRun(scene, full);
  // the diameters are drawn the same way: same count, same d_min, same step
  EXPECT_EQ(needs.estimate.particles, full.TotalParticles());
  EXPECT_GT(needs.estimate.particles, 1500);
  EXPECT_EQ(needs.estimate.time_step, full.numerics.time_step);
  // the last release: chute height / feed velocity = 2 m / 0.5 m/s
  EXPECT_NEAR(needs.estimate.feed_time, 4.0, 0.03 * 4.0);
  EXPECT_NEAR(needs.estimate.feed_time, packed.feed_time, 0.03 * packed.feed_time);
  EXPECT_NEAR(needs.estimate.simulated_time, packed.simulated_time, 0.03 * packed.simulated_time);
  EXPECT_FALSE(needs.estimate.ends_at_max_time);
}

TEST(Admission, ParticleStepsOfAChuteMatchTheFullCompile) {
  // a packed column releases small and large spheres alike from the start
  const v1::Scene scene = Demo();
  const ResourceNeeds needs = NeedsOf(scene);
  const RunEstimate packed = EstimateModelRun(scene, testing::CompileOrDie(scene));
  EXPECT_NEAR(needs.estimate.particle_steps, packed.particle_steps, 0.05 * packed.particle_steps);
}

TEST(Admission, StepsAreTheSimulatedTimeOverTheStepRoundedUp) {
  for (const char* name : {"demo-glass-beads", "paper-glass-beads-draft"}) {
    const ResourceNeeds needs = NeedsOf(ShippedScene(name));
    const RunEstimate& e = needs.estimate;
    ASSERT_GT(e.time_step, 0.0) << name;
    EXPECT_EQ(e.steps, static_cast<int64_t>(std::ceil(e.simulated_time / e.time_step))) << name;
  }
}

TEST(Admission, ParticleLimitRefusesTheChuteAndPassesAtItsCount) {
  const v1::Scene scene = Demo();
  const int64_t n = NeedsOf(scene).estimate.particles;
  AdmissionLimits limits;
  limits.max_particles = n;
  EXPECT_ADMITTED(Admit(scene, limits));
  limits.max_particles = n - 1;
  EXPECT_REFUSED_AT(Admit(scene, limits), "chute");
}

TEST(Admission, ParticleLimitNamesTheParticleCount) {
  v1::Scene scene = Demo();
  scene.mutable_chute()->set_particle_count(1000);
  AdmissionLimits limits;
  limits.max_particles = 1000;
  const Admission at_limit = Admit(scene, limits);
  EXPECT_ADMITTED(at_limit);
  EXPECT_EQ(at_limit.needs.estimate.particles, 1000);
  limits.max_particles = 999;
  EXPECT_REFUSED_AT(Admit(scene, limits), "chute.particle_count");
}

TEST(Admission, ParticleLimitNamesExplicitParticles) {
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  for (int k = 0; k < 5; ++k) testing::AddParticle(&scene, 0.01 * k, 0, 0.1, 0.005);
  AdmissionLimits limits;
  limits.max_particles = 5;
  EXPECT_ADMITTED(Admit(scene, limits));
  limits.max_particles = 4;
  EXPECT_REFUSED_AT(Admit(scene, limits), "particles");
}

TEST(Admission, AHugeChuteIsRefusedBeforeItsDiametersAreDrawn) {
  // 0.38 x 1000 x 0.1 x 1000 m^3 of 8 mm spheres: about 1e11, far too many to draw
  v1::Scene scene = Demo();
  scene.mutable_container()->set_width(1000);
  scene.mutable_container()->set_height(1000);
  scene.mutable_container()->set_depth(0.1);
  scene.mutable_chute()->set_width(1000);
  scene.mutable_chute()->set_depth(0.1);
  scene.mutable_chute()->set_height(1000);
  const auto start = std::chrono::steady_clock::now();
  const Admission a = Admit(scene);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_REFUSED_AT(a, "chute");
  EXPECT_LT(seconds, 1.0);
}

TEST(Admission, ExplicitMaxTimeAboveTheLimit) {
  v1::Scene scene = Demo();
  scene.mutable_numerics()->mutable_end()->set_max_time(3601.0);
  EXPECT_REFUSED_AT(Admit(scene), "numerics.end.max_time");
  // a max_time below the feed's end bounds the run: 2 s of the 4 s feed
  scene.mutable_numerics()->mutable_end()->set_max_time(2.0);
  const Admission a = Admit(scene);
  EXPECT_ADMITTED(a);
  EXPECT_TRUE(a.needs.estimate.ends_at_max_time);
  EXPECT_EQ(a.needs.estimate.simulated_time, 2.0);
  AdmissionLimits limits;
  limits.max_simulated_time = 2.0;
  EXPECT_ADMITTED(Admit(scene, limits));
  limits.max_simulated_time = std::nextafter(2.0, 0.0);
  EXPECT_REFUSED_AT(Admit(scene, limits), "numerics.end.max_time");
}

TEST(Admission, ASlowFeedNamesTheFeedVelocity) {
  v1::Scene scene = Demo();
  scene.mutable_chute()->set_feed_velocity(1e-9);  // 2 m at 1 nm/s: 2e9 s
  EXPECT_REFUSED_AT(Admit(scene), "chute.feed_velocity");

  // the feed and settling at the limit pass; a limit between the feed's end
  // and the settled bed names the feed too
  const ResourceNeeds needs = NeedsOf(Demo());
  AdmissionLimits limits;
  limits.max_simulated_time = needs.estimate.simulated_time;
  EXPECT_ADMITTED(Admit(Demo(), limits));
  limits.max_simulated_time = std::nextafter(needs.estimate.simulated_time, 0.0);
  EXPECT_REFUSED_AT(Admit(Demo(), limits), "chute.feed_velocity");
  limits.max_simulated_time = 0.5 * needs.estimate.feed_time;
  EXPECT_REFUSED_AT(Admit(Demo(), limits), "chute.feed_velocity");
}

TEST(Admission, ExtremePhysicsLeavesNoFiniteStepAndDoesNotCrash) {
  {
    v1::Scene scene = Demo();
    scene.mutable_gravity()->set_z(-1e300);
    EXPECT_REFUSED_AT(Admit(scene), "numerics.time_step");
  }
  {
    v1::Scene scene = Demo();
    scene.mutable_materials(0)->set_youngs_modulus(1e300);
    EXPECT_REFUSED_AT(Admit(scene), "numerics.time_step");
  }
  {
    v1::Scene scene = Demo();
    scene.mutable_materials(0)->set_density(1e-300);
    EXPECT_REFUSED_AT(Admit(scene), "numerics.time_step");
  }
  {
    v1::Scene scene = Demo();
    scene.mutable_numerics()->set_restitution_tolerance(1e-300);  // (binds the explicit law)
    scene.mutable_numerics()->set_explicit_impacts(true);
    EXPECT_REFUSED_AT(Admit(scene), "numerics.time_step");
  }
}

TEST(Admission, StepLimitNamesTheTimeStep) {
  v1::Scene tiny_step = Demo();
  tiny_step.mutable_numerics()->set_time_step(1e-15);  // about 5e15 steps
  const Admission refused = Admit(tiny_step);
  EXPECT_REFUSED_AT(refused, "numerics.time_step");
  bool names_steps = false;
  for (const auto& issue : refused.issues)
    names_steps |= issue.reason.find("steps, above the limit") != std::string::npos;
  EXPECT_TRUE(names_steps) << FormatIssues(refused.issues);

  const int64_t steps = NeedsOf(Demo()).estimate.steps;
  AdmissionLimits limits;
  limits.max_steps = steps;
  EXPECT_ADMITTED(Admit(Demo(), limits));
  limits.max_steps = steps - 1;
  EXPECT_REFUSED_AT(Admit(Demo(), limits), "numerics.time_step");
}

TEST(Admission, ParticleStepLimitNamesTheTimeStep) {
  const double particle_steps = NeedsOf(Demo()).estimate.particle_steps;
  ASSERT_GT(particle_steps, 1e6);
  AdmissionLimits limits;
  limits.max_particle_steps = particle_steps;
  EXPECT_ADMITTED(Admit(Demo(), limits));
  limits.max_particle_steps = particle_steps - 1.0;
  const Admission a = Admit(Demo(), limits);
  EXPECT_REFUSED_AT(a, "numerics.time_step");
  ASSERT_FALSE(a.issues.empty());
  EXPECT_NE(a.issues[0].reason.find("particle-steps"), std::string::npos) << a.issues[0].reason;
}

TEST(Admission, AnalysisBinsCountTowardsMemory) {
  v1::Scene scene = Demo();
  const ResourceNeeds small = NeedsOf(scene);
  scene.mutable_analysis()->set_x_sections(kMaxSections);
  const ResourceNeeds large = NeedsOf(scene);
  // three doubles per bin, 8 z sections x 5 default classes per x section
  EXPECT_EQ(large.memory_bytes - small.memory_bytes, int64_t{3 * 8} * 8 * 5 * (kMaxSections - 9));
  AdmissionLimits limits;
  limits.max_memory_bytes = large.memory_bytes;
  EXPECT_ADMITTED(Admit(scene, limits));
  limits.max_memory_bytes = large.memory_bytes - 1;
  EXPECT_REFUSED_AT(Admit(scene, limits), "analysis.x_sections");
}

TEST(Admission, MemoryOfManyParticlesNamesTheChute) {
  const v1::Scene scene = Demo();
  const ResourceNeeds needs = NeedsOf(scene);
  EXPECT_GT(needs.memory_bytes,
            static_cast<int64_t>(kMemoryPerParticle) * needs.estimate.particles);
  AdmissionLimits limits;
  limits.max_memory_bytes = needs.memory_bytes;
  EXPECT_ADMITTED(Admit(scene, limits));
  limits.max_memory_bytes = needs.memory_bytes - 1;
  EXPECT_REFUSED_AT(Admit(scene, limits), "chute");
}

TEST(Admission, SnapshotsCountAsOutputFiles) {
  v1::Scene scene = Demo();
  // bed.csv, scene.json, summary.json and the daemon's figures
  EXPECT_EQ(NeedsOf(scene).output_files, 13);
  scene.mutable_output()->set_snapshot_interval(0.1);
  scene.mutable_output()->set_write_vtk(true);
  const ResourceNeeds needs = NeedsOf(scene);
  // bed.vtp, geometry.vtp and bed.pvd; a snapshot every 0.1 s and the
  // first, their geometry.vtp and snapshots.pvd
  EXPECT_EQ(needs.output_files,
            16 + static_cast<int64_t>(std::floor(needs.estimate.simulated_time / 0.1)) + 3);
  AdmissionLimits limits;
  limits.max_output_files = needs.output_files;
  EXPECT_ADMITTED(Admit(scene, limits));
  limits.max_output_files = needs.output_files - 1;
  EXPECT_REFUSED_AT(Admit(scene, limits), "output.snapshot_interval");

  scene.mutable_output()->set_snapshot_interval(1e-9);  // about 5e9 snapshots
  EXPECT_REFUSED_AT(Admit(scene), "output.snapshot_interval");
}

// traces.csv is one more file, and a row per traced contact and traced
// step counts towards the quota: every step of the run over the lab's
// quota is refused, naming the interval, and a longer interval admits it.
TEST(Admission, ContactTracesCountTowardsTheOutputQuota) {
  v1::Scene scene = Demo();
  const ResourceNeeds plain = NeedsOf(scene);
  auto* trace = scene.mutable_output()->add_traces();
  trace->set_particle(0);
  trace->set_first_contacts(6);
  const ResourceNeeds traced = NeedsOf(scene);
  EXPECT_EQ(traced.output_files, plain.output_files + 1);
  const double steps = std::ceil(traced.estimate.simulated_time / traced.estimate.time_step);
  // 6 contacts every step, up to 768 B a row
  EXPECT_NEAR(static_cast<double>(traced.output_bytes - plain.output_bytes), 6 * 768 * (steps + 1),
              768.0 * 6);
  AdmissionLimits limits;
  limits.max_output_bytes = plain.output_bytes + (traced.output_bytes - plain.output_bytes) / 2;
  const Admission refused = Admit(scene, limits);
  EXPECT_REFUSED_AT(refused, "output.trace_interval");
  scene.mutable_output()->set_trace_interval(10);
  EXPECT_ADMITTED(Admit(scene, limits));
}

TEST(Admission, OverlappingExplicitParticlesAreRefused) {
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  testing::AddParticle(&scene, 0.0, 0.0, 0.1, 0.01);
  testing::AddParticle(&scene, 0.005, 0.0, 0.1, 0.01);  // half a diameter into the first
  const Admission a = Admit(scene);
  EXPECT_REFUSED_AT(a, "particles[0]");
  ASSERT_FALSE(a.issues.empty());
  EXPECT_NE(a.issues[0].reason.find("overlaps particles[1]"), std::string::npos)
      << a.issues[0].reason;
}

TEST(Admission, AParticleInAWallIsRefused) {
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  auto* c = scene.mutable_container();
  c->set_width(0.1);
  c->set_depth(0.1);
  c->set_height(0.1);
  c->set_wall_material("wall");
  testing::AddParticle(&scene, 0.05, 0.05, 0.0, 0.01);  // its centre on the floor
  const Admission a = Admit(scene);
  EXPECT_REFUSED_AT(a, "particles[0]");
  ASSERT_FALSE(a.issues.empty());
  EXPECT_NE(a.issues[0].reason.find("container.floor"), std::string::npos) << a.issues[0].reason;
}

TEST(Admission, AContainerOfTwoKilometresIsRefusedByItsLength) {
  v1::Scene scene = Demo();
  scene.mutable_container()->set_width(2000);
  const Admission a = Admit(scene);
  EXPECT_REFUSED_AT(a, "container.width");
  ASSERT_FALSE(a.issues.empty());
  EXPECT_NE(FormatIssues(a.issues).find("must be <= 1000 m"), std::string::npos)
      << FormatIssues(a.issues);
}

TEST(Admission, ParticlesOfVastlyDifferentSizesDoNotCrash) {
  // a diameter ratio of 1e298 would make more size levels than the neighbour
  // grid counts: the diameter's bound refuses it before anything is built
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  testing::AddParticle(&scene, 0.0, 0.0, 0.1, 0.01);
  testing::AddParticle(&scene, 0.1, 0.0, 0.1, 1e-300);
  const Admission a = Admit(scene);
  EXPECT_FALSE(a.admitted);
  EXPECT_REFUSED_AT(a, "particles[1].diameter");
}

TEST(Admission, ADiameterOf1e310DoesNotThrow) {
  // 0.05 m / 1e-310 m overflows a double
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  testing::AddParticle(&scene, 0.0, 0.0, 0.1, 0.05);
  testing::AddParticle(&scene, 0.1, 0.0, 0.1, 1e-310);
  Admission a;
  EXPECT_NO_THROW(a = Admit(scene));
  EXPECT_REFUSED_AT(a, "particles[1].diameter");
}

TEST(Admission, ManyMaterialPairsAdmitQuickly) {
  // 8 materials, every particle pair and wall pair listed: 44 pairs
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  testing::AddParticle(&scene, 0.0, 0.0, 0.1, 0.01);
  for (int k = 0; k < 6; ++k) {
    auto* m = scene.add_materials();
    *m = scene.materials(0);
    m->set_name(std::string(1, static_cast<char>('A' + k)));
  }
  scene.clear_pairs();
  scene.clear_wall_pairs();
  for (int a = 0; a < scene.materials_size(); ++a) {
    for (int b = a; b < scene.materials_size(); ++b) {
      auto* p = scene.add_pairs();
      p->set_material_a(scene.materials(a).name());
      p->set_material_b(scene.materials(b).name());
      p->set_restitution(0.1 + 0.05 * (a % 10) + 0.001 * b);
    }
    auto* w = scene.add_wall_pairs();
    w->set_particle_material(scene.materials(a).name());
    w->set_wall_material("wall");
    w->set_restitution(0.3);
  }
  ASSERT_EQ(scene.pairs_size() + scene.wall_pairs_size(), 44);
  // the thread's CPU time, which other load on the machine does not stretch:
  // the bisection's solve (about 50 ms per pair) would take 2.2 s
  auto cpu_seconds = [] {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  };
  const double start = cpu_seconds();
  EXPECT_ADMITTED(Admit(scene));
  const double seconds = cpu_seconds() - start;
  std::printf("44 pairs admitted in %.3f s of CPU\n", seconds);
  EXPECT_LT(seconds, 1.5);
}

TEST(Admission, ATinyRestitutionAdmitsQuickly) {
  v1::Scene scene = Demo();
  scene.mutable_pairs(0)->set_restitution(1e-12);
  scene.mutable_wall_pairs(0)->set_restitution(1e-300);
  const auto start = std::chrono::steady_clock::now();
  const Admission a = Admit(scene);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("restitution 1e-12 and 1e-300: %s in %.3f s\n", a.admitted ? "admitted" : "refused",
              seconds);
  EXPECT_LT(seconds, 0.5);
}

TEST(Admission, IsFasterThanTheFullCompileOfThePaperScene) {
  const v1::Scene scene = ShippedScene("paper-glass-beads");
  using Clock = std::chrono::steady_clock;
  auto seconds = [](Clock::time_point from) {
    return std::chrono::duration<double>(Clock::now() - from).count();
  };
  // the fastest of three admissions against one compile: noise only slows
  double admit_seconds = std::numeric_limits<double>::infinity();
  ResourceNeeds needs;
  for (int k = 0; k < 3; ++k) {
    const auto start = Clock::now();
    std::vector<SceneIssue> issues;
    ASSERT_TRUE(AdmitScene(scene, ".", AdmissionLimits{}, &needs, &issues)) << FormatIssues(issues);
    admit_seconds = std::min(admit_seconds, seconds(start));
  }
  const auto start = Clock::now();
  const Model full = testing::CompileOrDie(scene);
  const double compile_seconds = seconds(start);
  std::printf("paper-glass-beads: admission %.4f s, full compile %.4f s (%.1fx), %lld particles\n",
              admit_seconds, compile_seconds, compile_seconds / admit_seconds,
              static_cast<long long>(needs.estimate.particles));
  EXPECT_EQ(needs.estimate.particles, full.TotalParticles());
  EXPECT_EQ(needs.estimate.time_step, full.numerics.time_step);
  EXPECT_NEAR(needs.estimate.feed_time, 12.0 / 0.5, 0.03 * 24.0);
  EXPECT_GE(compile_seconds / admit_seconds, 5.0);
}

TEST(Admission, PackingAFewSpheresInAHugeBoxNeedsNoHugeGrid) {
  // 10 mm cells in a 1000 m cube would be 1e15 cells (it threw std::bad_alloc)
  const Vec3 lo(0, 0, 0), hi(1000, 1000, 1000);
  const std::vector<double> d(150, 0.01);
  std::mt19937_64 rng(3);
  rusage before{};
  getrusage(RUSAGE_SELF, &before);
  PackingResult packing;
  ASSERT_NO_THROW(packing = PackSpheres(lo, hi, d, rng));
  rusage after{};
  getrusage(RUSAGE_SELF, &after);
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 64 * 1024) << "KiB of new peak memory";
  ASSERT_TRUE(packing.error.empty()) << packing.error;
  ASSERT_EQ(packing.centres.size(), d.size());
  for (size_t i = 0; i < packing.centres.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(packing.centres[i][a] - 0.005, lo[a]) << i;
      EXPECT_LE(packing.centres[i][a] + 0.005, hi[a]) << i;
    }
  }
}

}  // namespace
}  // namespace segfill
