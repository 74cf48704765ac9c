// The engine's yardstick: a settled bed of 20,000 spheres (diameters uniform
// in 4-8 mm, rho = 2650 kg/m^3, E = 4.9e7 Pa, nu = 0.23, e = 0.5, mu = 0.3,
// paper rolling friction, gravity) in a 0.1 x 0.1 m column with walls, run for
// 20,000 steps of 1e-5 s. Prints particle-steps per second and peak memory
// per particle. The bed is poured and settled once and cached as CSV.
//
//   bench_settled_bed [--threads N] [--steps S] [--particles N] [--bed FILE]
//                     [--rolling none|paper|epsd] [--friction MU]
// The last two switch effects for the cost-per-effect table (the bed is the
// same; only the measured run changes).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "chute_packing.h"
#include "model.h"
#include "output.h"
#include "scene_io.h"
#include "size_distribution.h"
#include "step.h"

namespace {

using segfill::Vec3;

segfill::v1::Scene BedScene(const std::string& rolling = "paper", double friction = 0.3) {
  segfill::v1::Scene scene;
  scene.set_name("settled-bed-benchmark");
  auto* m = scene.add_materials();
  m->set_name("grain");
  m->set_density(2650);
  m->set_youngs_modulus(4.9e7);
  m->set_poisson_ratio(0.23);
  m->set_alpha(rolling == "paper" ? 4e-6 : 0.0);
  m->set_epsd_rolling_friction(rolling == "epsd" ? 0.1 : 0.0);
  auto* p = scene.add_pairs();
  p->set_material_a("grain");
  p->set_material_b("grain");
  p->set_restitution(0.5);
  p->set_sliding_friction(friction);
  auto* wp = scene.add_wall_pairs();
  wp->set_particle_material("grain");
  wp->set_wall_material("grain");
  wp->set_restitution(0.5);
  wp->set_sliding_friction(friction);
  auto* wall = scene.add_walls();
  wall->set_material("grain");
  wall->mutable_box()->mutable_min();
  wall->mutable_box()->mutable_max()->set_x(0.1);
  wall->mutable_box()->mutable_max()->set_y(0.1);
  wall->mutable_box()->mutable_max()->set_z(2.0);
  wall->mutable_box()->set_open_top(true);
  scene.mutable_rolling()->set_model(rolling == "epsd"   ? segfill::v1::ROLLING_EPSD
                                     : rolling == "none" ? segfill::v1::ROLLING_NONE
                                                         : segfill::v1::ROLLING_PAPER);
  scene.mutable_rolling()->set_epsd_damping_ratio(0.3);
  scene.mutable_numerics()->set_time_step(1e-5);
  // the settled bed's deepest contacts overlap slightly more than 1 %
  scene.mutable_numerics()->set_max_initial_overlap(0.05);
  scene.mutable_numerics()->mutable_end()->set_max_time(1.0);
  return scene;
}

// Resident and peak resident memory, KiB (/proc/self/status VmRSS, VmHWM).
long StatusKib(const std::string& key) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind(key + ":", 0) == 0) return std::stol(line.substr(key.size() + 1));
  }
  return 0;
}

// Forgets the peak so far (Linux: writing 5 to clear_refs resets VmHWM).
void ResetPeakRss() { std::ofstream("/proc/self/clear_refs") << "5"; }

template <typename T>
double Bytes(const std::vector<T>& v) {
  return static_cast<double>(v.capacity() * sizeof(T));
}

// Bytes per particle held by the engine after the run, by owner.
void PrintMemoryBreakdown(const segfill::Model& model, segfill::State& state,
                          const segfill::Workspace& ws) {
  const double n = static_cast<double>(state.size());
  double particles = 0;
  state.ForEachParticleArray([&](const auto& array) { particles += Bytes(array); });
  const segfill::ContactList& c = state.contacts;
  const double contacts = Bytes(c.row) + Bytes(c.partner) + Bytes(c.tangential) + Bytes(c.rolling) +
                          Bytes(c.partner_row) + Bytes(c.partner_pair) + Bytes(c.wall_row) +
                          Bytes(c.wall) + Bytes(c.wall_tangential) + Bytes(c.wall_rolling) +
                          Bytes(c.degree);
  const double workspace = Bytes(ws.pair_records);
  const double scene = Bytes(model.particles) + Bytes(model.feeder.column);
  std::printf(
      "memory_bytes_per_particle particles %.0f contact_list %.0f pair_results %.0f "
      "initial_particles %.0f total %.0f\n",
      particles / n, contacts / n, workspace / n, scene / n,
      (particles + contacts + workspace + scene) / n);
}

bool Compile(const segfill::v1::Scene& scene, segfill::Model* model) {
  std::vector<segfill::SceneIssue> issues;
  if (!segfill::CompileModel(scene, ".", model, &issues)) {
    std::fprintf(stderr, "%s", segfill::FormatIssues(issues).c_str());
    return false;
  }
  return true;
}

// Pours n spheres into the column at random and lets them settle.
bool MakeBed(int n, const std::filesystem::path& file) {
  std::mt19937_64 rng(7);
  std::vector<double> d(static_cast<size_t>(n));
  for (double& di : d) di = 0.004 + 0.004 * segfill::Uniform01(rng);
  // column tall enough for about 30 % solid fraction
  double solid = 0;
  for (double di : d) solid += 3.14159265358979 / 6 * di * di * di;
  const double height = solid / 0.30 / 0.01;
  const auto packing = segfill::PackSpheres(Vec3(0, 0, 0), Vec3(0.1, 0.1, height), d, rng);
  if (!packing.error.empty()) {
    std::fprintf(stderr, "packing failed: %s\n", packing.error.c_str());
    return false;
  }
  segfill::v1::Scene scene = BedScene();
  for (size_t i = 0; i < packing.centres.size(); ++i) {
    auto* p = scene.add_particles();
    p->mutable_position()->set_x(packing.centres[i].x());
    p->mutable_position()->set_y(packing.centres[i].y());
    p->mutable_position()->set_z(packing.centres[i].z());
    p->set_diameter(packing.diameters[i]);
    p->set_material("grain");
  }
  segfill::Model model;
  if (!Compile(scene, &model)) return false;
  segfill::State state;
  segfill::Workspace ws;
  ws.threads = 2;
  segfill::InitializeState(model, &state, &ws);
  std::fprintf(stderr, "settling %d spheres from a %.2f m column...\n", n, height);
  // 0.6 s of simulated time: the pour lands and the bed comes to rest
  for (int step = 0; step < 60000; ++step) {
    if (auto error = segfill::Step(model, &state, &ws)) {
      std::fprintf(stderr, "settling failed: %s\n", error->message.c_str());
      return false;
    }
  }
  std::fprintf(stderr, "settled: mean kinetic energy %.3g J\n", segfill::MeanKineticEnergy(state));
  std::ofstream(file) << segfill::BedCsv(segfill::BedRecords(model, state));
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 1, steps = 20000, particles = 20000;
  std::string bed = "", rolling = "paper";
  double friction = 0.3;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--threads") threads = std::stoi(argv[i + 1]);
    if (flag == "--steps") steps = std::stoi(argv[i + 1]);
    if (flag == "--particles") particles = std::stoi(argv[i + 1]);
    if (flag == "--bed") bed = argv[i + 1];
    if (flag == "--rolling") rolling = argv[i + 1];
    if (flag == "--friction") friction = std::stod(argv[i + 1]);
  }
  if (bed.empty()) bed = "settled_bed_" + std::to_string(particles) + ".csv";
  if (!std::filesystem::exists(bed) && !MakeBed(particles, bed)) return 1;

  const long rss_before = StatusKib("VmRSS");
  segfill::v1::Scene scene = BedScene(rolling, friction);
  scene.set_particles_csv(std::filesystem::absolute(bed).string());
  segfill::Model model;
  if (!Compile(scene, &model)) return 1;
  segfill::State state;
  segfill::Workspace ws;
  ws.threads = threads;
  segfill::InitializeState(model, &state, &ws);
  // the peak of the run itself, not of reading the bed's CSV
  ResetPeakRss();
  const auto start = std::chrono::steady_clock::now();
  for (int step = 0; step < steps; ++step) {
    if (auto error = segfill::Step(model, &state, &ws)) {
      std::fprintf(stderr, "step %d failed: %s\n", step, error->message.c_str());
      return 1;
    }
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double n = static_cast<double>(state.size());
  const long rss = StatusKib("VmHWM");
  int64_t contacts = 0;
  for (size_t i = 0; i < state.size(); ++i) {
    for (int32_t k = state.contacts.row[i]; k < state.contacts.row[i + 1]; ++k) {
      const auto j = static_cast<size_t>(state.contacts.partner[static_cast<size_t>(k)]);
      contacts += (state.x[j] - state.x[i]).norm() < state.radius[i] + state.radius[j];
    }
  }
  std::printf(
      "rolling %s friction %g particles %.0f threads %d steps %d wall %.2f s particle_steps_per_s "
      "%.4g "
      "peak_rss_per_particle_bytes %.0f (engine share %.0f: run peak less the process before "
      "loading) candidate_pairs_per_particle %.2f "
      "contacts_per_particle %.2f rebuilds %lld mean_ke %.3g\n",
      rolling.c_str(), friction, n, threads, steps, wall, n * steps / wall,
      1024.0 * static_cast<double>(rss) / n, 1024.0 * static_cast<double>(rss - rss_before) / n,
      static_cast<double>(state.contacts.partner.size()) / n, static_cast<double>(contacts) / n,
      static_cast<long long>(state.neighbor_rebuilds), segfill::MeanKineticEnergy(state));
  PrintMemoryBreakdown(model, state, ws);
  return 0;
}
