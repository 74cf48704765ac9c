#include "step.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "contact_laws.h"
#include "neighbor_search.h"

namespace segfill {

namespace {

// Rows per block of the deterministic reductions: sums are formed per block
// in a fixed order, then over blocks, whatever the thread count.
constexpr size_t kBlock = 256;

size_t BlockCount(size_t n) { return (n + kBlock - 1) / kBlock; }

// Dissipation of one step, J, by mechanism; summed per block.
struct Dissipation {
  double damping = 0.0;
  double friction = 0.0;
  double rolling = 0.0;
  void operator+=(const Dissipation& o) {
    damping += o.damping;
    friction += o.friction;
    rolling += o.rolling;
  }
};

// The geometry and kinematics of one contact, from body i's side.
struct ContactInput {
  Vec3 normal;             // unit, from i towards j (or the wall)
  double overlap;          // m, > 0
  Vec3 v_rel;              // v_i - v_j (centres), m/s
  Vec3 v_spin;             // tangential contact-point velocity from spin, m/s (friction)
  Vec3 w_rel;              // w_i - w_j, rad/s
  double r_star;           // m
  double m_star;           // kg
  double r_roll;           // m, arm of the paper's rolling moment
  double inv_inertia_sum;  // 1/I_i + 1/I_j, 1/(kg m^2)
  double limit_share;      // 1 / contacts of the busier body: the limiter's share
  double arm_inertia;      // r_i / I_i - r_j / I_j: spin change per unit n x F_t, 1/(kg m)
  double rolling_inertia;  // EPSD: [1/(I_i + m_i r_i^2) + 1/(I_j + m_j r_j^2)]^-1
};

struct ContactOutput {
  Vec3 force = Vec3::Zero();    // on i, N
  Vec3 tangent = Vec3::Zero();  // n x F_t, N: torque on i is r_i * tangent
  Vec3 rolling = Vec3::Zero();  // rolling moment on i, N m (on j: minus)
};

// Hertz normal force with a dashpot that never pulls; Mindlin tangential
// spring with Coulomb sliding; rolling resistance per the scene's model.
// Updates the contact's history (tangential spring, EPSD rolling spring) and
// records what the dissipative parts did in *work (see ContactWork).
template <bool kFriction, RollingKind kRolling>
inline ContactOutput EvaluateContact(const PairCoefficients& c, const ContactInput& in, double dt,
                                     double epsd_damping, Vec3& spring, Vec3& rolling_spring,
                                     ContactWork& work) {
  ContactOutput out;
  const Vec3& n = in.normal;
  const double sqrt_rd = std::sqrt(in.r_star * in.overlap);
  const double s_n = 2.0 * c.youngs_star * sqrt_rd;       // N/m
  const double f_elastic = 2.0 / 3.0 * s_n * in.overlap;  // (4/3) E* sqrt(R*) delta^1.5
  const double v_n = in.v_rel.dot(n);                     // approach speed, m/s
  const double eta_n = c.damping_prefactor * std::sqrt(s_n * in.m_star);
  const double f_n = std::max(0.0, f_elastic + eta_n * v_n);
  out.force = -f_n * n;
  work.active = true;
  work.normal_damping = f_n - f_elastic;
  // the springs' energy as measured at the end of the last step, at the
  // stiffness of the overlap then (delta - v_n dt): the tangential and EPSD
  // springs are not potentials (their stiffness follows the overlap), so what
  // they gain or lose by that is theirs to account, not the bodies'
  const double sqrt_rd_before = std::sqrt(in.r_star * std::max(0.0, in.overlap - v_n * dt));

  if constexpr (kFriction) {
    const Vec3 v_t = in.v_rel - v_n * n + in.v_spin;
    // keep the spring in the tangent plane, at its length
    const double length2 = spring.squaredNorm();
    if (length2 > 0.0) {
      spring -= n * n.dot(spring);
      const double projected2 = spring.squaredNorm();
      if (projected2 > 0.0) spring *= std::sqrt(length2 / projected2);
    }
    const double s_t = 8.0 * c.shear_star * sqrt_rd;
    const double stored_before = 0.5 * (8.0 * c.shear_star * sqrt_rd_before) * spring.squaredNorm();
    spring += v_t * dt;
    const double eta_t = c.damping_prefactor * std::sqrt(s_t * in.m_star);
    Vec3 f_t = -s_t * spring - eta_t * v_t;
    const double f_t_max = c.friction * f_n;
    const double f_t2 = f_t.squaredNorm();
    if (f_t2 > f_t_max * f_t_max) {
      // sliding: the force sits on the Coulomb limit and the spring holds it
      f_t *= f_t_max / std::sqrt(f_t2);
      spring = -f_t / s_t;
      work.sliding = true;
    }
    work.tangential = f_t;
    work.tangential_stored = 0.5 * s_t * spring.squaredNorm() - stored_before;
    out.force += f_t;
    out.tangent = n.cross(f_t);
  }

  if constexpr (kRolling != RollingKind::kNone) {
    const Vec3 w_r = in.w_rel - n * n.dot(in.w_rel);  // spin about n removed
    if constexpr (kRolling == RollingKind::kPaper) {
      // M = alpha |w_r|^2 R |F_n|, capped so that it cannot reverse w_r in one
      // step, even with every other contact of the body pushing the same way
      const double w2 = w_r.squaredNorm();
      if (w2 > 0.0) {
        const double w_len = std::sqrt(w2);
        // the rate at which |w_r| may fall, rad/s^2, less what friction already takes
        double allowed = in.limit_share * w_len / dt;
        if constexpr (kFriction) {
          const double slowing = -in.arm_inertia * out.tangent.dot(w_r) / w_len;
          allowed = std::max(0.0, allowed - std::max(0.0, slowing));
        }
        const double limit = allowed / in.inv_inertia_sum;
        const double moment = std::min(c.alpha * w2 * in.r_roll * f_n, limit);
        out.rolling = -(moment / w_len) * w_r;
      }
    } else {
      // EPSD (Ai et al. 2011): spring k_r = 2.25 S_n mu_r^2 R*^2, plastic at
      // mu_r R* F_n, dashpot 2 zeta sqrt(I_r k_r) while elastic
      const double length2 = rolling_spring.squaredNorm();
      if (length2 > 0.0) {
        rolling_spring -= n * n.dot(rolling_spring);
        const double projected2 = rolling_spring.squaredNorm();
        if (projected2 > 0.0) rolling_spring *= std::sqrt(length2 / projected2);
      }
      const double k_r =
          2.25 * s_n * c.rolling_friction * c.rolling_friction * in.r_star * in.r_star;
      const double k_r_before = k_r * sqrt_rd_before / sqrt_rd;
      const double stored_before =
          k_r_before > 0.0 ? 0.5 * rolling_spring.squaredNorm() / k_r_before : 0.0;
      rolling_spring -= k_r * dt * w_r;
      const double m_max = c.rolling_friction * in.r_star * f_n;
      const double m2 = rolling_spring.squaredNorm();
      if (m2 > m_max * m_max) {
        rolling_spring *= m_max / std::sqrt(m2);
        out.rolling = rolling_spring;
      } else {
        const double eta_r = 2.0 * epsd_damping * std::sqrt(in.rolling_inertia * k_r);
        out.rolling = rolling_spring - eta_r * w_r;
      }
      work.rolling_stored =
          (k_r > 0.0 ? 0.5 * rolling_spring.squaredNorm() / k_r : 0.0) - stored_before;
    }
    work.rolling = out.rolling;
  }
  return out;
}

template <bool kFriction, RollingKind kRolling>
void ComputeForces(const Model& model, State& s, Workspace& ws) {
  constexpr bool kRotation = kFriction || kRolling != RollingKind::kNone;
  const ContactList& cl = s.contacts;
  const size_t n = s.size();
  const size_t pairs = cl.partner.size();
  const double dt = model.numerics.time_step;
  const double epsd_damping = model.numerics.epsd_damping_ratio;
  ws.pair_force.resize(pairs);
  if constexpr (kFriction) ws.pair_tangent.resize(pairs);
  if constexpr (kRolling != RollingKind::kNone) ws.pair_rolling.resize(pairs);
  const size_t blocks = BlockCount(n);
  ws.pair_work.assign(pairs, ContactWork());
  ws.wall_work.assign(cl.wall.size(), ContactWork());
  double max_ratio = 0.0;
  ContactList& history = s.contacts;

  auto material_pair = [&](size_t i, size_t j) -> const PairCoefficients& {
    return model.Pair(s.material[i], s.material[j]);
  };

#pragma omp parallel num_threads(ws.threads)
  {
    // pair contacts: one result per pair, no shared writes
#pragma omp for schedule(static) reduction(max : max_ratio)
    for (size_t b = 0; b < blocks; ++b) {
      const size_t end = std::min(n, (b + 1) * kBlock);
      for (size_t i = b * kBlock; i < end; ++i) {
        for (int32_t kk = cl.row[i]; kk < cl.row[i + 1]; ++kk) {
          const auto k = static_cast<size_t>(kk);
          const auto j = static_cast<size_t>(cl.partner[k]);
          const Vec3 d = s.x[j] - s.x[i];
          const double dist2 = d.squaredNorm();
          const double reach = s.radius[i] + s.radius[j];
          if (dist2 >= reach * reach) {
            ws.pair_force[k].setZero();
            if constexpr (kFriction) {
              ws.pair_tangent[k].setZero();
              history.tangential[k].setZero();
            }
            if constexpr (kRolling != RollingKind::kNone) ws.pair_rolling[k].setZero();
            if constexpr (kRolling == RollingKind::kEpsd) history.rolling[k].setZero();
            continue;
          }
          const double dist = std::sqrt(dist2);
          ContactInput in;
          in.normal = d / dist;
          in.overlap = reach - dist;
          in.v_rel = s.v[i] - s.v[j];
          if constexpr (kFriction) {
            in.v_spin = (s.radius[i] * s.w[i] + s.radius[j] * s.w[j]).cross(in.normal);
          }
          if constexpr (kRolling != RollingKind::kNone) {
            in.w_rel = s.w[i] - s.w[j];
            in.inv_inertia_sum = s.inv_inertia[i] + s.inv_inertia[j];
            in.r_roll = 2.0 * s.radius[i] * s.radius[j] / reach;
            in.limit_share = 1.0 / std::max({cl.degree[i], cl.degree[j], 1});
            in.arm_inertia = s.radius[i] * s.inv_inertia[i] - s.radius[j] * s.inv_inertia[j];
          }
          if constexpr (kRolling == RollingKind::kEpsd) {
            const double ri = 1.0 / s.inv_inertia[i] + s.mass[i] * s.radius[i] * s.radius[i];
            const double rj = 1.0 / s.inv_inertia[j] + s.mass[j] * s.radius[j] * s.radius[j];
            in.rolling_inertia = ri * rj / (ri + rj);
          }
          in.r_star = s.radius[i] * s.radius[j] / reach;
          in.m_star = s.mass[i] * s.mass[j] / (s.mass[i] + s.mass[j]);
          max_ratio = std::max(max_ratio, in.overlap / (2.0 * std::min(s.radius[i], s.radius[j])));
          Vec3 unused = Vec3::Zero();
          Vec3& spring = kFriction ? history.tangential[k] : unused;
          Vec3& rolling_spring = kRolling == RollingKind::kEpsd ? history.rolling[k] : unused;
          const ContactOutput out = EvaluateContact<kFriction, kRolling>(
              material_pair(i, j), in, dt, epsd_damping, spring, rolling_spring, ws.pair_work[k]);
          ws.pair_force[k] = out.force;
          if constexpr (kFriction) ws.pair_tangent[k] = out.tangent;
          if constexpr (kRolling != RollingKind::kNone) ws.pair_rolling[k] = out.rolling;
        }
      }
    }

    // gather per particle in a fixed order; wall contacts evaluated here
#pragma omp for schedule(static) reduction(max : max_ratio)
    for (size_t b = 0; b < blocks; ++b) {
      const size_t end = std::min(n, (b + 1) * kBlock);
      for (size_t i = b * kBlock; i < end; ++i) {
        Vec3 f = s.mass[i] * model.gravity;
        Vec3 t = Vec3::Zero();
        for (int32_t kk = cl.row[i]; kk < cl.row[i + 1]; ++kk) {
          const auto k = static_cast<size_t>(kk);
          f += ws.pair_force[k];
          if constexpr (kFriction) t += s.radius[i] * ws.pair_tangent[k];
          if constexpr (kRolling != RollingKind::kNone) t += ws.pair_rolling[k];
        }
        for (int32_t q = cl.partner_row[i]; q < cl.partner_row[i + 1]; ++q) {
          const auto k = static_cast<size_t>(cl.partner_pair[static_cast<size_t>(q)]);
          f -= ws.pair_force[k];
          if constexpr (kFriction) t += s.radius[i] * ws.pair_tangent[k];
          if constexpr (kRolling != RollingKind::kNone) t -= ws.pair_rolling[k];
        }
        for (int32_t kk = cl.wall_row[i]; kk < cl.wall_row[i + 1]; ++kk) {
          const auto k = static_cast<size_t>(kk);
          const WallPlane& wall = model.walls[static_cast<size_t>(cl.wall[k])];
          const double overlap = s.radius[i] - WallDistance(wall, s.x[i]);
          if (overlap <= 0.0) {
            if constexpr (kFriction) history.wall_tangential[k].setZero();
            if constexpr (kRolling == RollingKind::kEpsd) history.wall_rolling[k].setZero();
            continue;
          }
          ContactInput in;
          in.normal = -wall.normal;
          in.overlap = overlap;
          in.v_rel = s.v[i];
          if constexpr (kFriction) in.v_spin = s.radius[i] * s.w[i].cross(in.normal);
          if constexpr (kRolling != RollingKind::kNone) {
            in.w_rel = s.w[i];
            in.inv_inertia_sum = s.inv_inertia[i];
            in.r_roll = s.radius[i];
            in.limit_share = 1.0 / std::max(cl.degree[i], 1);
            in.arm_inertia = s.radius[i] * s.inv_inertia[i];
          }
          if constexpr (kRolling == RollingKind::kEpsd) {
            in.rolling_inertia = 1.0 / s.inv_inertia[i] + s.mass[i] * s.radius[i] * s.radius[i];
          }
          in.r_star = s.radius[i];
          in.m_star = s.mass[i];
          max_ratio = std::max(max_ratio, overlap / (2.0 * s.radius[i]));
          Vec3 unused = Vec3::Zero();
          Vec3& spring = kFriction ? history.wall_tangential[k] : unused;
          Vec3& rolling_spring = kRolling == RollingKind::kEpsd ? history.wall_rolling[k] : unused;
          const ContactOutput out = EvaluateContact<kFriction, kRolling>(
              model.Pair(s.material[i], wall.material), in, dt, epsd_damping, spring,
              rolling_spring, ws.wall_work[k]);
          f += out.force;
          if constexpr (kFriction) t += s.radius[i] * out.tangent;
          if constexpr (kRolling != RollingKind::kNone) t += out.rolling;
        }
        s.force[i] = f;
        if constexpr (kRotation) s.torque[i] = t;
      }
    }
  }
  s.max_overlap_ratio = std::max(s.max_overlap_ratio, max_ratio);
  (void)kRotation;
}

using ForceStage = void (*)(const Model&, State&, Workspace&);

ForceStage SelectForceStage(const Effects& e) {
  switch (e.rolling) {
    case RollingKind::kNone:
      return e.friction ? &ComputeForces<true, RollingKind::kNone>
                        : &ComputeForces<false, RollingKind::kNone>;
    case RollingKind::kPaper:
      return e.friction ? &ComputeForces<true, RollingKind::kPaper>
                        : &ComputeForces<false, RollingKind::kPaper>;
    case RollingKind::kEpsd:
      return e.friction ? &ComputeForces<true, RollingKind::kEpsd>
                        : &ComputeForces<false, RollingKind::kEpsd>;
  }
  return nullptr;
}

Effects EffectiveEffects(const Model& model, const Workspace& ws) {
  if (!ws.force_general) return model.effects;
  Effects all;
  all.friction = true;
  all.rolling =
      model.effects.rolling == RollingKind::kNone ? RollingKind::kPaper : model.effects.rolling;
  return all;
}

void ComputeAllForces(const Model& model, State& s, Workspace& ws) {
  SelectForceStage(EffectiveEffects(model, ws))(model, s, ws);
}

// The energy the dissipative parts of the last force stage took out of the
// motion: minus their work at the current (full-step) velocities over
// weight * dt, less what the tangential and EPSD springs stored. Between two
// half-step kinetic energies velocity Verlet changes the energy by exactly
// dt F(t).v(t), so these accounts match what the bodies lost; the normal
// Hertz spring is left to the integrator (its energy is measured).
void AccountDissipation(const Model& model, State& s, const Workspace& ws, double weight) {
  const ContactList& cl = s.contacts;
  const size_t n = s.size();
  const double dt = weight * model.numerics.time_step;
  const Effects fx = EffectiveEffects(model, ws);
  const bool rolling = fx.rolling != RollingKind::kNone;
  std::vector<Dissipation> block_loss(BlockCount(n));
  auto add = [&](const ContactWork& w, const Vec3& normal, const Vec3& v_rel, const Vec3& v_spin,
                 const Vec3& w_rel, Dissipation& lost) {
    lost.damping += w.normal_damping * v_rel.dot(normal) * dt;
    if (fx.friction) {
      const Vec3 v_t = v_rel - v_rel.dot(normal) * normal + v_spin;
      const double tangential = -w.tangential.dot(v_t) * dt - w.tangential_stored;
      (w.sliding ? lost.friction : lost.damping) += tangential;
    }
    if (rolling) lost.rolling += -w.rolling.dot(w_rel) * dt - w.rolling_stored;
  };
#pragma omp parallel for schedule(static) num_threads(ws.threads)
  for (size_t b = 0; b < block_loss.size(); ++b) {
    Dissipation lost;
    for (size_t i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) {
      for (int32_t kk = cl.row[i]; kk < cl.row[i + 1]; ++kk) {
        const auto k = static_cast<size_t>(kk);
        const ContactWork& w = ws.pair_work[k];
        if (!w.active) continue;
        const auto j = static_cast<size_t>(cl.partner[k]);
        const Vec3 normal = (s.x[j] - s.x[i]).normalized();
        const Vec3 v_spin = (s.radius[i] * s.w[i] + s.radius[j] * s.w[j]).cross(normal);
        add(w, normal, s.v[i] - s.v[j], v_spin, s.w[i] - s.w[j], lost);
      }
      for (int32_t kk = cl.wall_row[i]; kk < cl.wall_row[i + 1]; ++kk) {
        const auto k = static_cast<size_t>(kk);
        const ContactWork& w = ws.wall_work[k];
        if (!w.active) continue;
        const Vec3 normal = -model.walls[static_cast<size_t>(cl.wall[k])].normal;
        add(w, normal, s.v[i], s.radius[i] * s.w[i].cross(normal), s.w[i], lost);
      }
    }
    block_loss[b] = lost;
  }
  Dissipation total;
  for (const Dissipation& d : block_loss) total += d;
  s.energy.dissipated_damping += total.damping;
  s.energy.dissipated_friction += total.friction;
  s.energy.dissipated_rolling += total.rolling;
}

void AppendParticle(const InitialParticle& p, const Model& model, int64_t id, State* s) {
  const MaterialProperties& mat = model.materials[static_cast<size_t>(p.material)];
  const double r = 0.5 * p.diameter;
  const double mass = mat.density * std::numbers::pi / 6.0 * p.diameter * p.diameter * p.diameter;
  s->x.push_back(p.position);
  s->v.push_back(p.velocity);
  s->w.push_back(p.angular_velocity);
  s->force.push_back(mass * model.gravity);
  s->torque.push_back(Vec3::Zero());
  s->radius.push_back(r);
  s->mass.push_back(mass);
  s->inv_mass.push_back(1.0 / mass);
  s->inv_inertia.push_back(1.0 / (0.4 * mass * r * r));
  s->material.push_back(p.material);
  s->id.push_back(id);
  s->x_at_build.push_back(p.position);
}

double MechanicalEnergy(const Model& model, const State& s, size_t i) {
  return 0.5 * s.mass[i] * s.v[i].squaredNorm() + 0.5 / s.inv_inertia[i] * s.w[i].squaredNorm() -
         s.mass[i] * model.gravity.dot(s.x[i]);
}

// True when a chute particle about to be released at p would overlap a free
// particle (only those within d_max of it in height can).
bool OutletBlocked(const InitialParticle& p, double d_max, const State& s) {
  const double r = 0.5 * p.diameter;
  for (size_t j = 0; j < s.size(); ++j) {
    if (std::abs(s.x[j].z() - p.position.z()) >= d_max) continue;
    const double reach = r + s.radius[j];
    if ((s.x[j] - p.position).squaredNorm() < reach * reach) return true;
  }
  return false;
}

void RebuildContacts(const Model& model, State* s, int threads, bool force_general) {
  ContactList fresh;
  HistoryKinds kinds;
  kinds.tangential = model.effects.friction || force_general;
  kinds.rolling = model.effects.rolling == RollingKind::kEpsd;
  BuildContactList(s->x, s->radius, model.walls, model.numerics.neighbor_skin, threads, kinds,
                   &fresh);
  CarryHistory(s->contacts, &fresh);
  s->contacts = std::move(fresh);
  s->x_at_build = s->x;
  ++s->neighbor_rebuilds;
}

}  // namespace

double DeterministicSum(const std::vector<double>& values) {
  double total = 0.0;
  for (size_t b = 0; b < BlockCount(values.size()); ++b) {
    double block = 0.0;
    for (size_t i = b * kBlock; i < std::min(values.size(), (b + 1) * kBlock); ++i)
      block += values[i];
    total += block;
  }
  return total;
}

void InitializeState(const Model& model, State* state, Workspace* ws) {
  *state = State();
  for (size_t i = 0; i < model.particles.size(); ++i) {
    AppendParticle(model.particles[i], model, static_cast<int64_t>(i), state);
    state->energy.initial += MechanicalEnergy(model, *state, i);
  }
  state->next_snapshot_time = 0.0;
  RebuildContacts(model, state, ws->threads, ws->force_general);
  state->neighbor_rebuilds = 0;
  ComputeAllForces(model, *state, *ws);
  // the first kick applies these forces over half a step only
  AccountDissipation(model, *state, *ws, 0.5);
}

std::optional<HealthError> Step(const Model& model, State* state, Workspace* ws) {
  State& s = *state;
  const double dt = model.numerics.time_step;
  const bool rotation = EffectiveEffects(model, *ws).rotation();
  const size_t n = s.size();
  const double half_skin2 = 0.25 * model.numerics.neighbor_skin * model.numerics.neighbor_skin;

  // kick and drift
  double max_moved2 = 0.0;
  int64_t bad = std::numeric_limits<int64_t>::max();
#pragma omp parallel for schedule(static) num_threads(ws->threads) reduction(max           \
                                                                             : max_moved2) \
    reduction(min                                                                          \
              : bad)
  for (size_t i = 0; i < n; ++i) {
    s.v[i] += 0.5 * dt * s.inv_mass[i] * s.force[i];
    if (rotation) s.w[i] += 0.5 * dt * s.inv_inertia[i] * s.torque[i];
    s.x[i] += dt * s.v[i];
    if (!s.x[i].allFinite() || !s.w[i].allFinite()) bad = std::min(bad, static_cast<int64_t>(i));
    max_moved2 = std::max(max_moved2, (s.x[i] - s.x_at_build[i]).squaredNorm());
  }
  s.time = static_cast<double>(s.step + 1) * dt;
  if (bad != std::numeric_limits<int64_t>::max()) {
    const auto i = static_cast<size_t>(bad);
    return HealthError{"diverged", "particle position or spin is not finite", s.step + 1, s.id[i],
                       s.x[i].allFinite() ? "angular_velocity" : "position"};
  }

  // feed: the column moves down at the feed velocity while its outlet is
  // free; a heap grown up to the exit blocks it (the column waits, as a real
  // chute stops discharging), so no particle is released into another
  bool released = false;
  const Feeder& feeder = model.feeder;
  if (s.next_feed < static_cast<int64_t>(feeder.column.size())) {
    const double clock = s.feed_clock + dt;
    bool blocked = false;
    while (s.next_feed < static_cast<int64_t>(feeder.column.size()) &&
           feeder.release_time[static_cast<size_t>(s.next_feed)] <= clock) {
      InitialParticle p = feeder.column[static_cast<size_t>(s.next_feed)];
      p.position.z() -= feeder.feed_velocity * clock;
      if (OutletBlocked(p, model.d_max, s)) {
        blocked = true;
        break;
      }
      AppendParticle(p, model, static_cast<int64_t>(model.particles.size()) + s.next_feed, &s);
      s.energy.injected += MechanicalEnergy(model, s, s.size() - 1);
      ++s.next_feed;
      released = true;
    }
    if (blocked) {
      s.feed_blocked_time += dt;
    } else {
      s.feed_clock = clock;
    }
  }

  // neighbours
  if (released || max_moved2 > half_skin2)
    RebuildContacts(model, &s, ws->threads, ws->force_general);

  // forces and the closing kick
  ComputeAllForces(model, s, *ws);
  const size_t m = s.size();
#pragma omp parallel for schedule(static) num_threads(ws->threads) reduction(min : bad)
  for (size_t i = 0; i < m; ++i) {
    s.v[i] += 0.5 * dt * s.inv_mass[i] * s.force[i];
    if (rotation) s.w[i] += 0.5 * dt * s.inv_inertia[i] * s.torque[i];
    if (!s.v[i].allFinite() || !s.w[i].allFinite()) bad = std::min(bad, static_cast<int64_t>(i));
  }
  AccountDissipation(model, s, *ws, 1.0);
  ++s.step;
  s.particle_steps += static_cast<double>(m);
  if (bad != std::numeric_limits<int64_t>::max()) {
    const auto i = static_cast<size_t>(bad);
    return HealthError{"diverged", "particle velocity is not finite", s.step, s.id[i],
                       s.v[i].allFinite() ? "angular_velocity" : "velocity"};
  }
  if (s.max_overlap_ratio > 0.25) {
    // an overlap beyond half the smaller radius: find the pair for the report
    for (size_t i = 0; i < m; ++i) {
      for (int32_t kk = s.contacts.row[i]; kk < s.contacts.row[i + 1]; ++kk) {
        const auto j = static_cast<size_t>(s.contacts.partner[static_cast<size_t>(kk)]);
        const double overlap = s.radius[i] + s.radius[j] - (s.x[j] - s.x[i]).norm();
        if (overlap > 0.5 * std::min(s.radius[i], s.radius[j])) {
          return HealthError{"overlap",
                             "overlap of particles " + std::to_string(s.id[i]) + " and " +
                                 std::to_string(s.id[j]) + " is " + std::to_string(overlap) +
                                 " m, beyond half the smaller radius: the time step is too " +
                                 "large or the stiffness too low for the impact speeds",
                             s.step, s.id[i], "overlap"};
        }
      }
      for (int32_t kk = s.contacts.wall_row[i]; kk < s.contacts.wall_row[i + 1]; ++kk) {
        const WallPlane& wall =
            model.walls[static_cast<size_t>(s.contacts.wall[static_cast<size_t>(kk)])];
        const double overlap = s.radius[i] - WallDistance(wall, s.x[i]);
        if (overlap > 0.5 * s.radius[i]) {
          return HealthError{"overlap",
                             "particle " + std::to_string(s.id[i]) + " overlaps wall " +
                                 wall.label + " by " + std::to_string(overlap) +
                                 " m, beyond half its radius (" + std::to_string(s.radius[i]) +
                                 " m), at t = " + std::to_string(s.time) + " s moving at " +
                                 std::to_string(s.v[i].norm()) + " m/s",
                             s.step, s.id[i], "overlap"};
        }
      }
    }
  }
  return std::nullopt;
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

}  // namespace segfill
