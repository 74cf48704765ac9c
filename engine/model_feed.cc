// The feed chute's part of CompileModel: its column of particles at t = 0.
#include "model_feed.h"

#include <algorithm>
#include <numbers>
#include <random>
#include <sstream>

#include "chute_packing.h"
#include "size_distribution.h"

namespace segfill {

namespace {

// The diameters' centres in the chute's middle, spaced up the column by
// solid volume in the order drawn (a packed column mixes the sizes over its
// height): what an estimate needs of a column without packing it.
PackingResult EvenColumn(const Vec3& lo, const Vec3& hi, const std::vector<double>& diameters) {
  PackingResult out;
  out.diameters = diameters;
  double total = 0.0;
  for (double d : out.diameters) total += d * d * d;
  const Vec3 middle = 0.5 * (lo + hi);
  double below = 0.0;
  out.centres.reserve(out.diameters.size());
  for (double d : out.diameters) {
    below += d * d * d;
    const double z = lo.z() + (hi.z() - lo.z()) * (total > 0.0 ? below / total : 0.0);
    out.centres.emplace_back(middle.x(), middle.y(), z);
  }
  const double box = (hi - lo).prod();
  out.packing_fraction = box > 0.0 ? std::numbers::pi / 6.0 * total / box : 0.0;
  return out;
}

}  // namespace

bool CompileFeeder(const v1::Chute& ch, int material, uint64_t seed, bool pack, Feeder* f,
                   std::vector<SceneIssue>* issues) {
  std::mt19937_64 rng(seed);
  const auto& sd = ch.size_distribution();
  const LogNormalSizes sizes{sd.geometric_mean(), sd.geometric_std(), sd.d_min(), sd.d_max()};
  const Vec3 lo(ch.x_offset(), 0.0, ch.exit_height());
  const Vec3 hi(ch.x_offset() + ch.width(), ch.depth(), ch.exit_height() + ch.height());
  const double box_volume = ch.width() * ch.depth() * ch.height();
  const std::vector<double> diameters =
      SampleDiameters(sizes, ch.packing_fraction() * box_volume, ch.particle_count(), rng);
  PackingResult packing =
      pack ? PackSpheres(lo, hi, diameters, rng) : EvenColumn(lo, hi, diameters);
  if (!packing.error.empty()) {
    std::ostringstream why;
    why << "cannot pack " << 100 * ch.packing_fraction() << " % at random: " << packing.error;
    issues->push_back({"chute.packing_fraction", why.str()});
    return false;
  }
  f->active = true;
  f->exit_height = ch.exit_height();
  f->feed_velocity = ch.feed_velocity();
  f->packing_fraction = packing.packing_fraction;
  f->x_min = lo.x();
  f->x_max = hi.x();
  f->y_max = hi.y();
  std::vector<size_t> order(packing.centres.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return packing.centres[a].z() < packing.centres[b].z();
  });
  f->column.reserve(order.size());
  f->release_time.reserve(order.size());
  for (size_t k : order) {
    InitialParticle p;
    p.position = packing.centres[k];
    p.velocity = Vec3(0.0, 0.0, -ch.feed_velocity());
    p.diameter = packing.diameters[k];
    p.material = material;
    f->column.push_back(p);
    f->release_time.push_back((p.position.z() - f->exit_height) / f->feed_velocity);
  }
  return true;
}

}  // namespace segfill
