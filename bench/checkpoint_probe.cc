// What a run's state costs per step: reads a scene and a checkpoint of it
// (segfilld run --checkpoint), prints the contact list's make-up (candidates
// and touching contacts per particle, by speed), then steps it and prints the
// rate. For finding where a filling's time goes at the state it reached.
//
//   checkpoint_probe SCENE.json CHECKPOINT [--steps N] [--threads T]
//                    [--scene-skins 1] [--skin S] [--sort-from N] [--split-by-count 1]
//                    [--any-engine 1] [--rebuilds N]
// From the first rebuild on, --skin S sets the scene's neighbour skin, m (the
// resting particles' skin), and --scene-skins 1 gives every particle half
// the scene's skin (no skins of their own: Workspace::particle_skins false);
// --sort-from N reorders the particles spatially at rebuilds from N particles
// on (Workspace::spatial_sort_min_particles); --split-by-count 1 has the
// force stage share its blocks out by their candidates, not by their timings;
// --any-engine 1 takes a checkpoint another engine version wrote (of this
// checkpoint format), so that two binaries can be timed on the same state;
// --rebuilds N then times N neighbour-list rebuilds alone, each on a copy of
// the state the steps reached.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "checkpoint.h"
#include "chunk_plan.h"
#include "model.h"
#include "scene_io.h"
#include "step.h"

namespace {

using segfill::State;

// Upper ends of the speed bands the make-up is given for, m/s.
constexpr double kSpeedBands[] = {0.01, 0.1, 0.5, 1.0, 2.0, 1e9};

// The band of particle i's speed.
size_t SpeedBand(const State& s, size_t i) {
  const double speed = s.v[i].norm();
  const auto* band = std::find_if(std::begin(kSpeedBands), std::end(kSpeedBands),
                                  [&](double top) { return speed < top; });
  return static_cast<size_t>(band - std::begin(kSpeedBands));
}

// The contact list's make-up, by the particle's speed band.
void PrintMakeUp(const State& s) {
  const segfill::ContactList& cl = s.contacts;
  const size_t n = std::min(s.size(), cl.row.empty() ? size_t{0} : cl.row.size() - 1);
  constexpr size_t kBands = std::size(kSpeedBands);
  std::vector<double> particles(kBands), candidates(kBands), touching(kBands), skins(kBands),
      walls(kBands);
  for (size_t i = 0; i < n; ++i) {
    const size_t band = SpeedBand(s, i);
    particles[band] += 1;
    skins[band] += s.half_skin[i];
    for (int32_t k = cl.row[i]; k < cl.row[i + 1]; ++k) {
      const auto j = static_cast<size_t>(cl.partner[static_cast<size_t>(k)]);
      const double reach = s.radius[i] + s.radius[j];
      // a pair counts for both of its particles
      for (size_t p : {i, j}) {
        const size_t b = SpeedBand(s, p);
        candidates[b] += 1;
        touching[b] += (s.x[j] - s.x[i]).squaredNorm() < reach * reach ? 1 : 0;
      }
    }
    walls[band] += cl.wall_row[i + 1] - cl.wall_row[i];
  }
  std::printf("particles %zu listed %zu, pair candidates %zu, wall candidates %zu\n", s.size(), n,
              cl.partner.size(), cl.wall.size());
  std::printf("%10s %9s %12s %12s %12s %14s\n", "speed<", "particles", "cand/part", "touch/part",
              "walls/part", "half skin mm");
  for (size_t b = 0; b < kBands; ++b) {
    if (particles[b] == 0) continue;
    std::printf("%10.2g %9.0f %12.2f %12.2f %12.2f %14.3f\n", kSpeedBands[b], particles[b],
                candidates[b] / particles[b], touching[b] / particles[b], walls[b] / particles[b],
                1e3 * skins[b] / particles[b]);
  }
}

// The force stage's blocks as the last step timed them (smoothed seconds
// per block): how the cost lies over them, and the threads' shares of it as
// ThreadBlocks splits it (the largest share against an even split).
void PrintBlockCosts(const segfill::Workspace& ws, int threads) {
  const std::vector<double>& seconds = ws.block_seconds;
  if (seconds.empty()) return;
  double total = 0.0, largest = 0.0;
  for (double b : seconds) total += b, largest = std::max(largest, b);
  std::vector<double> before(seconds.size() + 1, 0.0);
  for (size_t b = 0; b < seconds.size(); ++b) before[b + 1] = before[b] + seconds[b];
  double largest_share = 0.0;
  for (int t = 0; t < threads; ++t) {
    const auto [first, last] = segfill::detail::ThreadBlocks(before, t, threads);
    largest_share = std::max(largest_share, before[last] - before[first]);
  }
  std::printf(
      "force-stage blocks %zu, %.1f us per step (largest block %.1f us); largest thread "
      "share %.1f us against an even %.1f us\n",
      seconds.size(), 1e6 * total, 1e6 * largest, 1e6 * largest_share, 1e6 * total / threads);
  std::printf("us per block:");
  for (double b : seconds) std::printf(" %.1f", 1e6 * b);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: checkpoint_probe SCENE.json CHECKPOINT [--steps N] [--threads T]"
                 " [--scene-skins 1] [--skin S] [--sort-from N] [--split-by-count 1]"
                 " [--any-engine 1] [--rebuilds N]\n");
    return 2;
  }
  int steps = 200, threads = 1, rebuilds = 0;
  bool scene_skins = false;
  double skin = 0.0;  // m, 0: the scene's
  size_t sort_from = segfill::kSpatialSortMinParticles;
  bool split_by_count = false;
  auto engine_check = segfill::EngineCheck::kSameEngine;
  for (int a = 3; a + 1 < argc; a += 2) {
    const std::string flag = argv[a];
    if (flag == "--steps")
      steps = std::stoi(argv[a + 1]);
    else if (flag == "--threads")
      threads = std::stoi(argv[a + 1]);
    else if (flag == "--scene-skins")
      scene_skins = std::stoi(argv[a + 1]) != 0;
    else if (flag == "--skin")
      skin = std::stod(argv[a + 1]);
    else if (flag == "--sort-from")
      sort_from = std::stoul(argv[a + 1]);
    else if (flag == "--split-by-count")
      split_by_count = std::stoi(argv[a + 1]) != 0;
    else if (flag == "--rebuilds")
      rebuilds = std::stoi(argv[a + 1]);
    else if (flag == "--any-engine")
      engine_check = std::stoi(argv[a + 1]) != 0 ? segfill::EngineCheck::kAnyOfThisFormat
                                                 : segfill::EngineCheck::kSameEngine;
    else {
      std::fprintf(stderr, "unknown option %s\n", flag.c_str());
      return 2;
    }
  }
  segfill::v1::Scene scene;
  std::string error;
  if (!segfill::LoadSceneFile(argv[1], &scene, &error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 1;
  }
  segfill::Model model;
  std::vector<segfill::SceneIssue> issues;
  if (!segfill::CompileModel(segfill::NormalizeScene(scene), ".", &model, &issues)) {
    std::fprintf(stderr, "the scene does not compile\n");
    return 1;
  }
  State state;
  if (!segfill::ReadCheckpoint(argv[2], model, &state, &error, nullptr, engine_check)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 1;
  }
  if (skin > 0.0) model.numerics.neighbor_skin = skin;
  std::printf("t = %.4f s, step %lld, dt = %.3g s, skin %.3g m\n", state.time,
              static_cast<long long>(state.step), model.numerics.time_step,
              model.numerics.neighbor_skin);
  PrintMakeUp(state);
  segfill::Workspace ws;
  ws.threads = threads;
  ws.particle_skins = !scene_skins;
  ws.spatial_sort_min_particles = sort_from;
  const int64_t rebuilds_before = state.neighbor_rebuilds;
  const double particle_steps_before = state.particle_steps;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) {
    // untimed, the force stage splits its blocks by their candidates
    if (split_by_count) ws.block_seconds.clear();
    if (auto bad = segfill::Step(model, &state, &ws)) {
      std::fprintf(stderr, "step failed: %s\n", bad->message.c_str());
      return 1;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double particle_steps = state.particle_steps - particle_steps_before;
  std::printf(
      "%d steps in %.3f s: %.0f steps/s, %.3g particle-steps/s, %lld rebuilds, %lld drifts in "
      "the force stage, %lld blocks taken from another thread\n",
      steps, seconds, steps / seconds, particle_steps / seconds,
      static_cast<long long>(state.neighbor_rebuilds - rebuilds_before),
      static_cast<long long>(ws.drifts_in_force_stage),
      static_cast<long long>(ws.blocks_taken_from_others));
  PrintBlockCosts(ws, threads);
  PrintMakeUp(state);
  if (rebuilds > 0) {
    double rebuild_seconds = 0.0;
    for (int k = 0; k < rebuilds; ++k) {
      State copy = state;
      const auto begin = std::chrono::steady_clock::now();
      segfill::RebuildContacts(model, &copy, ws);
      rebuild_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    }
    std::printf("%d rebuilds alone: %.1f us each\n", rebuilds, 1e6 * rebuild_seconds / rebuilds);
  }
  return 0;
}
