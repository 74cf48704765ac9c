// The engine's yardstick: a settled bed of 20,000 spheres (diameters uniform
// in 4-8 mm, rho = 2650 kg/m^3, E = 4.9e7 Pa, nu = 0.23, e = 0.5, mu = 0.3,
// paper rolling friction, gravity) in a 0.1 x 0.1 m column with walls, run for
// 20,000 steps of 1e-5 s. Prints particle-steps per second and peak memory
// per particle. The bed is poured and settled once and cached as CSV.
//
//   bench_settled_bed [--threads N] [--steps S] [--particles N] [--bed FILE]
//                     [--rolling none|paper|epsd] [--friction MU]
//                     [--energy-balance 0|1] [--explicit-impacts 0|1]
// The last four switch effects for the cost-per-effect table (the bed is the
// same; only the measured run changes); --energy-balance 0 runs without the
// energy ledger (output.energy_balance false; echoed as energy_balance);
// --explicit-impacts 1 without sub-cycled impacts (numerics.explicit_impacts).
//
// Other beds, for the scaling curves (bench/scaling/):
//   --tiles NX NY --crop F   a bed built from the cached settled bed (--bed, or
//                            settled_bed_PARTICLES.csv): NX x NY mirrored copies
//                            side by side (a copy is reflected across each seam,
//                            so a seam looks to its particles like the wall it
//                            replaced), then only the particles lying wholly in
//                            the sub-rectangle F * (NX W x NY W) at the origin;
//                            the walls enclose that rectangle. Written to
//                            <bed>_tNXxNY_cF.csv and measured.
//   --dmax D --width W       pour and settle a new bed: diameters uniform in
//                            [4 mm, D], column W x W (defaults 8 mm, 0.1 m);
//   --settle-steps S         settling steps of 1e-5 s (default 60,000)
//   --write-bed FILE         write the bed as it is after the measured run
//   --label TEXT             a tag echoed on the result line
//   --kernel ISA             the contact kernel's variant: baseline, avx2 or
//                            avx512 (default: the widest the CPU runs; echoed
//                            as kernel on the result line)
//   --skin S                 neighbour skin of the measured run, m (default
//                            0.2 d_min = 0.8 mm); the run also times 20 rebuilds of the
//                            loaded bed's contact list (rebuild_ms)
//   --prefetch-min-mib M     the force stage prefetches partners from M MiB of
//                            its arrays on (Workspace::prefetch_min_bytes;
//                            default kPrefetchMinBytes, 8; 0 always, a huge M never)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "chute_packing.h"
#include "contact_batch.h"
#include "model.h"
#include "neighbor_search.h"
#include "output.h"
#include "scene_io.h"
#include "size_distribution.h"
#include "step.h"

namespace {

using segfill::Vec3;

constexpr double kBaseWidth = 0.1;  // m, the yardstick's column
constexpr double kDMin = 0.004;     // m

segfill::v1::Scene BedScene(const std::string& rolling = "paper", double friction = 0.3,
                            double width_x = kBaseWidth, double width_y = kBaseWidth) {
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
  wall->mutable_box()->mutable_max()->set_x(width_x);
  wall->mutable_box()->mutable_max()->set_y(width_y);
  wall->mutable_box()->mutable_max()->set_z(2.0);
  wall->mutable_box()->set_open_top(true);
  scene.mutable_rolling()->set_model(rolling == "epsd"   ? segfill::v1::ROLLING_EPSD
                                     : rolling == "none" ? segfill::v1::ROLLING_NONE
                                                         : segfill::v1::ROLLING_PAPER);
  scene.mutable_rolling()->set_epsd_damping_ratio(0.3);
  scene.mutable_numerics()->set_time_step(1e-5);
  // the yardstick's skin, 0.2 d_min, whatever the engine's default (which
  // widens it for the free-fall speed of a filling: engine/neighbor_search.h)
  scene.mutable_numerics()->set_neighbor_skin(0.2 * kDMin);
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
void PrintMemoryBreakdown(const segfill::Model& model, segfill::State& state) {
  const double n = static_cast<double>(state.size());
  double particles = 0;
  state.ForEachParticleArray([&](const auto& array) { particles += Bytes(array); });
  const segfill::ContactList& c = state.contacts;
  double contacts = 0;
  segfill::ForEachListArray(c, [&](const auto& array) { contacts += Bytes(array); });
  const double records =
      Bytes(c.ledger_records) + Bytes(c.wall_ledger_records) + Bytes(c.share_records);
  const double scene = Bytes(model.particles) + Bytes(model.feeder.column);
  std::printf(
      "memory_bytes_per_particle particles %.0f contact_list %.0f pair_results %.0f "
      "initial_particles %.0f total %.0f\n",
      particles / n, contacts / n, records / n, scene / n,
      (particles + contacts + records + scene) / n);
}

bool Compile(const segfill::v1::Scene& scene, segfill::Model* model) {
  std::vector<segfill::SceneIssue> issues;
  if (!segfill::CompileModel(scene, ".", model, &issues)) {
    std::fprintf(stderr, "%s", segfill::FormatIssues(issues).c_str());
    return false;
  }
  return true;
}

// Pours n spheres (diameters uniform in [4 mm, d_max]) into a width x width
// column at random and lets them settle for settle_steps steps.
bool MakeBed(int n, double d_max, double width, int settle_steps, int threads,
             const std::filesystem::path& file) {
  std::mt19937_64 rng(7);
  std::vector<double> d(static_cast<size_t>(n));
  for (double& di : d) di = kDMin + (d_max - kDMin) * segfill::Uniform01(rng);
  // column tall enough for about 30 % solid fraction
  double solid = 0;
  for (double di : d) solid += 3.14159265358979 / 6 * di * di * di;
  const double height = solid / 0.30 / (width * width);
  const auto packing = segfill::PackSpheres(Vec3(0, 0, 0), Vec3(width, width, height), d, rng);
  if (!packing.error.empty()) {
    std::fprintf(stderr, "packing failed: %s\n", packing.error.c_str());
    return false;
  }
  segfill::v1::Scene scene = BedScene("paper", 0.3, width, width);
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
  ws.threads = threads;
  segfill::InitializeState(model, &state, &ws);
  std::fprintf(stderr, "settling %d spheres (%.0f-%.0f mm) from a %.3f x %.3f x %.2f m column...\n",
               n, kDMin * 1e3, d_max * 1e3, width, width, height);
  // 0.6 s of simulated time by default: the pour lands and the bed comes to rest
  for (int step = 0; step < settle_steps; ++step) {
    if (auto error = segfill::Step(model, &state, &ws)) {
      std::fprintf(stderr, "settling failed: %s\n", error->message.c_str());
      return false;
    }
  }
  std::fprintf(stderr, "settled: mean kinetic energy %.3g J\n", segfill::MeanKineticEnergy(state));
  std::ofstream(file) << segfill::BedCsv(segfill::BedRecords(model, state));
  return true;
}

// One row of a bed CSV (output.h BedCsv: id,x,y,z,vx,vy,vz,wx,wy,wz,d,material).
struct Row {
  double v[10];  // x y z vx vy vz wx wy wz d
  std::string material;
};

std::vector<Row> ReadBed(const std::string& file) {
  std::vector<Row> rows;
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string field;
    std::getline(ss, field, ',');  // id
    Row r;
    for (double& x : r.v) {
      std::getline(ss, field, ',');
      x = std::stod(field);
    }
    std::getline(ss, r.material);
    rows.push_back(r);
  }
  return rows;
}

// nx x ny mirrored copies of a bed in a base x base column, cropped to the
// particles wholly inside [0, fx] x [0, fy]. Mirroring across the seam x = k W
// maps x to 2 k W - x, v_x to -v_x and the angular velocity (a pseudovector)
// to (w_x, -w_y, -w_z); likewise in y.
std::vector<Row> TileBed(const std::vector<Row>& bed, double base, int nx, int ny, double fx,
                         double fy) {
  std::vector<Row> out;
  for (int ix = 0; ix < nx; ++ix) {
    for (int iy = 0; iy < ny; ++iy) {
      for (const Row& r0 : bed) {
        Row r = r0;
        if (ix % 2 == 1) {
          r.v[0] = base - r.v[0], r.v[3] = -r.v[3], r.v[7] = -r.v[7], r.v[8] = -r.v[8];
        }
        if (iy % 2 == 1) {
          r.v[1] = base - r.v[1], r.v[4] = -r.v[4], r.v[6] = -r.v[6], r.v[8] = -r.v[8];
        }
        r.v[0] += ix * base, r.v[1] += iy * base;
        const double radius = 0.5 * r.v[9];
        // a settled bed presses into its walls (overlaps up to ~1.4 % of d), so
        // an uncropped axis keeps every particle
        const bool in_x = fx >= nx * base || r.v[0] + radius <= fx;
        const bool in_y = fy >= ny * base || r.v[1] + radius <= fy;
        if (in_x && in_y) out.push_back(r);
      }
    }
  }
  return out;
}

void WriteBed(const std::vector<Row>& rows, const std::string& file) {
  std::ofstream out(file);
  out << "id,x,y,z,vx,vy,vz,wx,wy,wz,d,material\n";
  char buf[64];
  for (size_t i = 0; i < rows.size(); ++i) {
    out << i;
    for (double x : rows[i].v) {
      std::snprintf(buf, sizeof buf, ",%.17g", x);
      out << buf;
    }
    out << ',' << rows[i].material << '\n';
  }
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 1, steps = 20000, particles = 20000, tiles_x = 1, tiles_y = 1, settle_steps = 60000;
  std::string bed = "", rolling = "paper", write_bed = "", label = "-", kernel = "";
  double friction = 0.3, crop = 1.0, d_max = 0.008, width = kBaseWidth, skin = 0.0;
  double prefetch_min_mib = static_cast<double>(segfill::kPrefetchMinBytes) / (1 << 20);
  bool derived = false, energy_balance = true, drift_in_force_stage = true;
  bool explicit_impacts = false;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--threads") threads = std::stoi(argv[i + 1]);
    if (flag == "--steps") steps = std::stoi(argv[i + 1]);
    if (flag == "--particles") particles = std::stoi(argv[i + 1]);
    if (flag == "--bed") bed = argv[i + 1];
    if (flag == "--rolling") rolling = argv[i + 1];
    if (flag == "--friction") friction = std::stod(argv[i + 1]);
    if (flag == "--tiles" && i + 2 < argc) {
      tiles_x = std::stoi(argv[i + 1]), tiles_y = std::stoi(argv[i + 2]), derived = true;
      ++i;
    }
    if (flag == "--crop") crop = std::stod(argv[i + 1]), derived = true;
    if (flag == "--dmax") d_max = std::stod(argv[i + 1]);
    if (flag == "--width") width = std::stod(argv[i + 1]);
    if (flag == "--settle-steps") settle_steps = std::stoi(argv[i + 1]);
    if (flag == "--write-bed") write_bed = argv[i + 1];
    if (flag == "--label") label = argv[i + 1];
    if (flag == "--skin") skin = std::stod(argv[i + 1]);
    if (flag == "--kernel") kernel = argv[i + 1];
    if (flag == "--energy-balance") energy_balance = std::string(argv[i + 1]) != "0";
    if (flag == "--explicit-impacts") explicit_impacts = std::string(argv[i + 1]) != "0";
    if (flag == "--prefetch-min-mib") prefetch_min_mib = std::stod(argv[i + 1]);
    // 0: the kick and drift always in a pass of their own (Workspace::fuse_drift)
    if (flag == "--drift-in-force-stage") drift_in_force_stage = std::string(argv[i + 1]) != "0";
  }
  const std::pair<std::string, segfill::KernelIsa> kernels[] = {
      {"baseline", segfill::KernelIsa::kBaseline},
      {"avx2", segfill::KernelIsa::kAvx2},
      {"avx512", segfill::KernelIsa::kAvx512}};
  if (!kernel.empty()) {
    const auto chosen = std::find_if(std::begin(kernels), std::end(kernels),
                                     [&](const auto& k) { return k.first == kernel; });
    if (chosen == std::end(kernels)) {
      std::string names;
      for (const auto& [name, isa] : kernels) names += (names.empty() ? "" : ", ") + name;
      std::fprintf(stderr, "--kernel %s: not one of %s\n", kernel.c_str(), names.c_str());
      return 2;
    }
    if (!segfill::UseKernelIsa(chosen->second)) {
      std::fprintf(stderr, "--kernel %s: this CPU does not run it\n", kernel.c_str());
      return 2;
    }
  }
  const char* kernel_used = "";
  for (const auto& [name, isa] : kernels)
    if (isa == segfill::ActiveKernelIsa()) kernel_used = name.c_str();
  if (bed.empty()) {
    bed = "settled_bed_" + std::to_string(particles);
    if (d_max != 0.008 || width != kBaseWidth) {
      char tag[64];
      std::snprintf(tag, sizeof tag, "_d%.0fmm_w%.0fmm", d_max * 1e3, width * 1e3);
      bed += tag;
    }
    bed += ".csv";
  }
  if (!std::filesystem::exists(bed) &&
      !MakeBed(particles, d_max, width, settle_steps, std::max(threads, 1), bed))
    return 1;
  double width_x = width, width_y = width;
  if (derived) {
    width_x = crop * tiles_x * width, width_y = crop * tiles_y * width;
    const std::vector<Row> rows = TileBed(ReadBed(bed), width, tiles_x, tiles_y, width_x, width_y);
    char tag[64];
    std::snprintf(tag, sizeof tag, "_t%dx%d_c%.4g.csv", tiles_x, tiles_y, crop);
    bed = std::filesystem::path(bed).replace_extension("").string() + tag;
    WriteBed(rows, bed);
  }

  const long rss_before = StatusKib("VmRSS");
  segfill::v1::Scene scene = BedScene(rolling, friction, width_x, width_y);
  scene.set_particles_csv(std::filesystem::absolute(bed).string());
  if (skin > 0.0) scene.mutable_numerics()->set_neighbor_skin(skin);
  scene.mutable_output()->set_energy_balance(energy_balance);
  scene.mutable_numerics()->set_explicit_impacts(explicit_impacts);
  segfill::Model model;
  if (!Compile(scene, &model)) return 1;
  segfill::State state;
  segfill::Workspace ws;
  ws.threads = threads;
  ws.prefetch_min_bytes = static_cast<size_t>(prefetch_min_mib * (1 << 20));
  ws.fuse_drift = drift_in_force_stage;
  segfill::InitializeState(model, &state, &ws);
  // what one rebuild of the contact list costs (search, history carried,
  // renumbering), ms: a filling's falling stream triggers one every few steps
  constexpr int kTimedRebuilds = 20;
  const auto rebuild_start = std::chrono::steady_clock::now();
  for (int r = 0; r < kTimedRebuilds; ++r) segfill::RebuildContacts(model, &state, ws);
  state.neighbor_rebuilds = 0;
  const double rebuild_ms =
      1e3 / kTimedRebuilds *
      std::chrono::duration<double>(std::chrono::steady_clock::now() - rebuild_start).count();
  // the peak of the run itself, not of reading the bed's CSV
  ResetPeakRss();
  const int64_t taken_before = ws.blocks_taken_from_others;
  const int64_t fused_before = ws.drifts_in_force_stage;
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
  int64_t contacts = 0, wall_contacts = 0;
  double d_lo = 1e9, d_hi = 0;
  for (size_t i = 0; i < state.size(); ++i) {
    d_lo = std::min(d_lo, 2 * state.radius[i]), d_hi = std::max(d_hi, 2 * state.radius[i]);
    for (int32_t k = state.contacts.wall_row[i]; k < state.contacts.wall_row[i + 1]; ++k) {
      const auto& w = model.walls[static_cast<size_t>(state.contacts.wall[static_cast<size_t>(k)])];
      wall_contacts += segfill::WallDistance(w, state.x[i]) < state.radius[i];
    }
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
      "contacts_per_particle %.2f rebuilds %lld mean_ke %.3g wall_contacts_per_particle %.3f "
      "ns_per_particle_step %.2f ns_per_contact_step %.2f box %.4f %.4f d_mm %.2f %.2f skin_m %.4g "
      "rebuild_ms %.3f kernel %s energy_balance %d blocks_taken_per_step %.2f "
      "drift_in_force_stage_share %.3f label %s\n",
      rolling.c_str(), friction, n, threads, steps, wall, n * steps / wall,
      1024.0 * static_cast<double>(rss) / n, 1024.0 * static_cast<double>(rss - rss_before) / n,
      static_cast<double>(state.contacts.partner.size()) / n, static_cast<double>(contacts) / n,
      static_cast<long long>(state.neighbor_rebuilds), segfill::MeanKineticEnergy(state),
      static_cast<double>(wall_contacts) / n, 1e9 * wall / (n * steps),
      1e9 * wall / (static_cast<double>(contacts) * steps), width_x, width_y, d_lo * 1e3,
      d_hi * 1e3, model.numerics.neighbor_skin, rebuild_ms, kernel_used, energy_balance ? 1 : 0,
      static_cast<double>(ws.blocks_taken_from_others - taken_before) / steps,
      static_cast<double>(ws.drifts_in_force_stage - fused_before) / steps, label.c_str());
  if (!write_bed.empty())
    std::ofstream(write_bed) << segfill::BedCsv(segfill::BedRecords(model, state));
  PrintMemoryBreakdown(model, state);
  return 0;
}
