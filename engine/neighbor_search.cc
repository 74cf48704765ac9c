#include "neighbor_search.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace segfill {

namespace {

// One level of the grid: particles with diameters up to cell - skin.
struct GridLevel {
  double cell = 0.0;  // m
  std::array<int64_t, 3> dims{1, 1, 1};
  std::vector<int32_t> cell_start;  // size cells + 1
  std::vector<int32_t> members;     // particle indices, grouped by cell
  std::vector<int64_t> cell_of;     // cell index per member particle (by particle)

  int64_t Clamp(double coordinate, double origin, int axis) const {
    const auto c = static_cast<int64_t>(std::floor((coordinate - origin) / cell));
    return std::clamp<int64_t>(c, 0, dims[static_cast<size_t>(axis)] - 1);
  }
};

constexpr int64_t kMaxCellsPerLevel = int64_t{1} << 22;

// Resizes the history vectors of list to its pair and wall counts, zeroed.
void ZeroHistory(const HistoryKinds& kinds, ContactList* list) {
  list->tangential.assign(kinds.tangential ? list->partner.size() : 0, Vec3::Zero());
  list->rolling.assign(kinds.rolling ? list->partner.size() : 0, Vec3::Zero());
  list->wall_tangential.assign(kinds.tangential ? list->wall.size() : 0, Vec3::Zero());
  list->wall_rolling.assign(kinds.rolling ? list->wall.size() : 0, Vec3::Zero());
}

// Counting sort of (key, value) pairs into CSR rows, rows sorted by value.
void ToCsr(size_t rows, const std::vector<std::pair<int32_t, int32_t>>& entries,
           std::vector<int32_t>* row, std::vector<int32_t>* column) {
  row->assign(rows + 1, 0);
  for (const auto& [key, value] : entries) ++(*row)[static_cast<size_t>(key) + 1];
  for (size_t i = 0; i < rows; ++i) (*row)[i + 1] += (*row)[i];
  column->resize(entries.size());
  std::vector<int32_t> fill(row->begin(), row->end() - 1);
  for (const auto& [key, value] : entries)
    (*column)[static_cast<size_t>(fill[static_cast<size_t>(key)]++)] = value;
  for (size_t i = 0; i < rows; ++i) {
    std::sort(column->begin() + (*row)[i], column->begin() + (*row)[i + 1]);
  }
}

}  // namespace

void BuildContactList(const std::vector<Vec3>& x, const std::vector<double>& radius,
                      const std::vector<WallPlane>& walls, double skin, int threads,
                      const HistoryKinds& kinds, ContactList* list) {
  const size_t n = x.size();
  list->row.assign(n + 1, 0);
  list->partner.clear();
  list->wall_row.assign(n + 1, 0);
  list->wall.clear();
  if (n == 0) {
    list->degree.clear();
    list->partner_row.assign(1, 0);
    list->partner_pair.clear();
    ZeroHistory(kinds, list);
    return;
  }

  // bounding box and levels
  Vec3 lo = x[0], hi = x[0];
  double r_min = radius[0], r_max = radius[0];
  for (size_t i = 1; i < n; ++i) {
    lo = lo.cwiseMin(x[i]);
    hi = hi.cwiseMax(x[i]);
    r_min = std::min(r_min, radius[i]);
    r_max = std::max(r_max, radius[i]);
  }
  const int levels = 1 + static_cast<int>(std::floor(std::log2(r_max / r_min) + 1e-12));
  std::vector<int8_t> level_of(n);
  std::vector<double> level_r_max(static_cast<size_t>(levels), 0.0);
  std::vector<int64_t> level_count(static_cast<size_t>(levels), 0);
  for (size_t i = 0; i < n; ++i) {
    const int l =
        std::min(levels - 1, static_cast<int>(std::floor(std::log2(radius[i] / r_min) + 1e-12)));
    level_of[i] = static_cast<int8_t>(l);
    level_r_max[static_cast<size_t>(l)] = std::max(level_r_max[static_cast<size_t>(l)], radius[i]);
    ++level_count[static_cast<size_t>(l)];
  }

  const Vec3 extent = (hi - lo).cwiseMax(Vec3::Constant(1e-12));
  std::vector<GridLevel> grid(static_cast<size_t>(levels));
  for (int l = 0; l < levels; ++l) {
    GridLevel& g = grid[static_cast<size_t>(l)];
    const auto ul = static_cast<size_t>(l);
    if (level_count[ul] == 0) continue;
    g.cell = 2.0 * level_r_max[ul] + skin;
    // coarsen the grid when the particles span a huge box (a stray particle)
    const int64_t cap =
        std::min<int64_t>(kMaxCellsPerLevel, std::max<int64_t>(64, 8 * level_count[ul]));
    const double volume_cells = extent.x() * extent.y() * extent.z() / std::pow(g.cell, 3);
    if (volume_cells > static_cast<double>(cap))
      g.cell *= std::cbrt(volume_cells / static_cast<double>(cap)) * 1.01;
    for (int a = 0; a < 3; ++a) {
      g.dims[static_cast<size_t>(a)] =
          std::max<int64_t>(1, static_cast<int64_t>(std::ceil(extent[a] / g.cell)) + 1);
      g.dims[static_cast<size_t>(a)] =
          std::min<int64_t>(g.dims[static_cast<size_t>(a)], kMaxCellsPerLevel);
    }
    const int64_t cells = g.dims[0] * g.dims[1] * g.dims[2];
    g.cell_start.assign(static_cast<size_t>(cells) + 1, 0);
  }
  std::vector<int64_t> cell_of(n);
  for (size_t i = 0; i < n; ++i) {
    const GridLevel& g = grid[static_cast<size_t>(level_of[i])];
    const int64_t cx = g.Clamp(x[i].x(), lo.x(), 0), cy = g.Clamp(x[i].y(), lo.y(), 1),
                  cz = g.Clamp(x[i].z(), lo.z(), 2);
    cell_of[i] = (cz * g.dims[1] + cy) * g.dims[0] + cx;
  }
  for (size_t i = 0; i < n; ++i)
    ++grid[static_cast<size_t>(level_of[i])].cell_start[static_cast<size_t>(cell_of[i]) + 1];
  for (auto& g : grid) {
    for (size_t c = 1; c < g.cell_start.size(); ++c) g.cell_start[c] += g.cell_start[c - 1];
    g.members.resize(g.cell_start.empty() ? 0 : static_cast<size_t>(g.cell_start.back()));
  }
  {
    std::vector<std::vector<int32_t>> fill(static_cast<size_t>(levels));
    for (int l = 0; l < levels; ++l) {
      const auto& cs = grid[static_cast<size_t>(l)].cell_start;
      if (!cs.empty()) fill[static_cast<size_t>(l)].assign(cs.begin(), cs.end() - 1);
    }
    for (size_t i = 0; i < n; ++i) {
      auto& slot = fill[static_cast<size_t>(level_of[i])][static_cast<size_t>(cell_of[i])];
      grid[static_cast<size_t>(level_of[i])].members[static_cast<size_t>(slot++)] =
          static_cast<int32_t>(i);
    }
  }

  // query: each particle against its own level (j > i) and every coarser level
  auto for_each_candidate = [&](size_t i, auto&& emit) {
    const int own = level_of[i];
    for (int l = own; l < levels; ++l) {
      const GridLevel& g = grid[static_cast<size_t>(l)];
      if (g.members.empty()) continue;
      const int64_t cx = g.Clamp(x[i].x(), lo.x(), 0), cy = g.Clamp(x[i].y(), lo.y(), 1),
                    cz = g.Clamp(x[i].z(), lo.z(), 2);
      for (int64_t z = std::max<int64_t>(0, cz - 1); z <= std::min(g.dims[2] - 1, cz + 1); ++z) {
        for (int64_t y = std::max<int64_t>(0, cy - 1); y <= std::min(g.dims[1] - 1, cy + 1); ++y) {
          const int64_t base = (z * g.dims[1] + y) * g.dims[0];
          const int64_t c0 = base + std::max<int64_t>(0, cx - 1);
          const int64_t c1 = base + std::min(g.dims[0] - 1, cx + 1);
          for (int32_t m = g.cell_start[static_cast<size_t>(c0)];
               m < g.cell_start[static_cast<size_t>(c1) + 1]; ++m) {
            const auto j = static_cast<size_t>(g.members[static_cast<size_t>(m)]);
            if (l == own && j <= i) continue;
            const double reach = radius[i] + radius[j] + skin;
            if ((x[i] - x[j]).squaredNorm() < reach * reach) emit(j);
          }
        }
      }
    }
  };

  std::vector<int32_t> found_count(n + 1, 0);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (size_t i = 0; i < n; ++i) {
    int32_t count = 0;
    for_each_candidate(i, [&](size_t) { ++count; });
    found_count[i + 1] = count;
  }
  for (size_t i = 0; i < n; ++i) found_count[i + 1] += found_count[i];
  std::vector<std::pair<int32_t, int32_t>> found(static_cast<size_t>(found_count[n]));
#pragma omp parallel for schedule(static) num_threads(threads)
  for (size_t i = 0; i < n; ++i) {
    auto slot = static_cast<size_t>(found_count[i]);
    for_each_candidate(i, [&](size_t j) {
      found[slot++] = {static_cast<int32_t>(std::min(i, j)), static_cast<int32_t>(std::max(i, j))};
    });
  }
  ToCsr(n, found, &list->row, &list->partner);

  // transposed index: pairs by partner, ascending pair order
  std::vector<std::pair<int32_t, int32_t>> by_partner(list->partner.size());
  for (size_t k = 0; k < list->partner.size(); ++k)
    by_partner[k] = {list->partner[k], static_cast<int32_t>(k)};
  ToCsr(n, by_partner, &list->partner_row, &list->partner_pair);

  // wall candidates
  std::vector<std::pair<int32_t, int32_t>> wall_found;
  for (size_t i = 0; i < n; ++i) {
    for (size_t w = 0; w < walls.size(); ++w) {
      if (WallDistance(walls[w], x[i]) < radius[i] + skin) {
        wall_found.emplace_back(static_cast<int32_t>(i), static_cast<int32_t>(w));
      }
    }
  }
  ToCsr(n, wall_found, &list->wall_row, &list->wall);
  list->degree.resize(n);
  for (size_t i = 0; i < n; ++i) {
    list->degree[i] = (list->row[i + 1] - list->row[i]) +
                      (list->partner_row[i + 1] - list->partner_row[i]) +
                      (list->wall_row[i + 1] - list->wall_row[i]);
  }
  ZeroHistory(kinds, list);
}

namespace {
// Merges sorted rows of old and new lists, copying history where the key matches.
void CarryRows(const std::vector<int32_t>& old_row, const std::vector<int32_t>& old_key,
               const std::vector<Vec3>& old_a, const std::vector<Vec3>& old_b,
               const std::vector<int32_t>& new_row, const std::vector<int32_t>& new_key,
               std::vector<Vec3>* new_a, std::vector<Vec3>* new_b) {
  const size_t rows = std::min(old_row.size(), new_row.size());
  const bool copy_a = !new_a->empty() && !old_a.empty();
  const bool copy_b = !new_b->empty() && !old_b.empty();
  if (rows == 0 || (!copy_a && !copy_b)) return;
  for (size_t i = 0; i + 1 < rows; ++i) {
    int32_t o = old_row[i];
    for (int32_t k = new_row[i]; k < new_row[i + 1]; ++k) {
      while (o < old_row[i + 1] &&
             old_key[static_cast<size_t>(o)] < new_key[static_cast<size_t>(k)])
        ++o;
      if (o < old_row[i + 1] &&
          old_key[static_cast<size_t>(o)] == new_key[static_cast<size_t>(k)]) {
        if (copy_a) (*new_a)[static_cast<size_t>(k)] = old_a[static_cast<size_t>(o)];
        if (copy_b) (*new_b)[static_cast<size_t>(k)] = old_b[static_cast<size_t>(o)];
      }
    }
  }
}
}  // namespace

void CarryHistory(const ContactList& old_list, ContactList* new_list) {
  CarryRows(old_list.row, old_list.partner, old_list.tangential, old_list.rolling, new_list->row,
            new_list->partner, &new_list->tangential, &new_list->rolling);
  CarryRows(old_list.wall_row, old_list.wall, old_list.wall_tangential, old_list.wall_rolling,
            new_list->wall_row, new_list->wall, &new_list->wall_tangential,
            &new_list->wall_rolling);
}

std::vector<std::pair<int, int>> BruteForcePairs(const std::vector<Vec3>& x,
                                                 const std::vector<double>& radius, double skin) {
  std::vector<std::pair<int, int>> pairs;
  for (size_t i = 0; i < x.size(); ++i) {
    for (size_t j = i + 1; j < x.size(); ++j) {
      const double reach = radius[i] + radius[j] + skin;
      if ((x[i] - x[j]).squaredNorm() < reach * reach) {
        pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
      }
    }
  }
  return pairs;
}

}  // namespace segfill
