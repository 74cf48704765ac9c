#include "chute_packing.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

#include "size_distribution.h"

namespace segfill {

PackingResult PackSpheres(const Vec3& lo, const Vec3& hi, std::vector<double> diameters,
                          std::mt19937_64& rng, int attempts_per_sphere) {
  PackingResult result;
  std::sort(diameters.begin(), diameters.end(), std::greater<>());
  if (diameters.empty()) return result;
  // cells about the size of the small spheres: each query touches few cells
  double cell = std::max(diameters[diameters.size() * 3 / 4], 1e-6);
  // a few spheres in a huge box: coarser cells, at most 8 per sphere (the
  // shipped chutes hold fewer than 2 cells per sphere, unaffected)
  const double box_cells = (hi - lo).prod() / (cell * cell * cell);
  const double max_cells = std::max(64.0, 8.0 * static_cast<double>(diameters.size()));
  if (box_cells > max_cells) cell *= std::cbrt(box_cells / max_cells) * 1.01;
  const Vec3 extent = hi - lo;
  int64_t dims[3];
  for (int a = 0; a < 3; ++a)
    dims[a] = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(extent[a] / cell)));
  std::vector<int32_t> head(static_cast<size_t>(dims[0] * dims[1] * dims[2]), -1);
  std::vector<int32_t> next_entry;
  std::vector<int32_t> entry_sphere;
  auto cell_range = [&](double c, double r, int a, int64_t* c0, int64_t* c1) {
    *c0 = std::clamp<int64_t>(static_cast<int64_t>(std::floor((c - r - lo[a]) / cell)), 0,
                              dims[a] - 1);
    *c1 = std::clamp<int64_t>(static_cast<int64_t>(std::floor((c + r - lo[a]) / cell)), 0,
                              dims[a] - 1);
  };
  auto for_cells = [&](const Vec3& p, double r, auto&& visit) {
    int64_t x0, x1, y0, y1, z0, z1;
    cell_range(p.x(), r, 0, &x0, &x1);
    cell_range(p.y(), r, 1, &y0, &y1);
    cell_range(p.z(), r, 2, &z0, &z1);
    for (int64_t z = z0; z <= z1; ++z)
      for (int64_t y = y0; y <= y1; ++y)
        for (int64_t x = x0; x <= x1; ++x) {
          if (!visit(static_cast<size_t>((z * dims[1] + y) * dims[0] + x))) return false;
        }
    return true;
  };

  double solid = 0.0;
  result.centres.reserve(diameters.size());
  for (size_t s = 0; s < diameters.size(); ++s) {
    const double d = diameters[s], r = 0.5 * d;
    bool placed = false;
    for (int attempt = 0; attempt < attempts_per_sphere && !placed; ++attempt) {
      Vec3 p;
      for (int a = 0; a < 3; ++a) p[a] = lo[a] + r + Uniform01(rng) * std::max(0.0, extent[a] - d);
      const bool free = for_cells(p, r, [&](size_t c) {
        for (int32_t e = head[c]; e >= 0; e = next_entry[static_cast<size_t>(e)]) {
          const auto other = static_cast<size_t>(entry_sphere[static_cast<size_t>(e)]);
          const double reach = r + 0.5 * result.diameters[other];
          if ((result.centres[other] - p).squaredNorm() < reach * reach) return false;
        }
        return true;
      });
      if (!free) continue;
      const auto index = static_cast<int32_t>(result.centres.size());
      result.centres.push_back(p);
      result.diameters.push_back(d);
      for_cells(p, r, [&](size_t c) {
        next_entry.push_back(head[c]);
        entry_sphere.push_back(index);
        head[c] = static_cast<int32_t>(next_entry.size() - 1);
        return true;
      });
      solid += std::numbers::pi / 6.0 * d * d * d;
      placed = true;
    }
    if (!placed) {
      result.error = "no free place for sphere " + std::to_string(s + 1) + " of " +
                     std::to_string(diameters.size()) + " (d = " + std::to_string(d) +
                     " m) after " + std::to_string(attempts_per_sphere) +
                     " attempts: the packing fraction is too high for random placement";
      break;
    }
  }
  result.packing_fraction = solid / (extent.x() * extent.y() * extent.z());
  return result;
}

}  // namespace segfill
