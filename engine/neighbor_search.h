// Contact candidates: a multi-level cell grid (one level per factor two in
// diameter) so that a 10:1 size ratio does not make small particles scan cells
// sized for the largest. Each particle queries only its own level and the
// coarser ones, 27 cells each. Candidate pairs are within r_i + r_j + skin.
#pragma once

#include <utility>
#include <vector>

#include "state.h"

namespace segfill {

// Which per-contact history a scene needs (the rest is not allocated).
struct HistoryKinds {
  bool tangential = true;  // Mindlin spring (friction)
  bool rolling = true;     // EPSD rolling spring
};

// Builds the half list (j > i, rows sorted) and the wall candidates of the
// particles in x (m) with radii r (m); skin in m. History fields are sized
// and zeroed; use CarryHistory to keep what the old list had.
void BuildContactList(const std::vector<Vec3>& x, const std::vector<double>& radius,
                      const std::vector<WallPlane>& walls, double skin, int threads,
                      const HistoryKinds& kinds, ContactList* list);

// Copies the tangential and rolling history of every pair and wall contact
// present in both lists from old_list into new_list.
void CarryHistory(const ContactList& old_list, ContactList* new_list);

// The O(N^2) reference: every pair (i < j) within r_i + r_j + skin.
std::vector<std::pair<int, int>> BruteForcePairs(const std::vector<Vec3>& x,
                                                 const std::vector<double>& radius, double skin);

// Signed distance of a point to a wall plane, m (positive on the particle side).
inline double WallDistance(const WallPlane& wall, const Vec3& p) {
  return (p - wall.point).dot(wall.normal);
}

}  // namespace segfill
