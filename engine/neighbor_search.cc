#include "neighbor_search.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "refill.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace segfill {

namespace {

// One level of the grid: particles with reaches (radius plus half skin) up
// to cell / 2.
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
  AssignForRefill(&list->tangential, kinds.tangential ? list->partner.size() : 0, Vec3::Zero());
  AssignForRefill(&list->rolling, kinds.rolling ? list->partner.size() : 0, Vec3::Zero());
  AssignForRefill(&list->wall_tangential, kinds.tangential ? list->wall.size() : 0, Vec3::Zero());
  AssignForRefill(&list->wall_rolling, kinds.rolling ? list->wall.size() : 0, Vec3::Zero());
  AssignForRefill(&list->impact, kinds.impact ? list->partner.size() : 0, ImpactCycle{});
  AssignForRefill(&list->wall_impact, kinds.impact ? list->wall.size() : 0, ImpactCycle{});
}

// This thread's contiguous share [begin, end) of n items in the enclosing
// parallel region (all of them outside one).
struct Share {
  size_t thread = 0, team = 1, begin = 0, end = 0;
};
Share ThisThreadsShare(size_t n) {
  Share share;
#ifdef _OPENMP
  share.thread = static_cast<size_t>(omp_get_thread_num());
  share.team = static_cast<size_t>(omp_get_num_threads());
#endif
  share.begin = n * share.thread / share.team;
  share.end = n * (share.thread + 1) / share.team;
  return share;
}

// CSR rows of what for_each(i, emit) emits for each of n rows, each row
// sorted. One query per row: each thread runs its contiguous share of rows
// into its own buffer, then copies it to its place after the prefix sum (a
// count pass and a fill pass would run every distance check twice: the
// rebuild is most of a filling's cost when the falling stream triggers it
// every few steps). Each buffer is the thread's own local: vectors side by
// side in one shared array would share a cache line that every push_back
// writes (on the paper filling's 11,000-particle state two threads built
// the rows 1.2x as fast as one so). The result does not depend on the
// thread count. row has n + 1 entries (row[0] = 0 on entry).
template <typename ForEach>
void FillRows(size_t n, int threads, const ForEach& for_each, std::vector<int32_t>* row,
              std::vector<int32_t>* column) {
#pragma omp parallel num_threads(threads)
  {
    const Share share = ThisThreadsShare(n);
    std::vector<int32_t> mine;
    mine.reserve(4 * (share.end - share.begin));  // a few candidates per row; grows if more
    for (size_t i = share.begin; i < share.end; ++i) {
      const size_t start = mine.size();
      for_each(i, [&](size_t j) { mine.push_back(static_cast<int32_t>(j)); });
      std::sort(mine.begin() + static_cast<std::ptrdiff_t>(start), mine.end());
      (*row)[i + 1] = static_cast<int32_t>(mine.size() - start);
    }
#pragma omp barrier
#pragma omp single
    {
      for (size_t i = 0; i < n; ++i) (*row)[i + 1] += (*row)[i];
      ResizeForRefill(column, static_cast<size_t>((*row)[n]));
    }
    if (share.begin < share.end)
      std::copy(mine.begin(), mine.end(), column->begin() + (*row)[share.begin]);
  }
}

// Moves each pair of the half list to the row of its lower-index particle
// (rows sorted), so that a particle's pairs are all listed by itself or by
// particles before it: with the particles ordered by cell the gather reads a
// particle's pairs as partner from rows it has just passed, still in cache.
// partner_row and partner_pair serve as the scratch; the caller rebuilds
// them.
void ListUnderTheLowerIndex(int threads, ContactList* list) {
  const size_t n = list->row.size() - 1;
  std::vector<int32_t>& row = list->row;
  std::vector<int32_t>& start = list->partner_row;  // of each new row, then its end
  std::vector<int32_t>& moved = list->partner_pair;
  AssignForRefill(&start, n + 1, 0);
  for (size_t a = 0; a < n; ++a) {
    for (int32_t k = row[a]; k < row[a + 1]; ++k)
      ++start[std::min(a, static_cast<size_t>(list->partner[static_cast<size_t>(k)])) + 1];
  }
  for (size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  ResizeForRefill(&moved, list->partner.size());
  for (size_t a = 0; a < n; ++a) {
    for (int32_t k = row[a]; k < row[a + 1]; ++k) {
      const auto b = static_cast<size_t>(list->partner[static_cast<size_t>(k)]);
      moved[static_cast<size_t>(start[std::min(a, b)]++)] = static_cast<int32_t>(std::max(a, b));
    }
  }
  // start[i] is now where row i ends
  row[0] = 0;
  for (size_t i = 0; i < n; ++i) row[i + 1] = start[i];
#pragma omp parallel for schedule(static) num_threads(threads)
  for (size_t i = 0; i < n; ++i) std::sort(moved.begin() + row[i], moved.begin() + row[i + 1]);
  std::copy(moved.begin(), moved.end(), list->partner.begin());  // each keeps its storage
}

}  // namespace

void BuildContactList(const std::vector<Vec3>& x, const std::vector<double>& radius,
                      const std::vector<WallPlane>& walls, double skin, int threads,
                      const HistoryKinds& kinds, ContactList* list) {
  BuildContactList(x, radius, std::vector<double>(x.size(), 0.5 * skin), walls, threads, kinds,
                   list);
}

void BuildContactList(const std::vector<Vec3>& x, const std::vector<double>& radius,
                      const std::vector<double>& half_skin, const std::vector<WallPlane>& walls,
                      int threads, const HistoryKinds& kinds, ContactList* list) {
  const size_t n = x.size();
  AssignForRefill(&list->row, n + 1, 0);
  list->partner.clear();
  AssignForRefill(&list->wall_row, n + 1, 0);
  list->wall.clear();
  if (n == 0) {
    list->owner.clear();
    list->degree.clear();
    list->partner_row.assign(1, 0);
    list->partner_pair.clear();
    ZeroHistory(kinds, list);
    return;
  }

  // each particle's reach (m): a pair is a candidate within the sum of theirs
  std::vector<double> reach(n);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (size_t i = 0; i < n; ++i) reach[i] = radius[i] + half_skin[i];

  // bounding box and levels
  Vec3 lo = x[0], hi = x[0];
  double reach_min = reach[0], reach_max = reach[0];
  for (size_t i = 1; i < n; ++i) {
    lo = lo.cwiseMin(x[i]);
    hi = hi.cwiseMax(x[i]);
    reach_min = std::min(reach_min, reach[i]);
    reach_max = std::max(reach_max, reach[i]);
  }
  const int levels = 1 + static_cast<int>(std::floor(std::log2(reach_max / reach_min) + 1e-12));
  std::vector<int8_t> level_of(n);
  std::vector<double> level_reach_max(static_cast<size_t>(levels), 0.0);
  std::vector<int64_t> level_count(static_cast<size_t>(levels), 0);
  for (size_t i = 0; i < n; ++i) {
    const int l =
        std::min(levels - 1, static_cast<int>(std::floor(std::log2(reach[i] / reach_min) + 1e-12)));
    level_of[i] = static_cast<int8_t>(l);
    level_reach_max[static_cast<size_t>(l)] =
        std::max(level_reach_max[static_cast<size_t>(l)], reach[i]);
    ++level_count[static_cast<size_t>(l)];
  }

  const Vec3 extent = (hi - lo).cwiseMax(Vec3::Constant(1e-12));
  std::vector<GridLevel> grid(static_cast<size_t>(levels));
  for (int l = 0; l < levels; ++l) {
    GridLevel& g = grid[static_cast<size_t>(l)];
    const auto ul = static_cast<size_t>(l);
    if (level_count[ul] == 0) continue;
    g.cell = 2.0 * level_reach_max[ul];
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
  std::vector<int32_t> member_slot(n);  // where each particle sits in its level's members
#pragma omp parallel for schedule(static) num_threads(threads)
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
      member_slot[i] = slot;
      grid[static_cast<size_t>(level_of[i])].members[static_cast<size_t>(slot++)] =
          static_cast<int32_t>(i);
    }
  }

  // query: each particle against its own level in a half stencil and every
  // coarser level in the (at most 27) cells its reach can meet. On its own
  // level a particle scans only what comes after it in the members' order
  // (cells in (z, y, x) order, ascending index within a cell) among those
  // cells, i.e. the rest of its own x-run (its cell after it, then cell
  // x + 1) and the x-runs ahead of it (y + 1 at z, and y - 1 .. y + 1 at
  // z + 1): every same-level pair is found once, by the particle that comes
  // first, with half the distance checks of a full stencil
  auto for_each_candidate = [&](size_t i, auto&& emit) {
    const int own = level_of[i];
    auto scan = [&](const GridLevel& g, int32_t first, int32_t last) {
      for (int32_t m = first; m < last; ++m) {
        const auto j = static_cast<size_t>(g.members[static_cast<size_t>(m)]);
        const double both = reach[i] + reach[j];
        if ((x[i] - x[j]).squaredNorm() < both * both) emit(j);
      }
    };
    for (int l = own; l < levels; ++l) {
      const GridLevel& g = grid[static_cast<size_t>(l)];
      if (g.members.empty()) continue;
      // the cells that can hold a partner: those within reach_i plus the
      // level's largest reach of x_i along each axis. Cells are twice the
      // level's largest reach, so that is at most one cell to either side;
      // on a coarser level, whose reaches dwarf reach_i, mostly two cells
      // an axis instead of three (a third of the cells to scan)
      const double within = reach[i] + level_reach_max[static_cast<size_t>(l)];
      std::array<int64_t, 3> first{}, last{};
      for (int a = 0; a < 3; ++a) {
        first[static_cast<size_t>(a)] = g.Clamp(x[i][a] - within, lo[a], a);
        last[static_cast<size_t>(a)] = g.Clamp(x[i][a] + within, lo[a], a);
      }
      // the cells first[0] .. last[0] of row (y, z), as one range of members
      auto x_run = [&](int64_t y, int64_t z) {
        const int64_t base = (z * g.dims[1] + y) * g.dims[0];
        scan(g, g.cell_start[static_cast<size_t>(base + first[0])],
             g.cell_start[static_cast<size_t>(base + last[0]) + 1]);
      };
      if (l == own) {
        // what comes after i in the members' order: the rest of its own
        // x-run, the rows after its own in its plane, the planes after it
        const int64_t cy = g.Clamp(x[i].y(), lo.y(), 1), cz = g.Clamp(x[i].z(), lo.z(), 2);
        const int64_t base = (cz * g.dims[1] + cy) * g.dims[0];
        scan(g, member_slot[i] + 1, g.cell_start[static_cast<size_t>(base + last[0]) + 1]);
        for (int64_t y = cy + 1; y <= last[1]; ++y) x_run(y, cz);
        for (int64_t z = cz + 1; z <= last[2]; ++z) {
          for (int64_t y = first[1]; y <= last[1]; ++y) x_run(y, z);
        }
        continue;
      }
      for (int64_t z = first[2]; z <= last[2]; ++z) {
        for (int64_t y = first[1]; y <= last[1]; ++y) x_run(y, z);
      }
    }
  };

  // each particle's row holds what its own query finds: partners after it on
  // its own level and every partner on a coarser level, so each pair is
  // listed once, by the finer (or same-level first) particle; then each pair
  // moves to the row of its lower-index particle
  FillRows(n, threads, for_each_candidate, &list->row, &list->partner);
  ListUnderTheLowerIndex(threads, list);
  ResizeForRefill(&list->owner, list->partner.size());
#pragma omp parallel for schedule(static) num_threads(threads)
  for (size_t i = 0; i < n; ++i) {
    std::fill(list->owner.begin() + list->row[i], list->owner.begin() + list->row[i + 1],
              static_cast<int32_t>(i));
  }

  // transposed index: pairs by partner, in ascending pair order
  AssignForRefill(&list->partner_row, n + 1, 0);
  for (const int32_t j : list->partner) ++list->partner_row[static_cast<size_t>(j) + 1];
  for (size_t i = 0; i < n; ++i) list->partner_row[i + 1] += list->partner_row[i];
  ResizeForRefill(&list->partner_pair, list->partner.size());
  {
    std::vector<int32_t> fill(list->partner_row.begin(), list->partner_row.end() - 1);
    for (size_t k = 0; k < list->partner.size(); ++k) {
      const auto j = static_cast<size_t>(list->partner[k]);
      list->partner_pair[static_cast<size_t>(fill[j]++)] = static_cast<int32_t>(k);
    }
  }

  // wall candidates
  auto for_each_wall = [&](size_t i, auto&& emit) {
    for (size_t w = 0; w < walls.size(); ++w) {
      if (WallDistance(walls[w], x[i]) < reach[i] + half_skin[i]) emit(w);
    }
  };
  FillRows(n, threads, for_each_wall, &list->wall_row, &list->wall);
  const std::vector<int32_t>& row = list->row;
  const std::vector<int32_t>& wall_row = list->wall_row;
  ResizeForRefill(&list->degree, n);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (size_t i = 0; i < n; ++i) {
    list->degree[i] = (row[i + 1] - row[i]) + (list->partner_row[i + 1] - list->partner_row[i]) +
                      (wall_row[i + 1] - wall_row[i]);
  }
  ZeroHistory(kinds, list);
}

namespace {

// Whether a contact's history is worth carrying: not the fresh contact's.
bool IsKept(const Vec3& v) { return v != Vec3::Zero(); }
// An impact cycle is kept with its state while under way, by its key once on
// the explicit law.
bool IsKept(const ImpactCycle& cycle) { return cycle.steps_left > 0; }
bool IsKeptAsKey(const ImpactCycle& cycle) { return cycle.steps_left < 0; }

// A history value seen from the pair's other particle.
Vec3 SeenFromTheOther(const Vec3& v) { return -v; }
ImpactCycle SeenFromTheOther(const ImpactCycle& cycle) { return cycle; }

// Index of key in the sorted slice column[row[i] .. row[i+1]), or -1.
int64_t FindInRow(const std::vector<int32_t>& row, const std::vector<int32_t>& column, size_t i,
                  int32_t key) {
  const auto first = column.begin() + row[i], last = column.begin() + row[i + 1];
  const auto it = std::lower_bound(first, last, key);
  return it != last && *it == key ? it - column.begin() : -1;
}

// Sets into to make(a, k) for each entry k of each row a (row[a] <= k <
// row[a + 1]) that kept(k) selects, in row order. Called by every thread of
// a parallel region (or outside one): each takes a contiguous share of the
// rows and counts it before any writes, so into does not depend on the
// thread count. start is the team's shared scratch, team + 1 counts.
template <typename Entry, typename Kept, typename Make>
void GatherKept(const std::vector<int32_t>& row, const Kept& kept, const Make& make,
                std::vector<size_t>* start, std::vector<Entry>* into) {
  const size_t rows = row.empty() ? 0 : row.size() - 1;
  const Share share = ThisThreadsShare(rows);
  size_t count = 0;
  if (share.begin < share.end) {
    for (int32_t k = row[share.begin]; k < row[share.end]; ++k)
      count += kept(static_cast<size_t>(k)) ? 1 : 0;
  }
  (*start)[share.thread + 1] = count;
#pragma omp barrier
#pragma omp single
  {
    (*start)[0] = 0;
    for (size_t t = 0; t < share.team; ++t) (*start)[t + 1] += (*start)[t];
    ResizeForRefill(into, (*start)[share.team]);
  }
  size_t at = (*start)[share.thread];
  for (size_t a = share.begin; a < share.end; ++a) {
    for (int32_t kk = row[a]; kk < row[a + 1]; ++kk) {
      const auto k = static_cast<size_t>(kk);
      if (kept(k)) (*into)[at++] = make(a, k);
    }
  }
#pragma omp barrier  // start is reused by the next call
}

}  // namespace

void SaveHistory(const ContactList& list, const std::vector<int32_t>* old_to_new, int threads,
                 SavedHistory* saved) {
  auto renumber = [&](size_t index) {
    return old_to_new ? (*old_to_new)[index] : static_cast<int32_t>(index);
  };
  const auto partner = [&](size_t k) { return renumber(static_cast<size_t>(list.partner[k])); };
  const auto wall = [&](size_t k) { return list.wall[k]; };
  const auto kept = [](const auto& v) { return IsKept(v); };
  const auto kept_as_key = [](const ImpactCycle& cycle) { return IsKeptAsKey(cycle); };
  std::vector<size_t> start(static_cast<size_t>(std::max(1, threads)) + 1, 0);
  // the contacts of row's rows whose values are kept, as entries of into:
  // with their values, or by their keys (a Key entry)
  auto save = [&](const std::vector<int32_t>& row, const auto& values, const auto& other,
                  const auto& keep, auto* into) {
    using Entry = typename std::remove_pointer_t<decltype(into)>::value_type;
    if (values.empty()) {
#pragma omp single
      into->clear();
      return;
    }
    GatherKept(
        row, [&](size_t k) { return keep(values[k]); },
        [&](size_t a, size_t k) {
          if constexpr (std::is_same_v<Entry, SavedHistory::Key>) {
            return Entry{renumber(a), other(k)};
          } else {
            return Entry{renumber(a), other(k), values[k]};
          }
        },
        &start, into);
  };
#pragma omp parallel num_threads(threads)
  {
    save(list.row, list.tangential, partner, kept, &saved->tangential);
    save(list.row, list.rolling, partner, kept, &saved->rolling);
    save(list.row, list.impact, partner, kept, &saved->impact);
    save(list.row, list.impact, partner, kept_as_key, &saved->explicit_impact);
    save(list.wall_row, list.wall_tangential, wall, kept, &saved->wall_tangential);
    save(list.wall_row, list.wall_rolling, wall, kept, &saved->wall_rolling);
    save(list.wall_row, list.wall_impact, wall, kept, &saved->wall_impact);
    save(list.wall_row, list.wall_impact, wall, kept_as_key, &saved->wall_explicit_impact);
  }
}

void RestoreHistory(const SavedHistory& saved, int threads, ContactList* list) {
  const size_t rows = list->row.empty() ? 0 : list->row.size() - 1;
  // a pair may be listed under either of its particles in the new list; a
  // history vector is seen from the row's particle (the tangential spring
  // follows v_i - v_j, the EPSD moment acts on i), so listed under the other
  // particle it changes sign (the impact cycle's state is not a vector:
  // it keeps its sign). Each entry is a contact of its own, so the threads
  // write disjoint slots. (value_of gives an entry's value: its own, or
  // kExplicitCycle for a key.)
  auto restore_pairs = [&](const auto& entries, auto* values, auto value_of) {
    if (values->empty()) return;
#pragma omp for schedule(static)
    for (size_t n = 0; n < entries.size(); ++n) {
      const auto& e = entries[n];
      const auto i = static_cast<size_t>(e.particle), j = static_cast<size_t>(e.other);
      if (i >= rows || j >= rows) continue;
      const int64_t slot = FindInRow(list->row, list->partner, i, e.other);
      if (slot >= 0) {
        (*values)[static_cast<size_t>(slot)] = value_of(e);
        continue;
      }
      const int64_t flipped = FindInRow(list->row, list->partner, j, e.particle);
      if (flipped >= 0) (*values)[static_cast<size_t>(flipped)] = SeenFromTheOther(value_of(e));
    }
  };
  auto restore_walls = [&](const auto& entries, auto* values, auto value_of) {
    if (values->empty()) return;
#pragma omp for schedule(static)
    for (size_t n = 0; n < entries.size(); ++n) {
      const auto& e = entries[n];
      const auto i = static_cast<size_t>(e.particle);
      if (i >= rows) continue;
      const int64_t slot = FindInRow(list->wall_row, list->wall, i, e.other);
      if (slot >= 0) (*values)[static_cast<size_t>(slot)] = value_of(e);
    }
  };
  const auto own_value = [](const auto& e) { return e.value; };
  const auto explicit_cycle = [](const SavedHistory::Key&) { return kExplicitCycle; };
#pragma omp parallel num_threads(threads)
  {
    restore_pairs(saved.tangential, &list->tangential, own_value);
    restore_pairs(saved.rolling, &list->rolling, own_value);
    restore_pairs(saved.impact, &list->impact, own_value);
    restore_pairs(saved.explicit_impact, &list->impact, explicit_cycle);
    restore_walls(saved.wall_tangential, &list->wall_tangential, own_value);
    restore_walls(saved.wall_rolling, &list->wall_rolling, own_value);
    restore_walls(saved.wall_impact, &list->wall_impact, own_value);
    restore_walls(saved.wall_explicit_impact, &list->wall_impact, explicit_cycle);
  }
}

void CarryHistory(const ContactList& old_list, const std::vector<int32_t>* old_to_new,
                  ContactList* new_list) {
  SavedHistory saved;
  SaveHistory(old_list, old_to_new, 1, &saved);
  RestoreHistory(saved, 1, new_list);
}

double ParticleHalfSkin(double floor, double speed, double g, double dt, double cap) {
  const double lifetime = kStepsPerParticleSkin * dt;  // s
  const double covered = speed * lifetime + 0.5 * g * lifetime * lifetime;
  return std::max(floor, std::min(cap, covered));
}

std::vector<std::pair<int, int>> BruteForcePairs(const std::vector<Vec3>& x,
                                                 const std::vector<double>& radius,
                                                 const std::vector<double>& half_skin) {
  std::vector<std::pair<int, int>> pairs;
  for (size_t i = 0; i < x.size(); ++i) {
    for (size_t j = i + 1; j < x.size(); ++j) {
      const double both = (radius[i] + half_skin[i]) + (radius[j] + half_skin[j]);
      if ((x[i] - x[j]).squaredNorm() < both * both) {
        pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
      }
    }
  }
  return pairs;
}

}  // namespace segfill
