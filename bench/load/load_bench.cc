// Load benchmark of segfilld (not a timed test): submit latency, ListJobs
// time and the web page's answers (--http: the page, /api/jobs filtered,
// sorted and paged, /api/facets, /api/jobs/N) with N jobs (default 10,000)
// in the database. Starts the real daemon
// in queue-only mode (--workers 0) so that no job competes for the CPU.
//
//   bench_load [--jobs N] [--segfilld PATH] [--dir DIR] [--scene SCENE.json]
//
// --scene submits that scene (e.g. a chute scene of scenes/) with a new seed
// each time instead of a one-particle scene: every submission is then a new
// scene that admission draws and estimates (its chute is not packed).
#include <fcntl.h>
#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <httplib.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "segfill/v1/service.grpc.pb.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// A loopback port free now (for --http, which takes a fixed port).
int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof addr;
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Stats {
  double p50, p90, p99, max, mean;
};

Stats Summarise(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  double sum = 0;
  for (double x : v) sum += x;
  auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))]; };
  return {at(0.5), at(0.9), at(0.99), v.back(), sum / static_cast<double>(v.size())};
}

void PrintRow(const char* what, const Stats& s) {
  std::printf("| %-44s | %8.2f | %8.2f | %8.2f | %8.2f | %8.2f |\n", what, s.p50, s.p90, s.p99,
              s.max, s.mean);
}

// A one-particle scene; the seed makes every submission a distinct scene.
segfill::v1::Scene Scene(int seed) {
  segfill::v1::Scene s;
  s.set_name("load");
  for (const char* name : {"glass", "steel"}) {
    auto* m = s.add_materials();
    m->set_name(name);
    m->set_density(2500);
    m->set_youngs_modulus(1e7);
    m->set_poisson_ratio(0.25);
  }
  auto* pair = s.add_pairs();
  pair->set_material_a("glass");
  pair->set_material_b("glass");
  pair->set_restitution(0.5);
  pair->set_sliding_friction(0.3);
  auto* wall = s.add_wall_pairs();
  wall->set_particle_material("glass");
  wall->set_wall_material("steel");
  wall->set_restitution(0.5);
  wall->set_sliding_friction(0.3);
  auto* c = s.mutable_container();
  c->set_width(0.1);
  c->set_depth(0.02);
  c->set_height(0.1);
  c->set_wall_material("steel");
  auto* p = s.add_particles();
  p->mutable_position()->set_x(0.05);
  p->mutable_position()->set_y(0.01);
  p->mutable_position()->set_z(0.05);
  p->set_diameter(0.004);
  p->set_material("glass");
  s.mutable_numerics()->set_seed(static_cast<uint64_t>(seed));
  s.mutable_numerics()->mutable_end()->set_max_time(0.1);
  return s;
}

template <typename F>
std::vector<double> Time(int repeats, F&& f) {
  std::vector<double> v;
  for (int k = 0; k < repeats; ++k) {
    const auto t0 = Clock::now();
    f();
    v.push_back(Ms(t0, Clock::now()));
  }
  return v;
}

long long Steal() {
  std::ifstream in("/proc/stat");
  std::string cpu;
  long long v[8] = {};
  in >> cpu;
  for (auto& x : v) in >> x;
  return v[7];
}

}  // namespace

// The scene of --scene, its seed varied per submission; empty = Scene(seed).
segfill::v1::Scene g_scene_file;
bool g_use_scene_file = false;

segfill::v1::Scene NextScene(int seed) {
  if (!g_use_scene_file) return Scene(seed);
  segfill::v1::Scene s = g_scene_file;
  s.mutable_numerics()->set_seed(static_cast<uint64_t>(seed));
  return s;
}

int main(int argc, char** argv) {
  int jobs = 10000;
  std::string segfilld = SEGFILLD_PATH;
  fs::path dir = fs::temp_directory_path() / ("segfill-load-" + std::to_string(getpid()));
  for (int k = 1; k + 1 < argc; k += 2) {
    const std::string a = argv[k];
    if (a == "--jobs") jobs = std::atoi(argv[k + 1]);
    if (a == "--segfilld") segfilld = argv[k + 1];
    if (a == "--dir") dir = argv[k + 1];
    if (a == "--scene") {
      std::ifstream in(argv[k + 1]);
      std::stringstream text;
      text << in.rdbuf();
      if (!google::protobuf::util::JsonStringToMessage(text.str(), &g_scene_file).ok()) {
        std::fprintf(stderr, "cannot read the scene %s\n", argv[k + 1]);
        return 2;
      }
      g_use_scene_file = true;
    }
  }
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path port_file = dir / "port";
  const int http_port = FreePort();
  const std::string http = "127.0.0.1:" + std::to_string(http_port);
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open((dir / "daemon.log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, STDERR_FILENO);
    const std::string db = (dir / "segfill.db").string(), data = (dir / "data").string(),
                      pf = port_file.string();
    execl(segfilld.c_str(), segfilld.c_str(), "serve", "--db", db.c_str(), "--data-dir",
          data.c_str(), "--listen", "127.0.0.1:0", "--port-file", pf.c_str(), "--workers", "0",
          "--http", http.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  for (int k = 0; k < 500 && !fs::exists(port_file); ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::ifstream pin(port_file);
  int port = 0;
  pin >> port;
  if (port == 0) {
    std::fprintf(stderr, "segfilld did not start (see %s)\n", (dir / "daemon.log").c_str());
    return 1;
  }
  auto stub = segfill::v1::FillingService::NewStub(
      grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
  auto ctx = [] {
    auto c = std::make_unique<grpc::ClientContext>();
    c->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    return c;
  };
  bool ok = true;
  const long long steal0 = Steal();
  const auto wall0 = Clock::now();

  // submit one by one; every 10th job carries the label the filter test uses
  std::vector<double> submit;
  int seed = 0;
  for (int k = 0; k < jobs; ++k) {
    segfill::v1::SubmitJobRequest req;
    *req.mutable_scene() = NextScene(++seed);
    (*req.mutable_labels())["group"] = k % 100 == 0 ? "rare" : "common";
    segfill::v1::SubmitJobResponse resp;
    const auto t0 = Clock::now();
    auto c = ctx();
    ok &= stub->SubmitJob(c.get(), req, &resp).ok();
    submit.push_back(Ms(t0, Clock::now()));
  }
  const Stats first_1000 = Summarise({submit.begin(), submit.begin() + std::min(jobs, 1000)});
  const Stats last_1000 = Summarise({submit.end() - std::min(jobs, 1000), submit.end()});

  // a batch of 100 (a design of experiments)
  const auto batch = Time(5, [&] {
    segfill::v1::SubmitJobsRequest req;
    for (int k = 0; k < 100; ++k) *req.add_jobs()->mutable_scene() = NextScene(++seed);
    segfill::v1::SubmitJobsResponse resp;
    auto c = ctx();
    ok &= stub->SubmitJobs(c.get(), req, &resp).ok();
  });

  auto list = [&](segfill::v1::ListJobsRequest req) {
    segfill::v1::ListJobsResponse resp;
    auto c = ctx();
    ok &= stub->ListJobs(c.get(), req, &resp).ok();
    return resp;
  };
  segfill::v1::ListJobsRequest newest;
  newest.set_page_size(100);
  const auto list_first = Time(50, [&] { list(newest); });
  segfill::v1::ListJobsRequest rare;
  (*rare.mutable_labels())["group"] = "rare";
  rare.set_page_size(1000);
  const auto list_label = Time(20, [&] { list(rare); });
  segfill::v1::ListJobsRequest queued;
  queued.add_states(segfill::v1::JOB_STATE_QUEUED);
  queued.set_page_size(1000);
  const auto list_state = Time(20, [&] { list(queued); });
  int total = 0;
  const auto list_all = Time(3, [&] {
    segfill::v1::ListJobsRequest req;
    req.set_page_size(1000);
    total = 0;
    do {
      const auto resp = list(req);
      total += resp.jobs_size();
      req.set_page_token(resp.next_page_token());
    } while (!req.page_token().empty());
  });
  const auto info = Time(50, [&] {
    segfill::v1::ServerInfo i;
    auto c = ctx();
    ok &= stub->GetServerInfo(c.get(), {}, &i).ok();
  });
  // the web page: every answer its server-side time plus loopback HTTP
  httplib::Client web("127.0.0.1", http_port);
  web.set_read_timeout(60);
  const auto get = [&](const std::string& path) {
    const auto r = web.Get(path);
    ok &= r && r->status == 200;
  };
  const auto web_page = Time(50, [&] { get("/"); });
  const auto web_newest = Time(50, [&] { get("/api/jobs"); });
  const auto web_sorted = Time(50, [&] { get("/api/jobs?sort=particles&order=asc&page=100"); });
  const auto web_label = Time(50, [&] { get("/api/jobs?label=group%3Drare&sort=submitted"); });
  const auto web_state =
      Time(50, [&] { get("/api/jobs?state=queued&owner=local&sort=labels&page=50"); });
  const auto web_facets = Time(50, [&] { get("/api/facets"); });
  const auto web_job = Time(50, [&] { get("/api/jobs/" + std::to_string(jobs / 2)); });
  const double wall_s = Ms(wall0, Clock::now()) / 1000.0;
  const long long steal = Steal() - steal0;

  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  std::printf(
      "segfilld load benchmark: %d jobs submitted one by one + 5 batches of 100 "
      "(%d in the database), queue-only daemon, loopback, 1 client, %s\n\n",
      jobs, total,
      g_use_scene_file ? ("scene " + g_scene_file.name() + ", a new seed each").c_str()
                       : "one-particle scenes");
  std::printf("| %-44s | %8s | %8s | %8s | %8s | %8s |\n", "ms", "p50", "p90", "p99", "max",
              "mean");
  std::printf("|%s|----------|----------|----------|----------|----------|\n",
              std::string(46, '-').c_str());
  PrintRow("SubmitJob, first 1000", first_1000);
  PrintRow("SubmitJob, last 1000", last_1000);
  PrintRow("SubmitJob, all", Summarise(submit));
  PrintRow("SubmitJobs, 100 scenes", Summarise(batch));
  PrintRow("ListJobs, newest 100", Summarise(list_first));
  PrintRow("ListJobs, label filter (1 % of jobs)", Summarise(list_label));
  PrintRow("ListJobs, state=queued, 1000 per page", Summarise(list_state));
  PrintRow("ListJobs, all jobs in pages of 1000", Summarise(list_all));
  PrintRow("GetServerInfo (counts by state)", Summarise(info));
  PrintRow("web: GET / (the jobs page)", Summarise(web_page));
  PrintRow("web: /api/jobs, newest 50", Summarise(web_newest));
  PrintRow("web: /api/jobs, by particles, page 101", Summarise(web_sorted));
  PrintRow("web: /api/jobs, label filter, by time", Summarise(web_label));
  PrintRow("web: /api/jobs, state+owner, by labels, p51", Summarise(web_state));
  PrintRow("web: /api/facets", Summarise(web_facets));
  PrintRow("web: /api/jobs/N (a job)", Summarise(web_job));
  std::printf("\nwall %.1f s, steal %.2f s (of %.1f core-s), database %.1f MB, %s\n", wall_s,
              static_cast<double>(steal) / 100.0, wall_s * std::thread::hardware_concurrency(),
              static_cast<double>(fs::file_size(dir / "segfill.db")) / 1e6,
              ok ? "all calls ok" : "SOME CALLS FAILED");
  fs::remove_all(dir);
  return ok ? 0 : 1;
}
