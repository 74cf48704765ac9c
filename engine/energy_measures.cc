#include "energy_measures.h"

#include <algorithm>
#include <vector>

#include "chunk_plan.h"
#include "contact_laws.h"
#include "energy_ledger.h"
#include "step.h"

namespace segfill {

namespace detail {

double MechanicalEnergy(const Model& model, const State& s, size_t i) {
  return 0.5 * s.mass[i] * s.v[i].squaredNorm() + 0.5 / s.inv_inertia[i] * s.w[i].squaredNorm() -
         s.mass[i] * model.gravity.dot(s.x[i]);
}

}  // namespace detail

EnergyAccounts ClosedEnergyAccounts(const Model& model, const State& s, const Workspace& ws) {
  EnergyAccounts closed = s.energy;
  detail::PendingDissipation(model, s, ws).BookInto(&closed);
  return closed;
}

EnergySnapshot MeasureEnergy(const Model& model, const State& s) {
  EnergySnapshot e;
  for (size_t i = 0; i < s.size(); ++i) {
    e.kinetic +=
        0.5 * s.mass[i] * s.v[i].squaredNorm() + 0.5 / s.inv_inertia[i] * s.w[i].squaredNorm();
    e.potential -= s.mass[i] * model.gravity.dot(s.x[i]);
  }
  const ContactList& cl = s.contacts;
  const bool epsd = model.effects.rolling == RollingKind::kEpsd;
  auto spring_energy = [&](const PairCoefficients& c, double r_star, double overlap, const Vec3& xi,
                           const Vec3& rolling) {
    const double s_t = contact::MindlinTangentialStiffness(c.shear_star, r_star, overlap);
    // EPSD rolling spring k_r = 2.25 S_n mu_r^2 R*^2 holding the moment M: M^2 / (2 k_r)
    const double k_r = 2.25 * contact::HertzNormalStiffness(c.youngs_star, r_star, overlap) *
                       c.rolling_friction * c.rolling_friction * r_star * r_star;
    return contact::HertzEnergy(c.youngs_star, r_star, overlap) +
           (model.effects.friction ? 0.5 * s_t * xi.squaredNorm() : 0.0) +
           (epsd && k_r > 0.0 ? 0.5 * rolling.squaredNorm() / k_r : 0.0);
  };
  for (size_t i = 0; i < s.size(); ++i) {
    for (int32_t kk = cl.row[i]; kk < cl.row[i + 1]; ++kk) {
      const auto k = static_cast<size_t>(kk);
      const auto j = static_cast<size_t>(cl.partner[k]);
      const double overlap = s.radius[i] + s.radius[j] - (s.x[j] - s.x[i]).norm();
      if (overlap <= 0.0) continue;
      const double r_star = contact::EffectiveRadius(s.radius[i], s.radius[j]);
      e.elastic += spring_energy(model.Pair(s.material[i], s.material[j]), r_star, overlap,
                                 cl.tangential.empty() ? Vec3::Zero() : cl.tangential[k],
                                 cl.rolling.empty() ? Vec3::Zero() : cl.rolling[k]);
    }
    for (int32_t kk = cl.wall_row[i]; kk < cl.wall_row[i + 1]; ++kk) {
      const auto k = static_cast<size_t>(kk);
      const WallPlane& wall = model.walls[static_cast<size_t>(cl.wall[k])];
      const double overlap = s.radius[i] - WallDistance(wall, s.x[i]);
      if (overlap <= 0.0) continue;
      e.elastic += spring_energy(model.Pair(s.material[i], wall.material), s.radius[i], overlap,
                                 cl.wall_tangential.empty() ? Vec3::Zero() : cl.wall_tangential[k],
                                 cl.wall_rolling.empty() ? Vec3::Zero() : cl.wall_rolling[k]);
    }
  }
  return e;
}

double MeanKineticEnergy(const State& s) {
  if (s.size() == 0) return 0.0;
  std::vector<double> kinetic(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    kinetic[i] =
        0.5 * s.mass[i] * s.v[i].squaredNorm() + 0.5 / s.inv_inertia[i] * s.w[i].squaredNorm();
  }
  return DeterministicSum(kinetic) / static_cast<double>(s.size());
}

double DeterministicSum(const std::vector<double>& values) {
  double total = 0.0;
  for (size_t b = 0; b < detail::BlockCount(values.size()); ++b) {
    double block = 0.0;
    for (size_t i = b * detail::kBlock; i < std::min(values.size(), (b + 1) * detail::kBlock); ++i)
      block += values[i];
    total += block;
  }
  return total;
}

}  // namespace segfill
