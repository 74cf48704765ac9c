// The real segfilld estimates: EstimateJob and the SubmitJob response give
// steps, particle-steps and wall time (from the start calibration, then from
// past jobs), the result keeps the estimate with the actual cost, and
// `segfill estimate` prints it.
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include "daemon_harness.h"
#include "engine/scene_io.h"

namespace segfill::testing {
namespace {

namespace fs = std::filesystem;

grpc::Status Estimate(v1::FillingService::Stub* stub, const v1::Scene& scene,
                      v1::JobEstimate* out) {
  v1::EstimateJobRequest req;
  *req.mutable_scene() = scene;
  auto ctx = Context("", 60);
  return stub->EstimateJob(ctx.get(), req, out);
}

std::string QueryOne(const fs::path& db, const std::string& sql) {
  sqlite3* conn = nullptr;
  sqlite3_open_v2(db.c_str(), &conn, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* stmt = nullptr;
  std::string out = "no row";
  if (sqlite3_prepare_v2(conn, sql.c_str(), -1, &stmt, nullptr) == SQLITE_OK &&
      sqlite3_step(stmt) == SQLITE_ROW) {
    const auto* text = sqlite3_column_text(stmt, 0);
    out = text ? reinterpret_cast<const char*>(text) : "NULL";
  }
  sqlite3_finalize(stmt);
  sqlite3_close(conn);
  return out;
}

// The scene with its box `copies` times deeper and its particles copied into
// the new depth along y.
v1::Scene DeeperBy(const v1::Scene& scene, int copies) {
  v1::Scene deeper = scene;
  deeper.mutable_container()->set_depth(copies * scene.container().depth());
  for (int copy = 1; copy < copies; ++copy) {
    for (int k = 0; k < scene.particles_size(); ++k) {
      v1::Particle* p = deeper.add_particles();
      *p = scene.particles(k);
      p->mutable_position()->set_y(p->position().y() + copy * scene.container().depth());
    }
  }
  return deeper;
}

TEST(DaemonEstimate, CalibrationThenPastJobsAndTheActualCostIsKept) {
  Daemon d(FreshDir("estimate"));
  ASSERT_TRUE(d.Start({"--calibrate", "1"})) << d.log();
  auto stub = d.Stub();
  const v1::Scene scene = SmallScene(0.2, true);

  // before the calibration ends the wall time may be unknown; wait for it
  v1::JobEstimate e;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  do {
    ASSERT_TRUE(Estimate(stub.get(), scene, &e).ok());
    if (e.throughput_source() == "calibration") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  } while (std::chrono::steady_clock::now() < deadline);
  ASSERT_EQ(e.throughput_source(), "calibration") << d.log();
  EXPECT_EQ(e.particles(), 24);
  EXPECT_TRUE(e.ends_at_max_time());
  EXPECT_GT(e.steps(), 0);
  EXPECT_DOUBLE_EQ(e.particle_steps(), 24.0 * static_cast<double>(e.steps()));
  EXPECT_GT(e.particle_steps_per_second(), 0);
  EXPECT_NEAR(e.wall_seconds(), e.particle_steps() / e.particle_steps_per_second(), 1e-9);
  EXPECT_EQ(e.threads(), 1);
  EXPECT_EQ(QueryOne(d.db(), "SELECT COUNT(*) FROM calibrations;"), "1");
  // the 24-sphere scene is smaller than the calibration's filling: no warning
  EXPECT_DOUBLE_EQ(e.mean_particles(), 24.0);
  EXPECT_GT(e.throughput_mean_particles(), 3 * 24.0);
  EXPECT_TRUE(e.throughput_note().empty()) << e.throughput_note();

  // the submission answers with the estimate; the result keeps it with the actual cost
  v1::SubmitJobRequest req;
  *req.mutable_scene() = scene;
  v1::SubmitJobResponse sub;
  {
    auto ctx = Context();
    ASSERT_TRUE(stub->SubmitJob(ctx.get(), req, &sub).ok());
  }
  ASSERT_TRUE(sub.has_estimate());
  EXPECT_EQ(sub.estimate().steps(), e.steps());
  const v1::Job job = WaitForJob(stub.get(), sub.job().id(), [](const v1::Job& j) {
    return j.state() == v1::JOB_STATE_COMPLETED || j.state() == v1::JOB_STATE_FAILED;
  });
  ASSERT_EQ(job.state(), v1::JOB_STATE_COMPLETED) << d.log();
  v1::GetResultRequest rreq;
  rreq.set_job_id(job.id());
  v1::Result result;
  {
    auto ctx = Context();
    ASSERT_TRUE(stub->GetResult(ctx.get(), rreq, &result).ok());
  }
  ASSERT_TRUE(result.has_estimate());
  EXPECT_EQ(result.estimate().steps(), e.steps());
  EXPECT_EQ(result.estimate().actual_steps(), result.summary().steps());
  EXPECT_LE(std::abs(result.estimate().actual_steps() - e.steps()), 1);  // runs to max_time
  EXPECT_DOUBLE_EQ(result.estimate().actual_wall_seconds(), result.summary().wall_time());
  const std::string ratio = QueryOne(
      d.db(),
      "SELECT wall_time_ratio FROM estimates WHERE job_id = " + std::to_string(job.id()) + ";");
  EXPECT_NE(ratio, "NULL");
  EXPECT_NE(ratio, "no row");

  // now a past job on one thread sets the throughput
  ASSERT_TRUE(Estimate(stub.get(), scene, &e).ok());
  EXPECT_EQ(e.throughput_source(), "past_jobs");
  EXPECT_DOUBLE_EQ(e.particle_steps_per_second(), result.summary().particle_steps_per_second());
  // but not for the scene without the energy ledger, which runs faster: no
  // such job has run, so the calibration (with the ledger) is used, and said
  v1::Scene unbalanced = scene;
  unbalanced.mutable_output()->set_energy_balance(false);
  ASSERT_TRUE(Estimate(stub.get(), unbalanced, &e).ok());
  EXPECT_EQ(e.throughput_source(), "calibration");
  EXPECT_NE(e.throughput_note().find("energy ledger"), std::string::npos) << e.throughput_note();
  // but not for a bed of another size: 5x the particles (the box 5x deeper,
  // four more copies of each particle along y) falls back to the calibration
  const v1::Scene larger = DeeperBy(scene, 5);
  ASSERT_TRUE(Estimate(stub.get(), larger, &e).ok());
  EXPECT_EQ(e.particles(), 5 * scene.particles_size());
  EXPECT_EQ(e.throughput_source(), "calibration");
  const double calibration_particles = e.throughput_mean_particles();
  EXPECT_TRUE(e.throughput_note().empty()) << "120 spheres are within 3x of the calibration";

  // a bed more than 3x the calibration's mean particles per step is warned
  // about: larger beds run slower per particle-step than the calibration
  const v1::Scene much_larger = DeeperBy(
      larger, static_cast<int>(std::ceil(4 * calibration_particles / larger.particles_size())));
  ASSERT_TRUE(Estimate(stub.get(), much_larger, &e).ok());
  EXPECT_EQ(e.throughput_source(), "calibration");
  EXPECT_GT(e.mean_particles(), 3 * calibration_particles);
  EXPECT_NE(e.throughput_note().find("optimistic"), std::string::npos) << e.throughput_note();

  // a bad scene is refused with its field
  v1::Scene bad = scene;
  bad.mutable_materials(0)->set_density(-1);
  EXPECT_EQ(Estimate(stub.get(), bad, &e).error_code(), grpc::StatusCode::INVALID_ARGUMENT);

  // the CLI
  const fs::path file = d.dir() / "scene.json";
  std::ofstream(file) << SceneToJson(scene);
  const CommandResult cli = Segfill(d, {"estimate", file.string()});
  EXPECT_EQ(cli.exit_code, 0) << cli.err;
  EXPECT_NE(cli.out.find("steps"), std::string::npos) << cli.out;
  EXPECT_NE(cli.out.find("past_jobs"), std::string::npos) << cli.out;
  d.Signal(SIGTERM);
  EXPECT_EQ(d.Wait(), 0) << d.log();
}

// A scene whose container holds the feed below the chute's outlet only as a
// shallow heap (the paper's, engine/heap_reach.h) is warned of in the
// estimate, before it runs, and `segfill estimate` prints the warning; the
// demo's container holds its heap, and its estimate warns of nothing.
TEST(DaemonEstimate, AContainerWhoseHeapReachesTheOutletIsWarnedOfBeforeTheRun) {
  Daemon d(FreshDir("estimate-outlet"));
  ASSERT_TRUE(d.Start({})) << d.log();
  auto stub = d.Stub();
  const auto shipped = [](const std::string& name) {
    v1::Scene scene;
    std::string error;
    EXPECT_TRUE(LoadSceneFile(fs::path(SEGFILL_SOURCE_DIR) / "scenes" / name, &scene, &error))
        << error;
    return scene;
  };
  v1::JobEstimate e;
  ASSERT_TRUE(Estimate(stub.get(), shipped("paper-alumina.json"), &e).ok());
  ASSERT_EQ(e.warnings_size(), 1);
  EXPECT_NE(e.warnings(0).find("flatter than about 28.5 degrees"), std::string::npos)
      << e.warnings(0);
  ASSERT_TRUE(Estimate(stub.get(), shipped("demo-alumina.json"), &e).ok());
  EXPECT_EQ(e.warnings_size(), 0);
  const CommandResult cli = Segfill(
      d, {"estimate", (fs::path(SEGFILL_SOURCE_DIR) / "scenes" / "paper-alumina.json").string()});
  EXPECT_EQ(cli.exit_code, 0) << cli.err;
  EXPECT_NE(cli.out.find("warning: the container holds the feed's bed"), std::string::npos)
      << cli.out;
  d.Signal(SIGTERM);
  EXPECT_EQ(d.Wait(), 0) << d.log();
}

}  // namespace
}  // namespace segfill::testing
