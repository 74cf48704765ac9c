// Contact traces: the rows are the forces the step applied, match Hertz
// theory for an undamped impact, rebound at the scene's restitution, keep
// friction within Coulomb's limit, and do not depend on the thread count or
// on a resume from a checkpoint.
#include "trace.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <string>

#include "analysis/bed_readers.h"
#include "analysis/trace_summary.h"
#include "contact_laws.h"
#include "runner.h"
#include "scene_io.h"
#include "test_scenes.h"
#include "time_step.h"

namespace segfill {
namespace {

namespace fs = std::filesystem;

constexpr double kDiameter = 0.01;  // m

std::string Shortest(double v) {
  char text[32];
  return std::string(text, std::to_chars(text, text + sizeof text, v).ptr);
}

// A scratch folder per test.
fs::path TestDir() {
  const fs::path dir =
      fs::temp_directory_path() / ("segfill_trace_" + std::to_string(::getpid()) + "_" +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Traces the contacts of particle 0 with any wall.
void TraceTheSphereOnItsWalls(v1::Scene* scene) {
  auto* trace = scene->mutable_output()->add_traces();
  trace->set_particle(0);
  trace->set_any_wall(true);
}

std::string ReadText(const fs::path& path) {
  std::string text, error;
  EXPECT_TRUE(analysis::ReadTextFile(path, &text, &error)) << error;
  return text;
}

std::vector<analysis::TraceRow> ParseRows(const std::string& text) {
  std::vector<analysis::TraceRow> rows;
  std::string error;
  EXPECT_TRUE(analysis::ParseTraceCsv(text, &rows, &error)) << error;
  return rows;
}

// Runs the scene to its end with its traces at path.
void RunTraced(const v1::Scene& scene, const fs::path& path, int threads = 1) {
  RunControl control;
  control.threads = threads;
  control.trace_path = path;
  const RunOutcome outcome = RunScene(scene, control);
  ASSERT_EQ(outcome.status, RunStatus::kCompleted) << outcome.error.message();
}

// The one contact the rows hold.
analysis::ContactSummary OnlyContact(const std::vector<analysis::TraceRow>& rows) {
  const auto contacts = analysis::SummarizeContacts(rows);
  EXPECT_EQ(contacts.size(), 1u);
  return contacts.empty() ? analysis::ContactSummary{} : contacts[0];
}

// With no gravity and one contact, the sphere's force and torque after a
// step are that contact's: the traced numbers are the ones the step added,
// bit for bit (as the contact law forms the force, -F_n n + F_t, and the
// torque, r n x F_t).
TEST(Trace, RowsAreTheForcesTheStepApplied) {
  const testing::FloorImpact impact =
      testing::FloorImpactScene(7e10, 0.5, 0.3, kDiameter, Vec3(1.0, 0.0, -1.0), 100);
  v1::Scene scene = impact.scene;
  TraceTheSphereOnItsWalls(&scene);
  Simulation sim(CompileOrDie(scene));
  ContactTracer tracer(sim.model);
  ASSERT_TRUE(tracer.active());
  int rows = 0, sliding = 0;
  for (int k = 0; k < 400; ++k) {
    tracer.Arm(sim.state.step + 1, &sim.ws);
    sim.Run(1);
    for (const TraceSample& t : tracer.Collect(sim.state, &sim.ws)) {
      ++rows;
      sliding += t.sliding ? 1 : 0;
      EXPECT_EQ(t.particle, 0);
      EXPECT_EQ(t.wall, 0);
      EXPECT_EQ(t.step, sim.state.step);
      const lane::V3 n{t.normal.x(), t.normal.y(), t.normal.z()};
      const lane::V3 f_t{t.tangential.x(), t.tangential.y(), t.tangential.z()};
      const lane::V3 force = (-t.normal_force) * n + f_t;
      const lane::V3 torque = sim.state.radius[0] * lane::Cross(n, f_t);
      EXPECT_EQ(sim.state.force[0], Vec3(force.x, force.y, force.z)) << "step " << t.step;
      EXPECT_EQ(sim.state.torque[0], Vec3(torque.x, torque.y, torque.z)) << "step " << t.step;
      EXPECT_EQ(t.overlap, sim.state.radius[0] - sim.state.x[0].z());
    }
  }
  EXPECT_GT(rows, 50);
  EXPECT_GT(sliding, 0);
  EXPECT_EQ(sim.ws.trace, nullptr);
}

// An undamped, frictionless impact on the floor at 1 m/s, 400 steps per
// contact: the traced peak overlap and peak force are Hertz's within 1e-4,
// the contact duration within one step, every row's normal force is (4/3) E* sqrt(R*) delta^1.5 at
// its overlap (to rounding: the law forms it as 2/3 S_n delta), and the rebound's restitution is 1.
TEST(Trace, AnUndampedImpactMatchesHertzTheory) {
  const double speed = 1.0;  // m/s
  const testing::FloorImpact impact =
      testing::FloorImpactScene(7e10, 1.0, 0.0, kDiameter, Vec3(0.0, 0.0, -speed), 400);
  v1::Scene scene = impact.scene;
  TraceTheSphereOnItsWalls(&scene);
  const fs::path dir = TestDir();
  RunTraced(scene, dir / "traces.csv");
  const auto rows = ParseRows(ReadText(dir / "traces.csv"));
  ASSERT_GT(rows.size(), 300u);
  for (const analysis::TraceRow& r : rows) {
    EXPECT_EQ(r.i, 0);
    EXPECT_EQ(r.wall, "walls[0]");
    const double hertz = contact::HertzForce(impact.e_star, impact.r_star, r.overlap);
    EXPECT_NEAR(r.normal_force, hertz, 1e-12 * hertz) << "step " << r.step;
    EXPECT_EQ(r.tangential_force, 0.0);
  }
  const analysis::ContactSummary c = OnlyContact(rows);
  const double peak = contact::HertzPeakOverlap(impact.m_star, impact.e_star, impact.r_star, speed);
  const double force = contact::HertzForce(impact.e_star, impact.r_star, peak);
  RecordProperty("peak_overlap", Shortest(c.peak_overlap));
  RecordProperty("peak_overlap_hertz", Shortest(peak));
  RecordProperty("duration", Shortest(c.duration));
  RecordProperty("duration_hertz", Shortest(impact.contact_time));
  EXPECT_NEAR(c.peak_overlap, peak, 1e-4 * peak);
  EXPECT_NEAR(c.peak_normal_force, force, 1e-4 * force);
  EXPECT_NEAR(c.duration, impact.contact_time, impact.contact_time / 400);
  EXPECT_NEAR(c.restitution_normal, 1.0, 1e-3);
  const std::string text = ReadText(dir / "traces.csv");
  EXPECT_EQ(text.substr(0, text.find('\n')), analysis::kTraceCsvHeader);
}

// Damped impacts at the automatic time step: the summary's restitution,
// from the first and last rows of the contact, is the scene's within the
// engine's tolerance (numerics.restitution_tolerance, 3 %, docs/model.md).
class DampedTrace : public ::testing::TestWithParam<double> {};

TEST_P(DampedTrace, SummarisedRestitutionIsTheScenes) {
  const double e = GetParam();
  const testing::FloorImpact impact =
      testing::FloorImpactScene(4.9e9, e, 0.0, kDiameter, Vec3(0.0, 0.0, -2.0), 0);
  v1::Scene scene = impact.scene;
  TraceTheSphereOnItsWalls(&scene);
  const fs::path dir = TestDir();
  RunTraced(scene, dir / "traces.csv");
  const analysis::ContactSummary c = OnlyContact(ParseRows(ReadText(dir / "traces.csv")));
  RecordProperty("restitution_normal", Shortest(c.restitution_normal));
  RecordProperty("rows", static_cast<int>(c.rows));
  EXPECT_NEAR(c.restitution_normal, e, kRestitutionTolerance * e) << c.rows << " rows";
}

INSTANTIATE_TEST_SUITE_P(Restitution, DampedTrace, ::testing::Values(0.0799, 0.3, 0.5, 0.9));

// An oblique impact at 60 degrees from the normal with mu = 0.3: the
// tangential force never exceeds mu F_n, and the sliding rows sit on it.
TEST(Trace, FrictionNeverExceedsCoulombsLimit) {
  constexpr double kFriction = 0.3;
  const double theta = 60.0 * std::numbers::pi / 180.0;
  const testing::FloorImpact impact =
      testing::FloorImpactScene(7e10, 0.5, kFriction, kDiameter,
                                Vec3(2.0 * std::sin(theta), 0.0, -2.0 * std::cos(theta)), 200);
  v1::Scene scene = impact.scene;
  scene.mutable_rolling()->set_model(v1::ROLLING_NONE);
  TraceTheSphereOnItsWalls(&scene);
  const fs::path dir = TestDir();
  RunTraced(scene, dir / "traces.csv");
  const auto rows = ParseRows(ReadText(dir / "traces.csv"));
  ASSERT_GT(rows.size(), 100u);
  double largest = 0.0;
  for (const analysis::TraceRow& r : rows) {
    EXPECT_LE(r.tangential_force, kFriction * r.normal_force * (1 + 1e-12)) << "step " << r.step;
    largest = std::max(largest, r.tangential_force / r.normal_force);
  }
  EXPECT_NEAR(largest, kFriction, 1e-12);
  const analysis::ContactSummary c = OnlyContact(rows);
  EXPECT_NEAR(c.max_friction_ratio, kFriction, 1e-12);
  EXPECT_NEAR(c.restitution_normal, 0.5, 0.02 * 0.5);
  EXPECT_LT(c.restitution_tangential, 1.0);
}

// A small filling with traced contacts of chute particles, pairs and walls:
// the same file on one thread and on two; and stopped at a checkpoint, then
// resumed, the file an uninterrupted run writes (no row twice, none lost).
v1::Scene TracedFilling() {
  v1::Scene scene = testing::TinyFilling();
  scene.mutable_numerics()->mutable_end()->set_max_time(0.25);
  auto* output = scene.mutable_output();
  output->set_trace_interval(3);
  auto* first = output->add_traces();
  first->set_particle(0);
  first->set_first_contacts(4);
  auto* walls = output->add_traces();
  walls->set_particle(5);
  walls->set_any_wall(true);
  auto* pair = output->add_traces();
  pair->set_particle(1);
  pair->set_first_contacts(2);
  return scene;
}

TEST(Trace, RowsDoNotDependOnTheThreadCountOrAResume) {
  const fs::path dir = TestDir();
  RunTraced(TracedFilling(), dir / "one.csv", 1);
  RunTraced(TracedFilling(), dir / "two.csv", 2);
  const std::string expected = ReadText(dir / "one.csv");
  const auto rows = ParseRows(expected);
  ASSERT_GT(rows.size(), 100u);
  EXPECT_EQ(ReadText(dir / "two.csv"), expected);
  std::set<std::string> walls;
  int64_t pairs = 0;
  for (const analysis::TraceRow& r : rows) {
    EXPECT_EQ(r.step % 3, 0);
    if (r.wall.empty()) ++pairs;
    if (!r.wall.empty()) walls.insert(r.wall);
  }
  EXPECT_GT(pairs, 0);
  EXPECT_FALSE(walls.empty());

  std::atomic<bool> request{false};
  RunControl first = testing::StopAtCheckpoint(dir / "run.ckpt", 0.15, &request, 2);
  first.trace_path = dir / "resumed.csv";
  ASSERT_EQ(RunScene(TracedFilling(), first).status, RunStatus::kCancelled);
  const std::string before = ReadText(first.trace_path);
  EXPECT_LT(before.size(), expected.size());
  EXPECT_EQ(expected.substr(0, before.size()), before);
  // rows past the checkpoint, as a run killed after it leaves them
  std::ofstream(first.trace_path, std::ios::app) << expected.substr(before.size(), 2000);
  const RunOutcome resumed = RunScene(TracedFilling(), testing::ResumeAfter(first));
  ASSERT_EQ(resumed.status, RunStatus::kCompleted) << resumed.error.message();
  ASSERT_TRUE(resumed.resumed);
  EXPECT_EQ(ReadText(first.trace_path), expected);
  fs::remove_all(dir);
}

// Chung & Ooi's (2011) Tests 1-3 as shipped (scenes/validation/, at 0.01
// of the Rayleigh time as their benchmark): the summary of each trace is
// Hertz's peak overlap, peak force and duration within 0.1 % (Test 2's
// plane 1000x stiffer than the sphere: E* is that pair's), and Test 3 (e =
// 0.5) rebounds at its restitution within 0.5 % (docs/validation.md).
TEST(Trace, ChungAndOoisImpactTestsMatchHertzTheory) {
  const fs::path dir = TestDir();
  for (const char* name :
       {"chung-ooi-test1-glass", "chung-ooi-test2-aluminium", "chung-ooi-test3-alumina"}) {
    SCOPED_TRACE(name);
    v1::Scene scene;
    std::string error;
    ASSERT_TRUE(LoadSceneFile(
        std::string(SEGFILL_SOURCE_DIR) + "/scenes/validation/" + name + ".json", &scene, &error))
        << error;
    const fs::path path = dir / (std::string(name) + ".csv");
    RunTraced(scene, path);
    const analysis::ContactSummary c = OnlyContact(ParseRows(ReadText(path)));
    // the sphere (and its partner: the same, or the wall's material)
    const v1::Material& sphere = scene.materials(0);
    const v1::Material& other = scene.materials(scene.materials_size() - 1);
    const bool pair = scene.particles_size() == 2;
    const double r = 0.5 * scene.particles(0).diameter();
    const double mass = sphere.density() * 4.0 / 3.0 * std::numbers::pi * r * r * r;
    const auto velocity = [&](int k) {
      const v1::Vec3& v = scene.particles(k).velocity();
      return Vec3(v.x(), v.y(), v.z());
    };
    const double speed = (pair ? velocity(0) - velocity(1) : velocity(0)).norm();
    const double m_star = pair ? 0.5 * mass : mass, r_star = pair ? 0.5 * r : r;
    const double e_star =
        contact::EffectiveYoungsModulus(sphere.youngs_modulus(), sphere.poisson_ratio(),
                                        other.youngs_modulus(), other.poisson_ratio());
    const double restitution = scene.pairs(0).restitution();
    RecordProperty(std::string(name) + "_peak_overlap", Shortest(c.peak_overlap));
    RecordProperty(std::string(name) + "_peak_normal_force", Shortest(c.peak_normal_force));
    RecordProperty(std::string(name) + "_duration", Shortest(c.duration));
    RecordProperty(std::string(name) + "_restitution_normal", Shortest(c.restitution_normal));
    EXPECT_NEAR(c.restitution_normal, restitution, 0.005 * restitution);
    if (restitution < 1.0) continue;
    const double peak = contact::HertzPeakOverlap(m_star, e_star, r_star, speed);
    const double force = contact::HertzForce(e_star, r_star, peak);
    const double duration = contact::HertzContactDuration(m_star, e_star, r_star, speed);
    EXPECT_NEAR(c.peak_overlap, peak, 1e-3 * peak);
    EXPECT_NEAR(c.peak_normal_force, force, 1e-3 * force);
    EXPECT_NEAR(c.duration, duration, 1e-3 * duration);
  }
  fs::remove_all(dir);
}

// Without output.traces nothing is armed and no file is written.
TEST(Trace, ASceneWithoutTracesWritesNone) {
  const testing::FloorImpact impact =
      testing::FloorImpactScene(7e10, 0.5, 0.0, kDiameter, Vec3(0.0, 0.0, -1.0), 50);
  const fs::path dir = TestDir();
  RunTraced(impact.scene, dir / "traces.csv");
  EXPECT_FALSE(fs::exists(dir / "traces.csv"));
  Model model = CompileOrDie(impact.scene);
  EXPECT_FALSE(ContactTracer(model).active());
}

}  // namespace
}  // namespace segfill
