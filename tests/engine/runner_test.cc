#include "runner.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>

#include "checkpoint.h"
#include "model.h"
#include "scene_io.h"
#include "test_scenes.h"
#include "vtk_xml.h"

namespace segfill {
namespace {

using testing::TinyFilling;

void ExpectSameBed(const RunOutcome& a, const RunOutcome& b) {
  ASSERT_EQ(a.bed.size(), b.bed.size());
  for (size_t i = 0; i < a.bed.size(); ++i) {
    ASSERT_EQ(a.bed[i].id, b.bed[i].id);
    ASSERT_EQ(a.bed[i].x, b.bed[i].x) << "particle " << i;
    ASSERT_EQ(a.bed[i].z, b.bed[i].z) << "particle " << i;
    ASSERT_EQ(a.bed[i].vx, b.bed[i].vx) << "particle " << i;
    ASSERT_EQ(a.bed[i].wy, b.bed[i].wy) << "particle " << i;
  }
}

// The engine version, part of every cache key and checkpoint fingerprint,
// names the release and a hash of the engine's and the protocol's sources
// (engine/engine_version.cmake), so that an engine whose results may differ
// never serves another's from the cache.
TEST(Runner, TheEngineVersionNamesTheReleaseAndTheSourcesHash) {
  EXPECT_TRUE(
      std::regex_match(EngineVersion(), std::regex(R"([0-9]+\.[0-9]+\.[0-9]+\+[0-9a-f]{12})")))
      << EngineVersion();
}

TEST(Runner, FillsTheContainerFromTheChute) {
  RunControl control;
  control.threads = 1;
  const RunOutcome out = RunScene(TinyFilling(), control);
  ASSERT_EQ(out.status, RunStatus::kCompleted) << out.error.message();
  ASSERT_GT(out.bed.size(), 20u);
  for (const BedRecord& p : out.bed) {
    EXPECT_GT(p.x, 0.0);
    EXPECT_LT(p.x, 0.12);
    EXPECT_GT(p.z, 0.0);
    EXPECT_LT(p.z, 0.08 + 0.10) << "particle " << p.id << " above the chute column";
  }
  EXPECT_EQ(out.summary.particles(), static_cast<int64_t>(out.bed.size()));
  EXPECT_EQ(out.segregation.classes_size(), 3);
  EXPECT_GT(out.summary.particle_steps_per_second(), 0.0);
  // the summary says how many steps ran in one sweep over memory: most of
  // this filling's (Step.TheDriftInTheForceStageFillsAsItsOwnPass)
  EXPECT_GT(out.summary.drift_in_force_stage_share(), 0.5);
  EXPECT_LE(out.summary.drift_in_force_stage_share(), 1.0);
}

TEST(Runner, BitwiseIdenticalOnOneAndTwoThreads) {
  RunControl one, two;
  one.threads = 1;
  two.threads = 2;
  const RunOutcome a = RunScene(TinyFilling(), one);
  const RunOutcome b = RunScene(TinyFilling(), two);
  ASSERT_EQ(a.status, RunStatus::kCompleted);
  ASSERT_EQ(b.status, RunStatus::kCompleted);
  ExpectSameBed(a, b);
  EXPECT_EQ(a.summary.steps(), b.summary.steps());
  EXPECT_EQ(a.summary.energy().dissipated_damping(), b.summary.energy().dissipated_damping());
}

// output.energy_balance false: the same bed, bit for bit, and a summary
// without an energy balance rather than one that books no dissipation.
TEST(Runner, WithoutTheEnergyBalanceTheBedIsTheSameAndTheSummaryHasNone) {
  RunControl control;
  control.threads = 2;
  const RunOutcome with = RunScene(TinyFilling(), control);
  v1::Scene scene = TinyFilling();
  scene.mutable_output()->set_energy_balance(false);
  const RunOutcome without = RunScene(scene, control);
  ASSERT_EQ(with.status, RunStatus::kCompleted);
  ASSERT_EQ(without.status, RunStatus::kCompleted);
  ExpectSameBed(with, without);
  EXPECT_TRUE(with.normalized_scene.output().energy_balance());  // the default, written out
  ASSERT_TRUE(with.summary.has_energy());
  EXPECT_GT(with.summary.energy().dissipated_damping(), 0.0);
  EXPECT_LT(with.summary.energy().relative_error(), 0.02);
  EXPECT_FALSE(without.summary.has_energy());
}

// Runs TinyFilling on 2 threads until its simulated time passes stop_at (s),
// then requests a checkpoint at checkpoint and stops there.
void RunUntilCheckpoint(const std::filesystem::path& checkpoint, double stop_at) {
  std::atomic<bool> request{false};
  RunControl first;
  first.threads = 2;
  first.checkpoint_path = checkpoint;
  first.checkpoint_request = &request;
  first.stop_after_checkpoint_request = true;
  first.progress_interval_s = 0.0;
  first.on_progress = [&](const Progress& p) {
    if (p.simulated_time > stop_at) request.store(true);
  };
  const RunOutcome stopped = RunScene(TinyFilling(), first);
  ASSERT_EQ(stopped.status, RunStatus::kCancelled);
  ASSERT_TRUE(std::filesystem::exists(checkpoint));
}

TEST(Runner, CheckpointResumeIsBitwiseIdentical) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("segfill_ckpt_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  RunControl plain;
  plain.threads = 2;
  const RunOutcome reference = RunScene(TinyFilling(), plain);
  ASSERT_EQ(reference.status, RunStatus::kCompleted);

  // interrupt early in the feed, then resume
  const std::filesystem::path checkpoint = dir / "run.ckpt";
  RunUntilCheckpoint(checkpoint, 0.05);
  RunControl second;
  second.threads = 1;  // resume on another thread count, too
  second.checkpoint_path = checkpoint;
  const RunOutcome resumed = RunScene(TinyFilling(), second);
  ASSERT_EQ(resumed.status, RunStatus::kCompleted) << resumed.error.message();
  EXPECT_TRUE(resumed.resumed);
  ExpectSameBed(reference, resumed);
  EXPECT_EQ(reference.summary.steps(), resumed.summary.steps());
  // its rate is over every particle-step of the run, as the reference's
  const auto particle_steps = [](const v1::RunSummary& sum) {
    return sum.particle_steps_per_second() * sum.wall_time();
  };
  EXPECT_NEAR(particle_steps(resumed.summary), particle_steps(reference.summary),
              1e-9 * particle_steps(reference.summary));
  EXPECT_FALSE(std::filesystem::exists(checkpoint)) << "finished runs remove their checkpoint";
  std::filesystem::remove_all(dir);
}

// A resumed run's summary is the whole run's: the wall time the checkpoint
// carried plus the resumed segment's, and a rate over all its particle-steps
// (what the daemon compares with the job's estimate).
TEST(Runner, AResumedRunReportsTheWallTimeOfEverySegment) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("segfill_ckpt3_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path checkpoint = dir / "run.ckpt";
  RunUntilCheckpoint(checkpoint, 0.5);  // most of the run before the checkpoint
  State at_checkpoint;
  std::string error;
  ASSERT_TRUE(
      ReadCheckpoint(checkpoint, testing::CompileOrDie(TinyFilling()), &at_checkpoint, &error))
      << error;
  ASSERT_GT(at_checkpoint.wall_time, 0.0);

  RunControl second;
  second.threads = 2;
  second.checkpoint_path = checkpoint;
  const auto start = std::chrono::steady_clock::now();
  const RunOutcome resumed = RunScene(TinyFilling(), second);
  const double second_call =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(resumed.status, RunStatus::kCompleted) << resumed.error.message();
  const double resumed_segment = resumed.summary.wall_time() - at_checkpoint.wall_time;
  EXPECT_GT(resumed_segment, 0.0);
  EXPECT_LT(resumed_segment, second_call);
  std::filesystem::remove_all(dir);
}

// A checkpoint of TinyFilling taken at once (the run stops after it), in a
// fresh temporary directory named after tag: the file's path.
std::filesystem::path CheckpointOfTinyFillingAtItsStart(const std::string& tag) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("segfill_" + tag + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::atomic<bool> request{true};
  RunControl first;
  first.checkpoint_path = dir / "run.ckpt";
  first.checkpoint_request = &request;
  first.stop_after_checkpoint_request = true;
  EXPECT_EQ(RunScene(TinyFilling(), first).status, RunStatus::kCancelled);
  return first.checkpoint_path;
}

TEST(Runner, CheckpointOfAnotherSceneIsRefused) {
  const std::filesystem::path checkpoint = CheckpointOfTinyFillingAtItsStart("ckpt2_");
  v1::Scene other = TinyFilling();
  other.mutable_numerics()->set_seed(99);
  RunControl second;
  second.checkpoint_path = checkpoint;
  const RunOutcome out = RunScene(other, second);
  EXPECT_EQ(out.status, RunStatus::kFailed);
  EXPECT_NE(out.error.message().find("another scene"), std::string::npos);
  std::filesystem::remove_all(checkpoint.parent_path());
}

// A job checkpointed by one engine and taken up after an upgrade: another
// engine's state would mix two engines in one result, so the checkpoint is
// set aside, the run starts again from t = 0 and says so, and its bed is the
// bed of a run that was never interrupted.
TEST(Runner, ACheckpointOfAnotherEngineIsSetAsideAndTheRunStartsAgain) {
  const std::filesystem::path checkpoint = CheckpointOfTinyFillingAtItsStart("ckpt3_");
  testing::PretendWrittenByAnotherEngine(checkpoint);

  RunControl second;
  second.checkpoint_path = checkpoint;
  const RunOutcome again = RunScene(TinyFilling(), second);
  ASSERT_EQ(again.status, RunStatus::kCompleted) << again.error.message();
  EXPECT_FALSE(again.resumed);
  EXPECT_NE(again.discarded_checkpoint.find("checkpoint of engine"), std::string::npos)
      << again.discarded_checkpoint;
  const RunOutcome uninterrupted = RunScene(TinyFilling(), RunControl());
  ASSERT_EQ(uninterrupted.status, RunStatus::kCompleted);
  ExpectSameBed(again, uninterrupted);
  std::filesystem::remove_all(checkpoint.parent_path());
}

TEST(Runner, HeapAtTheChuteExitBlocksTheFeedInsteadOfOverlapping) {
  // a low chute exit over a narrow box: the heap reaches the outlet
  v1::Scene scene = TinyFilling();
  scene.mutable_container()->set_width(0.05);
  scene.mutable_chute()->set_exit_height(0.03);
  scene.mutable_numerics()->mutable_end()->set_max_time(1.5);
  RunControl control;
  control.threads = 2;
  const RunOutcome out = RunScene(scene, control);
  ASSERT_EQ(out.status, RunStatus::kCompleted) << out.error.message();
  EXPECT_GT(out.summary.feed_blocked_time(), 0.0);
  EXPECT_LT(out.summary.max_overlap_ratio(), 0.25);
}

// The tiny filling's feed takes 0.10 m / 0.5 m/s = 0.2 s; a run bounded at
// 0.1 s leaves part of the column in the chute and says how much.
TEST(Runner, EndingOnMaxTimeWithParticlesInTheChuteWarnsWithTheCount) {
  v1::Scene scene = TinyFilling();
  scene.mutable_numerics()->mutable_end()->set_max_time(0.1);
  const RunOutcome out = RunScene(scene, testing::OneThread());
  ASSERT_EQ(out.status, RunStatus::kCompleted) << out.error.message();
  EXPECT_EQ(out.summary.end_reason(), "max_time");
  const int64_t left = out.summary.particles_unreleased();
  ASSERT_GT(left, 0);
  const std::string expected =
      "the run ended on numerics.end.max_time (0.1 s) with " + std::to_string(left) + " of " +
      std::to_string(left + out.summary.particles()) + " particles still in the chute";
  ASSERT_EQ(out.summary.warnings_size(), 1);
  EXPECT_EQ(out.summary.warnings(0).rfind(expected, 0), 0u) << out.summary.warnings(0);
}

// A single sphere thrown along a floor, bounded before it can stop, is not at
// rest: its kinetic energy is named against the rest threshold.
TEST(Runner, EndingOnMaxTimeBeforeRestWarnsWithTheKineticEnergy) {
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  testing::AddParticle(&scene, 0.0, 0.0, 0.0, 0.01)->mutable_velocity()->set_x(1.0);
  scene.mutable_numerics()->mutable_end()->set_max_time(0.01);
  const RunOutcome out = RunScene(scene, testing::OneThread());
  ASSERT_EQ(out.status, RunStatus::kCompleted) << out.error.message();
  EXPECT_EQ(out.summary.end_reason(), "max_time");
  ASSERT_EQ(out.summary.warnings_size(), 1);
  EXPECT_NE(out.summary.warnings(0).find("before the bed came to rest: mean kinetic energy"),
            std::string::npos)
      << out.summary.warnings(0);
}

TEST(Runner, ARunThatComesToRestHasNoEndWarning) {
  v1::Scene scene = TinyFilling();
  scene.mutable_numerics()->mutable_end()->clear_max_time();
  const RunOutcome out = RunScene(scene, testing::OneThread());
  ASSERT_EQ(out.status, RunStatus::kCompleted) << out.error.message();
  ASSERT_EQ(out.summary.end_reason(), "at_rest");
  EXPECT_EQ(out.summary.warnings_size(), 0);
}

// Unset, the bound is 2 x the feed time + 10 s: a heap that blocks the
// outlet may hold the feed back as long again (docs/model.md, End condition).
TEST(Runner, TheDefaultBoundAllowsTheFeedToWaitAsLongAgain) {
  v1::Scene scene = TinyFilling();
  scene.mutable_numerics()->mutable_end()->clear_max_time();
  EXPECT_DOUBLE_EQ(NormalizeScene(scene).numerics().end().max_time(), 2.0 * 0.10 / 0.5 + 10.0);
}

// The same heap at rest against the outlet keeps it blocked for good: the
// run ends at rest with the rest of the column in the chute, long before the
// default bound, and says so.
TEST(Runner, AHeapAtRestAgainstTheOutletEndsTheRunWithTheRestInTheChute) {
  v1::Scene scene = TinyFilling();
  scene.mutable_container()->set_width(0.05);
  scene.mutable_chute()->set_exit_height(0.03);
  scene.mutable_numerics()->mutable_end()->clear_max_time();
  const RunOutcome out = RunScene(scene, testing::OneThread());
  ASSERT_EQ(out.status, RunStatus::kCompleted) << out.error.message();
  EXPECT_EQ(out.summary.end_reason(), "at_rest");
  EXPECT_LT(out.summary.simulated_time(), 2.0 * 0.10 / 0.5 + 10.0);
  const int64_t left = out.summary.particles_unreleased();
  ASSERT_GT(left, 0);
  // the compiled scene's warning that its heap reaches the outlet, then the run's
  ASSERT_EQ(out.summary.warnings_size(), 2);
  EXPECT_EQ(out.summary.warnings(0), CompileOrDie(scene).feeder.outlet_warning);
  EXPECT_NE(out.summary.warnings(0).find("chute's outlet"), std::string::npos);
  EXPECT_EQ(out.summary.warnings(1),
            "the heap came to rest against the chute's outlet: " + std::to_string(left) + " of " +
                std::to_string(left + out.summary.particles()) +
                " particles stay in the chute (the container is full below the outlet)");
}

TEST(Runner, CancelStopsTheRun) {
  std::atomic<bool> cancel{true};
  RunControl control;
  control.cancel = &cancel;
  const RunOutcome out = RunScene(TinyFilling(), control);
  EXPECT_EQ(out.status, RunStatus::kCancelled);
}

TEST(Runner, InvalidSceneIsAFailureWithEveryProblem) {
  v1::Scene scene = TinyFilling();
  scene.mutable_materials(0)->set_density(-1);
  scene.mutable_chute()->set_feed_velocity(0);
  const RunOutcome out = RunScene(scene, RunControl());
  EXPECT_EQ(out.status, RunStatus::kFailed);
  EXPECT_EQ(out.error.code(), "invalid_scene");
  EXPECT_NE(out.error.message().find("materials[0].density: must be > 0"), std::string::npos);
  EXPECT_NE(out.error.message().find("chute.feed_velocity: must be > 0"), std::string::npos);
}

TEST(Runner, OutputsRoundTripAndRestartFromTheBed) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("segfill_out_" + std::to_string(::getpid()));
  RunControl control;
  const RunOutcome out = RunScene(TinyFilling(), control);
  ASSERT_EQ(out.status, RunStatus::kCompleted);
  WriteRunOutputs(dir, out);
  for (const char* f : {"bed.csv", "scene.json", "summary.json"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  // the normalised scene parses back
  v1::Scene again;
  std::string error;
  ASSERT_TRUE(LoadSceneFile(dir / "scene.json", &again, &error)) << error;
  EXPECT_EQ(again.numerics().time_step(), out.summary.time_step());
  // the settled bed starts a new run: every value read back exactly
  std::vector<v1::Particle> particles;
  ASSERT_TRUE(ReadParticlesCsv(dir / "bed.csv", "sand", &particles, &error)) << error;
  ASSERT_EQ(particles.size(), out.bed.size());
  for (size_t i = 0; i < particles.size(); ++i) {
    EXPECT_EQ(particles[i].position().x(), out.bed[i].x);
    EXPECT_EQ(particles[i].diameter(), out.bed[i].d);
  }
  v1::Scene restart = TinyFilling();
  restart.clear_chute();
  restart.set_particles_csv((dir / "bed.csv").string());
  restart.mutable_numerics()->mutable_end()->set_max_time(0.01);
  const RunOutcome second = RunScene(restart, RunControl());
  EXPECT_EQ(second.status, RunStatus::kCompleted) << second.error.message();
  std::filesystem::remove_all(dir);
}

// The progress bar of a small filling: the chute's travel while feeding,
// then the kinetic energy's way to rest; it never goes back, and it reaches
// 1 only with the phase "finished", in the last report.
TEST(Runner, ProgressMovesThroughTheSettlingAndEndsFinished) {
  std::vector<Progress> reports;
  RunControl control;
  control.threads = 2;
  control.progress_interval_s = 0.0;  // every poll
  control.on_progress = [&](const Progress& p) { reports.push_back(p); };
  const RunOutcome out = RunScene(TinyFilling(), control);
  ASSERT_EQ(out.status, RunStatus::kCompleted) << out.error.message();
  ASSERT_GE(reports.size(), 3u);
  EXPECT_EQ(reports.front().phase, "feeding");
  EXPECT_EQ(reports.back().phase, "finished");
  EXPECT_EQ(reports.back().fraction, 1.0);
  EXPECT_EQ(reports.back().eta_seconds, 0.0);
  std::vector<double> settling;
  for (size_t i = 0; i < reports.size(); ++i) {
    const Progress& p = reports[i];
    if (i > 0) {
      EXPECT_GE(p.fraction, reports[i - 1].fraction) << "report " << i;
      // feeding, then settling, then finished
      if (reports[i - 1].phase == "settling") {
        EXPECT_NE(p.phase, "feeding") << i;
      }
    }
    if (i + 1 < reports.size()) {
      EXPECT_LT(p.fraction, 1.0) << i;
      EXPECT_NE(p.phase, "finished") << i;
    }
    EXPECT_GE(p.eta_seconds, 0.0) << i;
    if (p.phase == "feeding") {
      EXPECT_LT(p.particles_released, p.particles_total) << i;
    }
    if (p.phase == "settling") settling.push_back(p.fraction);
  }
  ASSERT_GE(settling.size(), 2u) << "a report while settling";
  EXPECT_GT(settling.back(), settling.front()) << "the bar moves while the bed settles";
}

// A run without a chute settles from its start; with max_time as its end
// the bar is at least the share of max_time simulated.
TEST(Runner, ProgressOfARunWithoutAChuteFollowsMaxTimeAtLeast) {
  v1::Scene scene = testing::TwoMaterialScene(1e7, 0.5, 0.3, 0.0);
  testing::AddParticle(&scene, 0.0, 0.0, 0.0, 0.01)->mutable_velocity()->set_x(1.0);
  scene.mutable_numerics()->mutable_end()->set_max_time(0.05);
  std::vector<Progress> reports;
  RunControl control;
  control.threads = 1;
  control.progress_interval_s = 0.0;
  control.on_progress = [&](const Progress& p) { reports.push_back(p); };
  const RunOutcome out = RunScene(scene, control);
  ASSERT_EQ(out.status, RunStatus::kCompleted) << out.error.message();
  EXPECT_EQ(out.summary.end_reason(), "max_time");
  ASSERT_FALSE(reports.empty());
  for (size_t i = 0; i + 1 < reports.size(); ++i) {
    EXPECT_EQ(reports[i].phase, "settling") << i;
    EXPECT_GE(reports[i].fraction, std::min(0.999, reports[i].simulated_time / 0.05)) << i;
  }
  EXPECT_EQ(reports.back().phase, "finished");
  EXPECT_EQ(reports.back().fraction, 1.0);
}

// The DataSets of the .pvd at path as "timestep part file" lines; fails the
// test when it is not complete XML.
std::vector<std::string> PvdDataSets(const std::filesystem::path& path) {
  std::string error;
  const auto doc = testing::ParseXmlFile(path, &error);
  EXPECT_NE(doc, nullptr) << path << ": " << error;
  std::vector<std::string> sets;
  if (!doc) return sets;
  for (const testing::XmlElement* e : doc->Find("DataSet"))
    sets.push_back(e->Attribute("timestep") + " " + e->Attribute("part") + " " +
                   e->Attribute("file"));
  return sets;
}

v1::Scene TinyFillingWithSnapshots() {
  v1::Scene scene = TinyFilling();
  scene.mutable_output()->set_snapshot_interval(0.05);
  scene.mutable_output()->set_write_vtk(true);
  return scene;
}

// Snapshots: the collection is complete XML whenever a report sees it; a
// run stopped at a checkpoint and resumed continues the same collection, to
// the one an uninterrupted run writes; every file it names is there.
TEST(Runner, SnapshotsFormOneCollectionAcrossAResume) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("segfill_snap_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  RunControl plain;
  plain.threads = 2;
  plain.snapshot_dir = dir / "plain";
  plain.progress_interval_s = 0.0;
  int parsed = 0;
  plain.on_progress = [&](const Progress&) {
    if (!std::filesystem::exists(plain.snapshot_dir / "snapshots.pvd")) return;
    PvdDataSets(plain.snapshot_dir / "snapshots.pvd");
    ++parsed;
  };
  const RunOutcome reference = RunScene(TinyFillingWithSnapshots(), plain);
  ASSERT_EQ(reference.status, RunStatus::kCompleted) << reference.error.message();
  EXPECT_GT(parsed, 3);
  const auto expected = PvdDataSets(plain.snapshot_dir / "snapshots.pvd");
  ASSERT_GE(expected.size(), 8u);
  for (size_t i = 0; i < expected.size(); ++i) {
    const std::string file = expected[i].substr(expected[i].rfind(' ') + 1);
    char snapshot[32];
    std::snprintf(snapshot, sizeof snapshot, "snapshot_%04zu.vtp", i / 2);
    EXPECT_EQ(file, i % 2 ? "geometry.vtp" : snapshot);
    EXPECT_TRUE(std::filesystem::exists(plain.snapshot_dir / file)) << file;
  }

  // stopped at a checkpoint after a few snapshots, then resumed
  std::atomic<bool> request{false};
  RunControl first = testing::StopAtCheckpoint(dir / "run.ckpt", 0.17, &request, 2);
  first.snapshot_dir = dir / "resumed";
  ASSERT_EQ(RunScene(TinyFillingWithSnapshots(), first).status, RunStatus::kCancelled);
  const auto before = PvdDataSets(first.snapshot_dir / "snapshots.pvd");
  EXPECT_GE(before.size(), 8u);
  EXPECT_LT(before.size(), expected.size());
  const RunOutcome resumed = RunScene(TinyFillingWithSnapshots(), testing::ResumeAfter(first));
  ASSERT_EQ(resumed.status, RunStatus::kCompleted) << resumed.error.message();
  ASSERT_TRUE(resumed.resumed);
  EXPECT_EQ(PvdDataSets(first.snapshot_dir / "snapshots.pvd"), expected);

  // the final bed: bed.vtp and geometry.vtp as one time of bed.pvd
  WriteRunOutputs(dir / "out", resumed);
  const auto bed = PvdDataSets(dir / "out" / "bed.pvd");
  ASSERT_EQ(bed.size(), 2u);
  EXPECT_EQ(bed[0].substr(bed[0].find(' ')), " 0 bed.vtp");
  EXPECT_EQ(bed[1].substr(bed[1].find(' ')), " 1 geometry.vtp");
  std::string error;
  EXPECT_NE(testing::ParseXmlFile(dir / "out" / "bed.vtp", &error), nullptr) << error;
  EXPECT_NE(testing::ParseXmlFile(dir / "out" / "geometry.vtp", &error), nullptr) << error;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace segfill
