#include "neighbor_search.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <type_traits>

#include "size_distribution.h"

namespace segfill {
namespace {

struct Cloud {
  std::vector<Vec3> x;
  std::vector<double> r;
};

// n spheres of radius in [r_min, r_max] at random in a box of side L (overlaps allowed).
Cloud RandomCloud(int n, double r_min, double r_max, double side, uint64_t seed) {
  std::mt19937_64 rng(seed);
  Cloud c;
  for (int i = 0; i < n; ++i) {
    c.x.emplace_back(side * Uniform01(rng), side * Uniform01(rng), side * Uniform01(rng));
    c.r.push_back(r_min + (r_max - r_min) * Uniform01(rng) * Uniform01(rng));
  }
  return c;
}

std::set<std::pair<int, int>> ListedPairs(const ContactList& list) {
  std::set<std::pair<int, int>> pairs;
  for (size_t i = 0; i + 1 < list.row.size(); ++i) {
    for (int32_t k = list.row[i]; k < list.row[i + 1]; ++k)
      pairs.emplace(std::min(static_cast<int>(i), list.partner[static_cast<size_t>(k)]),
                    std::max(static_cast<int>(i), list.partner[static_cast<size_t>(k)]));
  }
  return pairs;
}

// Half skins of the cloud's particles, m: all 0.2 mm, or (own_skins) most
// 0.2 mm and one in ten up to 5 mm, as a filling's falling stream has at a
// rebuild.
std::vector<double> HalfSkins(const Cloud& c, bool own_skins) {
  std::vector<double> half(c.x.size(), 0.0002);
  std::mt19937_64 rng(5);
  if (own_skins) {
    for (double& h : half)
      if (Uniform01(rng) < 0.1) h = 0.0002 + 0.0048 * Uniform01(rng);
  }
  return half;
}

class NeighborSearch : public ::testing::TestWithParam<std::tuple<double, int, bool>> {};

TEST_P(NeighborSearch, FindsExactlyTheBruteForcePairs) {
  const auto [size_ratio, threads, own_skins] = GetParam();
  const Cloud c = RandomCloud(1500, 0.001, 0.001 * size_ratio, 0.12, 42);
  const std::vector<double> half_skin = HalfSkins(c, own_skins);
  ContactList list;
  BuildContactList(c.x, c.r, half_skin, {}, threads, {}, &list);
  const auto brute = BruteForcePairs(c.x, c.r, half_skin);
  const std::set<std::pair<int, int>> expected(brute.begin(), brute.end());
  EXPECT_EQ(ListedPairs(list), expected);
  EXPECT_EQ(list.partner.size(), brute.size());  // no duplicates
  // each pair in the row of its lower-index particle, rows sorted, and the
  // row's particle its owner
  ASSERT_EQ(list.owner.size(), list.partner.size());
  for (size_t i = 0; i + 1 < list.row.size(); ++i) {
    for (int32_t k = list.row[i]; k < list.row[i + 1]; ++k) {
      EXPECT_GT(list.partner[static_cast<size_t>(k)], static_cast<int32_t>(i));
      EXPECT_EQ(list.owner[static_cast<size_t>(k)], static_cast<int32_t>(i));
      if (k > list.row[i]) {
        EXPECT_LT(list.partner[static_cast<size_t>(k) - 1], list.partner[static_cast<size_t>(k)]);
      }
    }
  }
  // the transposed index lists each pair once under its partner, in order
  ASSERT_EQ(list.partner_pair.size(), list.partner.size());
  for (size_t j = 0; j + 1 < list.partner_row.size(); ++j) {
    for (int32_t q = list.partner_row[j]; q < list.partner_row[j + 1]; ++q) {
      EXPECT_EQ(list.partner[static_cast<size_t>(list.partner_pair[static_cast<size_t>(q)])],
                static_cast<int32_t>(j));
      if (q > list.partner_row[j]) {
        EXPECT_LT(list.partner_pair[static_cast<size_t>(q) - 1],
                  list.partner_pair[static_cast<size_t>(q)]);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(SizeRatios, NeighborSearch,
                         ::testing::Combine(::testing::Values(1.0, 2.0, 5.0, 10.0),
                                            ::testing::Values(1, 2), ::testing::Bool()));

// One skin for all is half skins of half of it.
TEST(NeighborSearchEdge, OneSkinForAllIsHalfOfItForEach) {
  const Cloud c = RandomCloud(800, 0.001, 0.004, 0.06, 13);
  WallPlane floor;
  floor.normal = Vec3::UnitZ();
  ContactList one, each;
  BuildContactList(c.x, c.r, {floor}, 0.0008, 1, {}, &one);
  BuildContactList(c.x, c.r, std::vector<double>(c.x.size(), 0.0004), {floor}, 1, {}, &each);
  ASSERT_GT(one.partner.size(), 100u);
  EXPECT_EQ(one.row, each.row);
  EXPECT_EQ(one.partner, each.partner);
  EXPECT_EQ(one.wall_row, each.wall_row);
}

TEST(ParticleHalfSkin, CoversWhatTheParticleTravelsInItsStepsBetweenFloorAndCap) {
  constexpr double g = 9.81, dt = 1e-5, floor = 2e-4, cap = 0.02;  // m/s^2, s, m, m
  const double lifetime = kStepsPerParticleSkin * dt;              // s
  // at 2 m/s: 2 m/s x 0.6 ms + g (0.6 ms)^2 / 2 = 1.2018 mm
  EXPECT_DOUBLE_EQ(ParticleHalfSkin(floor, 2.0, g, dt, cap),
                   2.0 * lifetime + 0.5 * g * lifetime * lifetime);
  EXPECT_NEAR(ParticleHalfSkin(floor, 2.0, g, dt, cap), 1.2018e-3, 1e-7);
  // at rest: the floor (free fall from rest covers 1.8 um); very fast: the cap
  EXPECT_EQ(ParticleHalfSkin(floor, 0.0, g, dt, cap), floor);
  EXPECT_EQ(ParticleHalfSkin(floor, 1e3, g, dt, cap), cap);
}

TEST(NeighborSearchEdge, StrayParticleFarAwayDoesNotHideNeighbours) {
  Cloud c = RandomCloud(400, 0.001, 0.01, 0.05, 7);
  c.x.emplace_back(500.0, -300.0, 1e4);  // a particle thrown far out
  c.r.push_back(0.005);
  ContactList list;
  BuildContactList(c.x, c.r, {}, 0.001, 1, {}, &list);
  const auto brute = BruteForcePairs(c.x, c.r, std::vector<double>(c.x.size(), 0.0005));
  const std::set<std::pair<int, int>> expected(brute.begin(), brute.end());
  EXPECT_EQ(ListedPairs(list), expected);
}

// 300 particles above a floor (z = 0) and their list with a 0.5 mm skin.
struct OnAFloor {
  Cloud c = RandomCloud(300, 0.001, 0.004, 0.05, 9);
  WallPlane floor;       // z = 0, normal +z
  double skin = 0.0005;  // m

  ContactList List(int threads) const {
    ContactList list;
    BuildContactList(c.x, c.r, {floor}, skin, threads, {}, &list);
    return list;
  }
};

TEST(NeighborSearchEdge, WallCandidatesAndHistoryCarryOver) {
  const OnAFloor scene;
  const Cloud& c = scene.c;
  const WallPlane& floor = scene.floor;
  const double skin = scene.skin;
  ContactList a = scene.List(1);
  size_t expected_walls = 0;
  for (size_t i = 0; i < c.x.size(); ++i) expected_walls += c.x[i].z() < c.r[i] + skin;
  EXPECT_EQ(a.wall.size(), expected_walls);
  // with a half skin of its own, a particle lists the walls within r + 2 h
  const std::vector<double> half_skin = HalfSkins(c, true);
  ContactList own;
  BuildContactList(c.x, c.r, half_skin, {floor}, 1, {}, &own);
  size_t expected_own = 0;
  for (size_t i = 0; i < c.x.size(); ++i)
    expected_own += c.x[i].z() < (c.r[i] + half_skin[i]) + half_skin[i];
  EXPECT_GT(expected_own, expected_walls);
  EXPECT_EQ(own.wall.size(), expected_own);
  for (size_t k = 0; k < a.tangential.size(); ++k)
    a.tangential[k] = Vec3(static_cast<double>(k), 0, 0);
  for (size_t k = 0; k < a.wall_tangential.size(); ++k)
    a.wall_tangential[k] = Vec3(0, static_cast<double>(k), 0);
  ContactList b = scene.List(2);
  CarryHistory(a, nullptr, &b);
  EXPECT_EQ(a.tangential, b.tangential);
  EXPECT_EQ(a.wall_tangential, b.wall_tangential);
}

// Impact cycles carry over as they were: one under way with its state, one
// past its impact (kept by its key alone) as kExplicitCycle, a fresh one
// (not yet seen by the force stage) as fresh; on pairs and on walls alike.
TEST(NeighborSearchEdge, ImpactCyclesCarryOverUnderWayPastOrFresh) {
  const OnAFloor scene;
  ContactList a = scene.List(1);
  ASSERT_GT(a.impact.size(), 30u);
  ASSERT_GT(a.wall_impact.size(), 3u);
  const auto cycle_of = [](size_t k) {
    if (k % 3 == 0) return ImpactCycle{1e-6 * static_cast<double>(k + 1), 5, 8};
    return k % 3 == 1 ? kExplicitCycle : ImpactCycle{};
  };
  for (size_t k = 0; k < a.impact.size(); ++k) a.impact[k] = cycle_of(k);
  for (size_t k = 0; k < a.wall_impact.size(); ++k) a.wall_impact[k] = cycle_of(k);
  ContactList b = scene.List(2);
  CarryHistory(a, nullptr, &b);
  EXPECT_EQ(a.impact, b.impact);
  EXPECT_EQ(a.wall_impact, b.wall_impact);
  // past its impact a cycle is saved as a key, 8 bytes (not its 24)
  SavedHistory saved;
  SaveHistory(a, nullptr, 1, &saved);
  EXPECT_EQ(saved.impact.size(), (a.impact.size() + 2) / 3);
  EXPECT_EQ(saved.explicit_impact.size(), (a.impact.size() + 1) / 3);
  EXPECT_EQ(saved.wall_explicit_impact.size(), (a.wall_impact.size() + 1) / 3);
}

// History keyed by the pair's particles (original numbering), seen from the
// first of them: a row's history vector is its own particle's view (the
// tangential spring follows v_row - v_partner), the partner's is its negative.
std::map<std::pair<int, int>, Vec3> PairHistory(const ContactList& list,
                                                const std::vector<int>& original) {
  std::map<std::pair<int, int>, Vec3> history;
  for (size_t i = 0; i + 1 < list.row.size(); ++i) {
    for (int32_t k = list.row[i]; k < list.row[i + 1]; ++k) {
      const int a = original[i],
                b = original[static_cast<size_t>(list.partner[static_cast<size_t>(k)])];
      const Vec3& seen_from_row = list.tangential[static_cast<size_t>(k)];
      history[{std::min(a, b), std::max(a, b)}] = a < b ? seen_from_row : Vec3(-seen_from_row);
    }
  }
  return history;
}

// Pairs (original numbering, first index lower) listed in the row of their
// higher-numbered particle.
std::set<std::pair<int, int>> ListedByTheHigher(const ContactList& list,
                                                const std::vector<int>& original) {
  std::set<std::pair<int, int>> pairs;
  for (size_t i = 0; i + 1 < list.row.size(); ++i) {
    for (int32_t k = list.row[i]; k < list.row[i + 1]; ++k) {
      const int a = original[i],
                b = original[static_cast<size_t>(list.partner[static_cast<size_t>(k)])];
      if (a > b) pairs.insert({b, a});
    }
  }
  return pairs;
}

TEST(NeighborSearchEdge, HistoryFollowsTheParticlesWhenTheyAreRenumbered) {
  const Cloud c = RandomCloud(400, 0.001, 0.006, 0.04, 11);
  WallPlane floor;
  floor.normal = Vec3::UnitZ();
  const double skin = 0.0005;
  ContactList a;
  BuildContactList(c.x, c.r, {floor}, skin, 1, {}, &a);
  ASSERT_GT(a.partner.size(), 100u);
  for (size_t k = 0; k < a.tangential.size(); ++k)
    a.tangential[k] = Vec3(static_cast<double>(k + 1), 0, 0);
  for (size_t k = 0; k < a.wall_tangential.size(); ++k)
    a.wall_tangential[k] = Vec3(0, static_cast<double>(k + 1), 0);

  // renumber the particles at random (new index -> old index)
  std::vector<int> order(c.x.size());
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(3);
  std::shuffle(order.begin(), order.end(), rng);
  Cloud shuffled;
  std::vector<int32_t> old_to_new(c.x.size());
  for (size_t k = 0; k < order.size(); ++k) {
    shuffled.x.push_back(c.x[static_cast<size_t>(order[k])]);
    shuffled.r.push_back(c.r[static_cast<size_t>(order[k])]);
    old_to_new[static_cast<size_t>(order[k])] = static_cast<int32_t>(k);
  }
  ContactList b;
  BuildContactList(shuffled.x, shuffled.r, {floor}, skin, 2, {}, &b);
  CarryHistory(a, &old_to_new, &b);

  std::vector<int> identity(c.x.size());
  std::iota(identity.begin(), identity.end(), 0);
  EXPECT_EQ(PairHistory(a, identity), PairHistory(b, order));
  // the renumbering moved pairs from one particle's row to the other's (the
  // history then changes sign): else the comparison above would not test it
  EXPECT_NE(ListedByTheHigher(a, identity), ListedByTheHigher(b, order));
  std::map<int, Vec3> wall_a, wall_b;
  for (size_t i = 0; i < c.x.size(); ++i) {
    for (int32_t k = a.wall_row[i]; k < a.wall_row[i + 1]; ++k)
      wall_a[static_cast<int>(i)] = a.wall_tangential[static_cast<size_t>(k)];
    for (int32_t k = b.wall_row[i]; k < b.wall_row[i + 1]; ++k)
      wall_b[order[i]] = b.wall_tangential[static_cast<size_t>(k)];
  }
  EXPECT_FALSE(wall_a.empty());
  EXPECT_EQ(wall_a, wall_b);
}

// Whether two saved lists hold the same entries in the same order.
template <typename Entry>
bool SameEntries(const std::vector<Entry>& a, const std::vector<Entry>& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(), [](const Entry& x, const Entry& y) {
    if constexpr (std::is_same_v<Entry, SavedHistory::Key>) {
      return x.particle == y.particle && x.other == y.other;
    } else {
      return x.particle == y.particle && x.other == y.other && x.value == y.value;
    }
  });
}

// The threads share the saving (by rows) and the restoring (by entries) out:
// what is saved, and what the new list gets, is the same on 1 and 3 threads,
// for every kind of history, with the particles renumbered.
TEST(NeighborSearchEdge, SavedAndRestoredHistoryDoNotDependOnTheThreads) {
  const OnAFloor scene;
  ContactList a = scene.List(1);
  ASSERT_GT(a.partner.size(), 100u);
  const auto cycle_of = [](size_t k) {
    if (k % 3 == 0) return ImpactCycle{1e-6 * static_cast<double>(k + 1), 5, 8};
    return k % 3 == 1 ? kExplicitCycle : ImpactCycle{};
  };
  // every fifth contact fresh (not saved)
  const auto vector_of = [](size_t k, double scale) {
    return k % 5 == 0 ? Vec3::Zero() : Vec3(scale * static_cast<double>(k), -1.0, 0.5);
  };
  for (size_t k = 0; k < a.partner.size(); ++k) {
    a.tangential[k] = vector_of(k, 1.0), a.rolling[k] = vector_of(k, 2.0);
    a.impact[k] = cycle_of(k);
  }
  for (size_t k = 0; k < a.wall.size(); ++k) {
    a.wall_tangential[k] = vector_of(k, 3.0), a.wall_rolling[k] = vector_of(k, 4.0);
    a.wall_impact[k] = cycle_of(k);
  }
  // renumbered: the reverse order
  const size_t n = scene.c.x.size();
  std::vector<int32_t> old_to_new(n);
  Cloud reversed;
  for (size_t i = 0; i < n; ++i) {
    old_to_new[i] = static_cast<int32_t>(n - 1 - i);
    reversed.x.push_back(scene.c.x[n - 1 - i]);
    reversed.r.push_back(scene.c.r[n - 1 - i]);
  }
  SavedHistory one, three;
  SaveHistory(a, &old_to_new, 1, &one);
  SaveHistory(a, &old_to_new, 3, &three);
  EXPECT_GT(one.tangential.size(), a.partner.size() / 2);
  EXPECT_FALSE(one.wall_explicit_impact.empty());
  EXPECT_TRUE(SameEntries(one.tangential, three.tangential));
  EXPECT_TRUE(SameEntries(one.rolling, three.rolling));
  EXPECT_TRUE(SameEntries(one.impact, three.impact));
  EXPECT_TRUE(SameEntries(one.explicit_impact, three.explicit_impact));
  EXPECT_TRUE(SameEntries(one.wall_tangential, three.wall_tangential));
  EXPECT_TRUE(SameEntries(one.wall_rolling, three.wall_rolling));
  EXPECT_TRUE(SameEntries(one.wall_impact, three.wall_impact));
  EXPECT_TRUE(SameEntries(one.wall_explicit_impact, three.wall_explicit_impact));

  ContactList b1, b3;
  BuildContactList(reversed.x, reversed.r, {scene.floor}, scene.skin, 1, {}, &b1);
  BuildContactList(reversed.x, reversed.r, {scene.floor}, scene.skin, 3, {}, &b3);
  RestoreHistory(one, 1, &b1);
  RestoreHistory(one, 3, &b3);
  EXPECT_EQ(b1.partner, b3.partner);
  EXPECT_EQ(b1.tangential, b3.tangential);
  EXPECT_EQ(b1.rolling, b3.rolling);
  EXPECT_EQ(b1.impact, b3.impact);
  EXPECT_EQ(b1.wall_tangential, b3.wall_tangential);
  EXPECT_EQ(b1.wall_rolling, b3.wall_rolling);
  EXPECT_EQ(b1.wall_impact, b3.wall_impact);
  // the restored list holds what was saved: no entry was lost to a thread
  const auto kept = [](const Vec3& v) { return v != Vec3::Zero(); };
  EXPECT_EQ(static_cast<size_t>(std::count_if(b3.tangential.begin(), b3.tangential.end(), kept)),
            one.tangential.size());
}

}  // namespace
}  // namespace segfill
