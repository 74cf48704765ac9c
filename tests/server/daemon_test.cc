// The real segfilld on a loopback port, driven by a gRPC client: submit,
// watch, result; bad scenes; cancel; cache; SIGKILL and SIGTERM; auth;
// TLS off loopback; concurrent clients.
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>

#include "daemon_harness.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "server/sha256.h"

namespace segfill::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

bool IsFinal(const v1::Job& j) {
  return j.state() == v1::JOB_STATE_COMPLETED || j.state() == v1::JOB_STATE_FAILED ||
         j.state() == v1::JOB_STATE_CANCELLED;
}

v1::SubmitJobResponse Submit(v1::FillingService::Stub* stub, const v1::Scene& scene,
                             const std::string& token = "", bool force = false,
                             grpc::Status* status = nullptr) {
  v1::SubmitJobRequest req;
  *req.mutable_scene() = scene;
  req.set_force(force);
  v1::SubmitJobResponse resp;
  auto ctx = Context(token);
  const grpc::Status s = stub->SubmitJob(ctx.get(), req, &resp);
  if (status) {
    *status = s;
  } else {
    EXPECT_TRUE(s.ok()) << s.error_message();
  }
  return resp;
}

v1::Result GetResult(v1::FillingService::Stub* stub, int64_t id, grpc::Status* status = nullptr) {
  v1::GetResultRequest req;
  req.set_job_id(id);
  v1::Result result;
  auto ctx = Context();
  const grpc::Status s = stub->GetResult(ctx.get(), req, &result);
  if (status) *status = s;
  return result;
}

bool Serving(const Daemon& d) {
  auto health = grpc::health::v1::Health::NewStub(
      grpc::CreateChannel(d.address(), grpc::InsecureChannelCredentials()));
  grpc::health::v1::HealthCheckRequest req;
  grpc::health::v1::HealthCheckResponse resp;
  auto ctx = Context("", 5);
  return health->Check(ctx.get(), req, &resp).ok() &&
         resp.status() == grpc::health::v1::HealthCheckResponse::SERVING;
}

std::string IntegrityCheck(const fs::path& db) {
  sqlite3* conn = nullptr;
  sqlite3_open_v2(db.c_str(), &conn, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* stmt = nullptr;
  std::string out = "no answer";
  if (sqlite3_prepare_v2(conn, "PRAGMA integrity_check;", -1, &stmt, nullptr) == SQLITE_OK &&
      sqlite3_step(stmt) == SQLITE_ROW) {
    out = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
  }
  sqlite3_finalize(stmt);
  sqlite3_close(conn);
  return out;
}

TEST(Daemon, SubmitWatchResult) {
  Daemon d(FreshDir("submit"));
  ASSERT_TRUE(d.Start()) << d.log();
  EXPECT_TRUE(Serving(d));
  auto stub = d.Stub();
  const v1::SubmitJobResponse sub = Submit(stub.get(), SmallScene(0.3, true));
  ASSERT_GT(sub.job().id(), 0);
  EXPECT_EQ(sub.job().state(), v1::JOB_STATE_QUEUED);
  EXPECT_EQ(sub.job().owner(), "local");

  auto ctx = Context("", 60);
  v1::WatchJobRequest wreq;
  wreq.set_job_id(sub.job().id());
  auto reader = stub->WatchJob(ctx.get(), wreq);
  v1::JobProgress p;
  std::vector<v1::JobProgress> seen;
  while (reader->Read(&p)) seen.push_back(p);
  ASSERT_TRUE(reader->Finish().ok());
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back().state(), v1::JOB_STATE_COMPLETED);
  EXPECT_EQ(seen.back().fraction(), 1.0);
  for (size_t k = 1; k < seen.size(); ++k) {
    EXPECT_GE(seen[k].simulated_time(), seen[k - 1].simulated_time() - 1e-12);
  }

  grpc::Status status;
  const v1::Result r = GetResult(stub.get(), sub.job().id(), &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(r.summary().particles(), 24);
  EXPECT_EQ(r.bed_particles(), 24);
  EXPECT_EQ(r.segregation().classes_size(), 5);
  EXPECT_TRUE(r.segregation().classes(1).has_segregation_index());
  const fs::path bed = d.data_dir() / r.bed_file();
  ASSERT_TRUE(fs::exists(bed));
  EXPECT_EQ(server::Sha256FileHex(bed).value_or(""), r.bed_sha256());

  v1::ServerInfo info;
  auto ictx = Context();
  ASSERT_TRUE(stub->GetServerInfo(ictx.get(), {}, &info).ok());
  EXPECT_EQ(info.workers(), 1);
  EXPECT_EQ(info.completed(), 1);
  EXPECT_EQ(info.queued(), 0);
  EXPECT_FALSE(info.engine_version().empty());

  // not found, and the result of a job that does not exist
  v1::GetJobRequest greq;
  greq.set_job_id(12345);
  v1::Job job;
  auto gctx = Context();
  EXPECT_EQ(stub->GetJob(gctx.get(), greq, &job).error_code(), grpc::StatusCode::NOT_FOUND);
  GetResult(stub.get(), 12345, &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  d.Signal(SIGTERM);
  EXPECT_EQ(d.Wait(), 0) << d.log();
}

// A scene and the field path its refusal must name.
struct BadCase {
  std::string what;
  std::function<void(v1::Scene*)> spoil;
  std::string field;
};

// Spinning OpenMP waits collapse a run on a busy machine: segfilld makes its
// engine threads wait passively, after a bounded spin, unless the user chose
// a policy.
TEST(Daemon, EngineThreadsWaitPassivelyUnlessTheUserChoseAPolicy) {
  const char* inherited = std::getenv("OMP_WAIT_POLICY");
  const std::string restore = inherited ? inherited : "";
  const char* inherited_spin = std::getenv("GOMP_SPINCOUNT");
  const std::string restore_spin = inherited_spin ? inherited_spin : "";
  unsetenv("GOMP_SPINCOUNT");
  auto served_with = [](const std::string& name) {
    Daemon d(FreshDir(name));
    EXPECT_TRUE(d.Start({"--workers", "0"})) << d.log();
    // the line may land in the log just after the daemon starts serving
    std::string log = d.log();
    for (int k = 0; k < 100 && log.find("OMP_WAIT_POLICY=") == std::string::npos; ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      log = d.log();
    }
    const size_t at = log.find("OMP_WAIT_POLICY=");
    return at == std::string::npos ? log : log.substr(at, log.find('\n', at) - at);
  };
  unsetenv("OMP_WAIT_POLICY");
  EXPECT_EQ(served_with("wait-unset"), "OMP_WAIT_POLICY=PASSIVE, GOMP_SPINCOUNT=1000");
  setenv("GOMP_SPINCOUNT", "50", 1);
  EXPECT_EQ(served_with("wait-spin-set"), "OMP_WAIT_POLICY=PASSIVE, GOMP_SPINCOUNT=50");
  unsetenv("GOMP_SPINCOUNT");
  setenv("OMP_WAIT_POLICY", "ACTIVE", 1);
  EXPECT_EQ(served_with("wait-active"), "OMP_WAIT_POLICY=ACTIVE");
  if (inherited_spin) setenv("GOMP_SPINCOUNT", restore_spin.c_str(), 1);
  if (inherited) {
    setenv("OMP_WAIT_POLICY", restore.c_str(), 1);
  } else {
    unsetenv("OMP_WAIT_POLICY");
  }
}

TEST(Daemon, BadScenesGetInvalidArgumentAndTheDaemonStaysUp) {
  Daemon d(FreshDir("bad"));
  ASSERT_TRUE(d.Start(
      {"--max-particles", "1000", "--max-simulated-time", "100", "--max-message-bytes", "1000000"}))
      << d.log();
  auto stub = d.Stub();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<BadCase> cases = {
      {"negative density", [](v1::Scene* s) { s->mutable_materials(0)->set_density(-1); },
       "scene.materials[0].density"},
      {"zero modulus", [](v1::Scene* s) { s->mutable_materials(1)->set_youngs_modulus(0); },
       "scene.materials[1].youngs_modulus"},
      {"poisson 0.5", [](v1::Scene* s) { s->mutable_materials(0)->set_poisson_ratio(0.5); },
       "scene.materials[0].poisson_ratio"},
      {"unknown material",
       [](v1::Scene* s) { s->mutable_particles(3)->set_material("unobtainium"); },
       "scene.particles[3].material"},
      {"NaN position",
       [=](v1::Scene* s) { s->mutable_particles(0)->mutable_position()->set_x(nan); },
       "scene.particles[0].position.x"},
      {"infinite velocity",
       [](v1::Scene* s) {
         s->mutable_particles(2)->mutable_velocity()->set_z(
             std::numeric_limits<double>::infinity());
       },
       "scene.particles[2].velocity.z"},
      {"negative diameter", [](v1::Scene* s) { s->mutable_particles(5)->set_diameter(-0.01); },
       "scene.particles[5].diameter"},
      {"restitution 0", [](v1::Scene* s) { s->mutable_pairs(0)->set_restitution(0); },
       "scene.pairs[0].restitution"},
      {"missing wall pair", [](v1::Scene* s) { s->clear_wall_pairs(); }, "scene.wall_pairs"},
      {"no particles", [](v1::Scene* s) { s->clear_particles(); }, "scene.particles"},
      {"chute without container",
       [](v1::Scene* s) {
         s->clear_container();
         s->mutable_chute()->set_width(0.05);
       },
       "scene.chute"},
      {"inverted box",
       [](v1::Scene* s) {
         auto* box = s->add_walls()->mutable_box();
         s->mutable_walls(0)->set_material("steel");
         box->mutable_min()->set_x(1);
         box->mutable_max()->set_y(1);
         box->mutable_max()->set_z(1);
       },
       "scene.walls[0].box"},
      {"zero plane normal",
       [](v1::Scene* s) {
         s->add_walls()->mutable_plane();
         s->mutable_walls(0)->set_material("steel");
       },
       "scene.walls[0].plane.normal"},
      {"negative max_time",
       [](v1::Scene* s) { s->mutable_numerics()->mutable_end()->set_max_time(-1); },
       "scene.numerics.end.max_time"},
      {"over the time limit",
       [](v1::Scene* s) { s->mutable_numerics()->mutable_end()->set_max_time(1000); },
       "scene.numerics.end.max_time"},
      {"over the particle limit",
       [](v1::Scene* s) {
         for (int k = 0; k < 1000; ++k) *s->add_particles() = s->particles(0);
       },
       "scene.particles"},
      {"client file", [](v1::Scene* s) { s->set_particles_csv("/etc/passwd"); },
       "scene.particles_csv"},
      {"negative threads", [](v1::Scene* s) { s->mutable_numerics()->set_threads(-2); },
       "scene.numerics.threads"},
      {"empty scene", [](v1::Scene* s) { s->Clear(); }, "scene.particles"},
  };
  for (const BadCase& c : cases) {
    v1::Scene scene = SmallScene(0.05);
    c.spoil(&scene);
    grpc::Status status;
    Submit(stub.get(), scene, "", false, &status);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << c.what;
    EXPECT_NE(status.error_message().find(c.field), std::string::npos)
        << c.what << ": " << status.error_message();
    v1::FieldViolations details;
    ASSERT_TRUE(details.ParseFromString(status.error_details())) << c.what;
    bool named = false;
    for (const auto& v : details.violations()) named |= v.field().starts_with(c.field);
    EXPECT_TRUE(named) << c.what;
  }
  // a request without a scene, and several problems at once
  {
    v1::SubmitJobResponse resp;
    auto ctx = Context();
    const grpc::Status s = stub->SubmitJob(ctx.get(), v1::SubmitJobRequest(), &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    v1::Scene scene = SmallScene(0.05);
    scene.mutable_materials(0)->set_density(-1);
    scene.mutable_particles(1)->set_diameter(0);
    grpc::Status status;
    Submit(stub.get(), scene, "", false, &status);
    EXPECT_NE(status.error_message().find("scene.materials[0].density"), std::string::npos);
    EXPECT_NE(status.error_message().find("scene.particles[1].diameter"), std::string::npos);
  }
  // one bad scene in a batch refuses the whole batch, with its index
  {
    v1::SubmitJobsRequest batch;
    *batch.add_jobs()->mutable_scene() = SmallScene(0.05);
    v1::Scene bad = SmallScene(0.05, false, 2);
    bad.mutable_materials(0)->set_density(-1);
    *batch.add_jobs()->mutable_scene() = bad;
    v1::SubmitJobsResponse resp;
    auto ctx = Context();
    const grpc::Status s = stub->SubmitJobs(ctx.get(), batch, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(s.error_message().find("jobs[1].scene.materials[0].density"), std::string::npos)
        << s.error_message();
  }
  // bigger than the message limit: refused by gRPC, the daemon lives on
  {
    v1::Scene huge = SmallScene(0.05);
    huge.set_description(std::string(2'000'000, 'x'));
    grpc::Status status;
    Submit(stub.get(), huge, "", false, &status);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  }
  EXPECT_TRUE(d.Running());
  EXPECT_TRUE(Serving(d));
  v1::ListJobsRequest lreq;
  v1::ListJobsResponse lresp;
  auto lctx = Context();
  ASSERT_TRUE(stub->ListJobs(lctx.get(), lreq, &lresp).ok());
  EXPECT_EQ(lresp.jobs_size(), 0);  // nothing refused was stored
  const auto ok = Submit(stub.get(), SmallScene(0.05));
  EXPECT_EQ(WaitForJob(stub.get(), ok.job().id(), IsFinal).state(), v1::JOB_STATE_COMPLETED);
}

TEST(Daemon, CancelARunningJob) {
  Daemon d(FreshDir("cancel"));
  ASSERT_TRUE(d.Start()) << d.log();
  auto stub = d.Stub();
  const auto sub = Submit(stub.get(), SmallScene(1000, true));
  const int64_t id = sub.job().id();
  const auto running = WaitForJob(stub.get(), id, [](const v1::Job& j) {
    return j.state() == v1::JOB_STATE_RUNNING && j.progress().step() > 0;
  });
  ASSERT_EQ(running.state(), v1::JOB_STATE_RUNNING);
  v1::CancelJobRequest req;
  req.set_job_id(id);
  v1::Job job;
  const auto t0 = std::chrono::steady_clock::now();
  auto ctx = Context();
  ASSERT_TRUE(stub->CancelJob(ctx.get(), req, &job).ok());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1500ms);
  EXPECT_EQ(job.state(), v1::JOB_STATE_CANCELLED);
  grpc::Status status;
  GetResult(stub.get(), id, &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  auto ctx2 = Context();
  EXPECT_EQ(stub->CancelJob(ctx2.get(), req, &job).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  // a cancelled run is no cache
  const auto again = Submit(stub.get(), SmallScene(1000, true));
  EXPECT_FALSE(again.cached());
  EXPECT_NE(again.job().id(), id);
}

TEST(Daemon, IdenticalScenesAreComputedOnce) {
  Daemon d(FreshDir("cache"));
  ASSERT_TRUE(d.Start()) << d.log();
  auto stub = d.Stub();
  const auto first = Submit(stub.get(), SmallScene(0.05));
  EXPECT_FALSE(first.cached());
  WaitForJob(stub.get(), first.job().id(), IsFinal);
  // the same scene, with a default written out, is the same canonical scene
  v1::Scene same = SmallScene(0.05);
  same.mutable_numerics()->set_threads(0);
  const auto second = Submit(stub.get(), same);
  EXPECT_TRUE(second.cached());
  EXPECT_EQ(second.job().result_job_id(), first.job().id());
  EXPECT_EQ(second.job().state(), v1::JOB_STATE_COMPLETED);
  const auto forced = Submit(stub.get(), same, "", true);
  EXPECT_FALSE(forced.cached());
  EXPECT_NE(forced.job().id(), first.job().id());
  const auto other = Submit(stub.get(), SmallScene(0.05, false, 7));
  EXPECT_FALSE(other.cached());

  // a batch: identical entries after the first are cached, in order
  v1::SubmitJobsRequest batch;
  for (int seed : {11, 11, 12}) *batch.add_jobs()->mutable_scene() = SmallScene(0.05, false, seed);
  v1::SubmitJobsResponse resp;
  auto ctx = Context();
  ASSERT_TRUE(stub->SubmitJobs(ctx.get(), batch, &resp).ok());
  ASSERT_EQ(resp.jobs_size(), 3);
  EXPECT_FALSE(resp.jobs(0).cached());
  EXPECT_TRUE(resp.jobs(1).cached());
  EXPECT_EQ(resp.jobs(1).job().result_job_id(), resp.jobs(0).job().id());
  EXPECT_FALSE(resp.jobs(2).cached());
  EXPECT_LT(resp.jobs(0).job().id(), resp.jobs(2).job().id());

  // a retried request id returns the first job even with force
  v1::SubmitJobRequest retry;
  *retry.mutable_scene() = SmallScene(0.05, false, 21);
  retry.set_client_request_id("doe-17");
  retry.set_force(true);
  v1::SubmitJobResponse a, b;
  auto c1 = Context();
  ASSERT_TRUE(stub->SubmitJob(c1.get(), retry, &a).ok());
  auto c2 = Context();
  ASSERT_TRUE(stub->SubmitJob(c2.get(), retry, &b).ok());
  EXPECT_TRUE(b.duplicate_request());
  EXPECT_EQ(a.job().id(), b.job().id());

  const auto forced_done = WaitForJob(stub.get(), forced.job().id(), IsFinal);
  ASSERT_EQ(forced_done.state(), v1::JOB_STATE_COMPLETED);
  EXPECT_EQ(GetResult(stub.get(), forced.job().id()).bed_sha256(),
            GetResult(stub.get(), first.job().id()).bed_sha256());
}

TEST(Daemon, SigkillDuringAJobThenRestartResumesBitwiseIdentical) {
  Daemon d(FreshDir("sigkill"));
  const std::vector<std::string> args = {"--checkpoint-interval", "0.2"};
  ASSERT_TRUE(d.Start(args)) << d.log();
  auto stub = d.Stub();
  const v1::Scene scene = SmallScene(6.0, true);
  const int64_t id = Submit(stub.get(), scene).job().id();
  const int64_t queued = Submit(stub.get(), SmallScene(0.05, false, 3)).job().id();
  const fs::path ckpt = d.data_dir() / "checkpoints" / ("job-" + std::to_string(id) + ".ckpt");
  const auto mid = WaitForJob(stub.get(), id, [&](const v1::Job& j) {
    return j.progress().fraction() > 0.25 && fs::exists(ckpt);
  });
  ASSERT_EQ(mid.state(), v1::JOB_STATE_RUNNING);
  ASSERT_LT(mid.progress().fraction(), 0.9) << "the job ran too fast to interrupt";
  d.Signal(SIGKILL);
  EXPECT_EQ(d.Wait(), 128 + SIGKILL);
  EXPECT_EQ(IntegrityCheck(d.db()), "ok");

  ASSERT_TRUE(d.Start(args)) << d.log();
  stub = d.Stub();
  const auto done = WaitForJob(stub.get(), id, IsFinal, 120);
  ASSERT_EQ(done.state(), v1::JOB_STATE_COMPLETED) << d.log();
  EXPECT_EQ(done.attempts(), 2);
  EXPECT_EQ(WaitForJob(stub.get(), queued, IsFinal).state(), v1::JOB_STATE_COMPLETED);
  const v1::Result resumed = GetResult(stub.get(), id);

  // the same scene uninterrupted
  const int64_t fresh = Submit(stub.get(), scene, "", true).job().id();
  ASSERT_EQ(WaitForJob(stub.get(), fresh, IsFinal, 120).state(), v1::JOB_STATE_COMPLETED);
  const v1::Result straight = GetResult(stub.get(), fresh);
  EXPECT_EQ(resumed.bed_sha256(), straight.bed_sha256());
  EXPECT_EQ(resumed.segregation().SerializeAsString(), straight.segregation().SerializeAsString());
  EXPECT_EQ(resumed.summary().steps(), straight.summary().steps());
  EXPECT_FALSE(fs::exists(ckpt));
  d.Signal(SIGTERM);
  EXPECT_EQ(d.Wait(), 0);
  EXPECT_EQ(IntegrityCheck(d.db()), "ok");
}

TEST(Daemon, SigtermCheckpointsEndsWatchStreamsAndReturns) {
  Daemon d(FreshDir("sigterm"));
  ASSERT_TRUE(d.Start()) << d.log();
  auto stub = d.Stub();
  const int64_t id = Submit(stub.get(), SmallScene(1000, true)).job().id();
  WaitForJob(stub.get(), id, [](const v1::Job& j) { return j.progress().step() > 0; });
  grpc::Status watch_status;
  std::atomic<bool> watch_done{false};
  std::thread watcher([&] {
    grpc::ClientContext ctx;
    v1::WatchJobRequest req;
    req.set_job_id(id);
    auto reader = stub->WatchJob(&ctx, req);
    v1::JobProgress p;
    while (reader->Read(&p)) {
    }
    watch_status = reader->Finish();
    watch_done = true;
  });
  std::this_thread::sleep_for(300ms);
  const auto t0 = std::chrono::steady_clock::now();
  d.Signal(SIGTERM);
  EXPECT_EQ(d.Wait(20), 0) << d.log();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
  watcher.join();
  EXPECT_TRUE(watch_done);
  EXPECT_EQ(watch_status.error_code(), grpc::StatusCode::UNAVAILABLE)
      << watch_status.error_message();
  EXPECT_TRUE(fs::exists(d.data_dir() / "checkpoints" / ("job-" + std::to_string(id) + ".ckpt")));
  EXPECT_EQ(IntegrityCheck(d.db()), "ok");
  // back in the queue: after a restart it runs again, resumed
  ASSERT_TRUE(d.Start()) << d.log();
  stub = d.Stub();
  const auto again = WaitForJob(
      stub.get(), id, [](const v1::Job& j) { return j.state() == v1::JOB_STATE_RUNNING; });
  EXPECT_EQ(again.state(), v1::JOB_STATE_RUNNING);
  EXPECT_EQ(again.attempts(), 2);
}

TEST(Daemon, TokensOwnersAndPermissions) {
  Daemon d(FreshDir("auth"));
  const fs::path tokens = d.dir() / "tokens";
  std::ofstream(tokens) << "ann-secret-token-0001 ann\n"
                           "bob-secret-token-0002 bob\n"
                           "boss-secret-token-0003 boss admin\n";
  ASSERT_TRUE(d.Start({"--tokens", tokens.string()})) << d.log();
  auto stub = d.Stub();
  grpc::Status status;
  Submit(stub.get(), SmallScene(0.05), "", false, &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  Submit(stub.get(), SmallScene(0.05), "wrong-token-wrong-token", false, &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  v1::ListJobsResponse list;
  auto lctx = Context();
  EXPECT_EQ(stub->ListJobs(lctx.get(), {}, &list).error_code(), grpc::StatusCode::UNAUTHENTICATED);

  const auto job = Submit(stub.get(), SmallScene(1000, true), "ann-secret-token-0001").job();
  EXPECT_EQ(job.owner(), "ann");
  v1::CancelJobRequest req;
  req.set_job_id(job.id());
  v1::Job out;
  auto bctx = Context("bob-secret-token-0002");
  EXPECT_EQ(stub->CancelJob(bctx.get(), req, &out).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  // bob may read ann's job
  v1::GetJobRequest greq;
  greq.set_job_id(job.id());
  auto gctx = Context("bob-secret-token-0002");
  EXPECT_TRUE(stub->GetJob(gctx.get(), greq, &out).ok());
  auto actx = Context("boss-secret-token-0003");
  ASSERT_TRUE(stub->CancelJob(actx.get(), req, &out).ok());
  EXPECT_EQ(out.state(), v1::JOB_STATE_CANCELLED);

  // ann cancels her own; bob reads her result
  const auto own = Submit(stub.get(), SmallScene(1000, true, 5), "ann-secret-token-0001").job();
  req.set_job_id(own.id());
  auto octx = Context("ann-secret-token-0001");
  ASSERT_TRUE(stub->CancelJob(octx.get(), req, &out).ok());
  const auto small = Submit(stub.get(), SmallScene(0.05), "ann-secret-token-0001").job();
  WaitForJob(stub.get(), small.id(), IsFinal, 60, "bob-secret-token-0002");
  v1::GetResultRequest rreq;
  rreq.set_job_id(small.id());
  v1::Result result;
  auto rctx = Context("bob-secret-token-0002");
  EXPECT_TRUE(stub->GetResult(rctx.get(), rreq, &result).ok());
}

TEST(Daemon, OffLoopbackNeedsTlsAndTokens) {
  {
    Daemon d(FreshDir("open"));
    EXPECT_FALSE(d.Start({"--listen", "0.0.0.0:0"}));
    EXPECT_EQ(d.Wait(), 1);
    EXPECT_NE(d.log().find("needs --tls-cert"), std::string::npos) << d.log();
  }
  const fs::path dir = FreshDir("tls");
  const std::string key = (dir / "key.pem").string(), cert = (dir / "cert.pem").string();
  const CommandResult gen =
      RunCommand({"/usr/bin/openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout",
                  key, "-out", cert, "-days", "1", "-subj", "/CN=localhost", "-addext",
                  "subjectAltName=DNS:localhost,IP:127.0.0.1"});
  if (gen.exit_code != 0) GTEST_SKIP() << "no openssl: " << gen.err;
  std::ofstream(dir / "tokens") << "ann-secret-token-0001 ann\n";
  Daemon d(dir);
  ASSERT_TRUE(d.Start({"--listen", "0.0.0.0:0", "--tls-cert", cert, "--tls-key", key, "--tokens",
                       (dir / "tokens").string()}))
      << d.log();
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = ReadFile(cert);
  auto stub = v1::FillingService::NewStub(
      grpc::CreateChannel("localhost:" + std::to_string(d.port()), grpc::SslCredentials(ssl)));
  v1::ServerInfo info;
  auto ctx = Context("ann-secret-token-0001");
  const grpc::Status s = stub->GetServerInfo(ctx.get(), {}, &info);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(info.user(), "ann");
  // plaintext is refused
  auto plain = v1::FillingService::NewStub(grpc::CreateChannel(
      "localhost:" + std::to_string(d.port()), grpc::InsecureChannelCredentials()));
  auto pctx = Context("ann-secret-token-0001", 3);
  EXPECT_FALSE(plain->GetServerInfo(pctx.get(), {}, &info).ok());
}

TEST(Daemon, ConcurrentClients) {
  Daemon d(FreshDir("concurrent"));
  ASSERT_TRUE(d.Start({"--workers", "2"})) << d.log();
  constexpr int kClients = 8, kJobsEach = 3;
  std::vector<std::thread> clients;
  std::vector<std::vector<int64_t>> ids(kClients);
  std::atomic<int> errors{0};
  for (int c = 0; c < kClients; ++c) {
    clients.emplace_back([&, c] {
      auto stub = d.Stub();  // a channel per client
      for (int k = 0; k < kJobsEach; ++k) {
        grpc::Status s;
        const auto r =
            Submit(stub.get(), SmallScene(0.05, false, 100 + c * kJobsEach + k), "", false, &s);
        if (!s.ok()) ++errors;
        ids[c].push_back(r.job().id());
        v1::ListJobsResponse list;
        auto ctx = Context();
        if (!stub->ListJobs(ctx.get(), {}, &list).ok()) ++errors;
      }
      for (int64_t id : ids[c]) {
        if (WaitForJob(stub.get(), id, IsFinal).state() != v1::JOB_STATE_COMPLETED) ++errors;
      }
    });
  }
  for (auto& t : clients) t.join();
  EXPECT_EQ(errors, 0) << d.log();
  std::set<int64_t> unique;
  for (const auto& v : ids) unique.insert(v.begin(), v.end());
  EXPECT_EQ(unique.size(), static_cast<size_t>(kClients * kJobsEach));
  auto stub = d.Stub();
  v1::ListJobsRequest req;
  req.add_states(v1::JOB_STATE_COMPLETED);
  req.set_page_size(10);
  int total = 0;
  do {
    v1::ListJobsResponse resp;
    auto ctx = Context();
    ASSERT_TRUE(stub->ListJobs(ctx.get(), req, &resp).ok());
    total += resp.jobs_size();
    req.set_page_token(resp.next_page_token());
  } while (!req.page_token().empty());
  EXPECT_EQ(total, kClients * kJobsEach);
  EXPECT_EQ(IntegrityCheck(d.db()), "ok");
}

TEST(Daemon, OneDaemonPerDatabaseAndOwnerOnlyFiles) {
  Daemon d(FreshDir("one-daemon"));
  ASSERT_FALSE(fs::exists(d.data_dir()));
  ASSERT_FALSE(fs::exists(d.db()));
  ASSERT_TRUE(d.Start()) << d.log();
  EXPECT_EQ(fs::status(d.data_dir()).permissions(), fs::perms(0700));
  EXPECT_EQ(fs::status(d.db()).permissions(), fs::perms(0600));
  for (const char* suffix : {"-wal", "-shm"}) {
    const fs::path p = d.db().string() + suffix;
    if (fs::exists(p)) {
      EXPECT_EQ(fs::status(p).permissions(), fs::perms(0600)) << p;
    }
  }
  std::string pid = ReadFile(d.data_dir() / "segfilld.lock");
  while (!pid.empty() && pid.back() == '\n') pid.pop_back();
  ASSERT_FALSE(pid.empty());
  EXPECT_EQ(ReadFile(d.db().string() + ".lock"), pid + "\n");

  // the same db and data dir; the same db elsewhere; the same data dir with another db
  const std::vector<std::pair<fs::path, fs::path>> clashes = {
      {d.db(), d.data_dir()}, {d.db(), d.dir() / "data2"}, {d.dir() / "other.db", d.data_dir()}};
  for (const auto& [db, data_dir] : clashes) {
    const auto t0 = std::chrono::steady_clock::now();
    const CommandResult second = RunCommand(
        {SEGFILLD_PATH, "serve", "--db", db.string(), "--data-dir", data_dir.string(), "--listen",
         "127.0.0.1:0", "--port-file", (d.dir() / "port2").string(), "--threads-per-job", "1"},
        {}, 10.0);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);
    EXPECT_EQ(second.exit_code, 1) << second.err;
    EXPECT_NE(second.err.find("another segfilld (pid " + pid + ")"), std::string::npos)
        << second.err;
    EXPECT_NE(second.err.find("one daemon per database and data directory"), std::string::npos)
        << second.err;
    EXPECT_FALSE(fs::exists(d.dir() / "port2"));
  }
  EXPECT_FALSE(fs::exists(d.dir() / "other.db"));  // refused before it touched the database

  EXPECT_TRUE(d.Running());
  auto stub = d.Stub();
  v1::ServerInfo info;
  auto ctx = Context();
  EXPECT_TRUE(stub->GetServerInfo(ctx.get(), {}, &info).ok());
}

}  // namespace
}  // namespace segfill::testing
