#include "contact_batch.h"

#include <atomic>

#include "impact_cycle.h"

namespace segfill {

bool CpuRuns(KernelIsa isa) {
#if defined(__x86_64__)
  __builtin_cpu_init();
  switch (isa) {
    case KernelIsa::kAvx512:
      return __builtin_cpu_supports("x86-64-v4");
    case KernelIsa::kAvx2:
      return __builtin_cpu_supports("x86-64-v3");
    case KernelIsa::kBaseline:
      return true;
  }
#endif
  return isa == KernelIsa::kBaseline;
}

namespace {

// read once per batch by every force-stage thread; set by the tests and the
// bench (--kernel)
std::atomic<KernelIsa>& Active() {
  static std::atomic<KernelIsa> active{CpuRuns(KernelIsa::kAvx512) ? KernelIsa::kAvx512
                                       : CpuRuns(KernelIsa::kAvx2) ? KernelIsa::kAvx2
                                                                   : KernelIsa::kBaseline};
  return active;
}

}  // namespace

KernelIsa ActiveKernelIsa() { return Active().load(std::memory_order_relaxed); }

bool UseKernelIsa(KernelIsa isa) {
  if (!CpuRuns(isa)) return false;
  Active().store(isa, std::memory_order_relaxed);
  return true;
}

// The variants of the kernel, one per instruction set (KernelIsa).
namespace kernel {

// The mean normal force of each lane whose impact is sub-cycled
// (engine/impact_cycle.h), and the lanes' cycle states in the list updated;
// a lane on the explicit law is passed over (cycled 0). A loop of scalars
// between the geometry and the law: few lanes are impacts at once, and a
// batch with none, as in a settled bed, costs one vectorised pass.
[[gnu::always_inline]] inline void SubCycleImpacts(const StepConstants& k, ContactBatch& b) {
  // without a dashpot the explicit law keeps the rebound (velocity Verlet
  // keeps the energy of an undamped impact)
  int to_cycle = 0;
  for (int l = 0; l < b.count; ++l) {
    b.cycled[l] = 0.0;
    to_cycle += static_cast<int>(b.impact_steps_left[l] >= 0.0) &
                static_cast<int>(b.damping_prefactor[l] != 0.0);
  }
  if (to_cycle == 0) return;
  const double g =
      std::sqrt(k.gravity_x * k.gravity_x + k.gravity_y * k.gravity_y + k.gravity_z * k.gravity_z);
  for (int l = 0; l < b.count; ++l) {
    if (b.impact_steps_left[l] < 0.0 || b.damping_prefactor[l] == 0.0) continue;
    const lane::V3 n = lane::Load(b.normal, l);
    const double v_n = lane::Dot(lane::Load(b.v_rel, l), n);
    const double e_star = b.youngs_star[l], r_star = b.r_star[l], m_star = b.m_star[l];
    const double stiffness = 2.0 * e_star * std::sqrt(r_star);  // S_n / sqrt(delta)
    // a wall does not fall: gravity closes the particle on it
    const double closing_gravity = k.gravity_x * n.x + k.gravity_y * n.y + k.gravity_z * n.z;
    const impact::NormalLaw law{stiffness * (2.0 / 3.0),
                                b.damping_prefactor[l] * std::sqrt(stiffness * m_star), m_star,
                                b.is_pair[l] != 0.0 ? 0.0 : closing_gravity};
    ImpactCycle& kept = *b.impact_state[l];
    double state[3] = {kept.offset, static_cast<double>(kept.steps_left),
                       static_cast<double>(kept.substeps)};
    const double force =
        impact::SubCycledForce(law, k.dt, b.overlap[l], v_n, g, e_star, r_star, state);
    kept = {state[0], static_cast<int32_t>(state[1]), static_cast<int32_t>(state[2])};
    b.cycled[l] = force >= 0.0 ? 1.0 : 0.0;
    b.cycled_force[l] = force;
  }
}

// The contact law on every lane of the batch, compiled into each variant
// below for its instruction set; with kLedger also what the springs stored
// and the dissipative forces' power; with kSpinFloor the paper's law held
// at rolling.spin_floor (a loop of its own, so that without a floor the
// paper's loop computes nothing of it).
template <bool kFriction, RollingKind kRolling, bool kLedger, bool kSpinFloor>
[[gnu::always_inline]] inline void EvaluateLanesOf(const StepConstants& k, ContactBatch& b) {
  using lane::V3;
  const double dt = k.dt;
  // read once: a load of k under a lane's condition (EPSD's dashpot acts
  // only while elastic) is a masked load GCC 12 cannot vectorise
  const double epsd_damping = k.epsd_damping;
  const int count = b.count;
  // plain loops: GCC 12 vectorises them (-fopt-info-vec), but gives up under
  // `omp simd`, which makes per-lane arrays of the V3 temporaries
  for (int l = 0; l < count; ++l) {
    // a pair lane's inputs from its geometry (a wall lane keeps its own)
    const bool pair = b.is_pair[l] != 0.0;
    const double dist = std::sqrt(b.distance2[l]);
    const double reach = b.radius_i[l] + b.radius_j[l];
    const V3 normal = (1.0 / dist) * lane::Load(b.separation, l);
    const double r_star = b.radius_i[l] * b.radius_j[l] / reach;
    lane::Store(b.normal, l, lane::Select(pair, normal, lane::Load(b.normal, l)));
    b.overlap[l] = pair ? reach - dist : b.overlap[l];
    b.r_star[l] = pair ? r_star : b.r_star[l];
    b.m_star[l] = pair ? 1.0 / b.inv_mass_sum[l] : b.m_star[l];
    if constexpr (kFriction) {
      const V3 v_spin = lane::Cross(lane::Load(b.spin_arms, l), normal);
      lane::Store(b.v_spin, l, lane::Select(pair, v_spin, lane::Load(b.v_spin, l)));
    }
    if constexpr (kRolling != RollingKind::kNone) {
      b.r_roll[l] = pair ? 2.0 * r_star : b.r_roll[l];
      b.limit_share[l] = pair ? 1.0 / b.busiest[l] : b.limit_share[l];
    }
    if constexpr (kRolling == RollingKind::kEpsd) {
      // each body's inertia about the contact point, I + m r^2, in series
      const double about_i = 1.0 / b.inv_inertia_i[l] + b.mass_i[l] * b.radius_i[l] * b.radius_i[l];
      const double about_j = 1.0 / b.inv_inertia_j[l] + b.mass_j[l] * b.radius_j[l] * b.radius_j[l];
      const double in_series = about_i * about_j / (about_i + about_j);
      b.rolling_inertia[l] = pair ? in_series : b.rolling_inertia[l];
    }
  }
  if (k.sub_cycle_impacts) SubCycleImpacts(k, b);
  for (int l = 0; l < count; ++l) {
    const V3 n = lane::Load(b.normal, l);
    const double overlap = b.overlap[l], r_star = b.r_star[l];
    const double sqrt_rd = std::sqrt(r_star * overlap);
    const double s_n = 2.0 * b.youngs_star[l] * sqrt_rd;  // N/m
    const double f_elastic = 2.0 / 3.0 * s_n * overlap;   // (4/3) E* sqrt(R*) delta^1.5
    const V3 v_rel = lane::Load(b.v_rel, l);
    const double v_n = lane::Dot(v_rel, n);  // approach speed, m/s
    const double eta_n = b.damping_prefactor[l] * std::sqrt(s_n * b.m_star[l]);
    const double f_explicit = std::max(0.0, f_elastic + eta_n * v_n);
    const double f_n = b.cycled[l] != 0.0 ? b.cycled_force[l] : f_explicit;
    b.normal_force[l] = f_n;
    b.damping[l] = f_n - f_elastic;
    // the springs' energy as measured at the end of the last step, at the
    // stiffness of the overlap then (delta - v_n dt): the tangential and EPSD
    // springs are not potentials (their stiffness follows the overlap), so
    // what they gain or lose by that is theirs to account, not the bodies'
    [[maybe_unused]] const double sqrt_rd_before =
        kLedger ? std::sqrt(r_star * std::max(0.0, overlap - v_n * dt)) : 0.0;

    V3 f_t{0.0, 0.0, 0.0};
    double sliding = 0.0, tangential_stored = 0.0, rolling_stored = 0.0;
    if constexpr (kFriction) {
      const V3 v_t = v_rel - v_n * n + lane::Load(b.v_spin, l);
      V3 spring = lane::ProjectToTangentPlane(n, lane::Load(b.spring, l));
      const double s_t = 8.0 * b.shear_star[l] * sqrt_rd;
      [[maybe_unused]] const double stored_before =
          kLedger ? 0.5 * (8.0 * b.shear_star[l] * sqrt_rd_before) * lane::Dot(spring, spring)
                  : 0.0;
      spring = spring + dt * v_t;
      const double eta_t = eta_n * b.tangential_damping_scale[l];  // c0 sqrt(s_t m*)
      const V3 f_trial = (-s_t) * spring - eta_t * v_t;
      const double f_t_max = b.friction[l] * f_n;
      const double f_t2 = lane::Dot(f_trial, f_trial);
      // sliding: the force sits on the Coulomb limit and the spring holds it
      const bool slides = f_t2 > f_t_max * f_t_max;
      const V3 f_limit = (f_t_max / std::sqrt(f_t2)) * f_trial;
      f_t = lane::Select(slides, f_limit, f_trial);
      spring = lane::Select(slides, (-1.0 / s_t) * f_t, spring);
      lane::Store(b.spring, l, spring);
      sliding = slides ? 1.0 : 0.0;
      if constexpr (kLedger)
        tangential_stored = 0.5 * s_t * lane::Dot(spring, spring) - stored_before;
    }

    V3 moment{0.0, 0.0, 0.0};
    if constexpr (kRolling != RollingKind::kNone) {
      const V3 w_rel = lane::Load(b.w_rel, l);
      const V3 w_r = w_rel - lane::Dot(n, w_rel) * n;  // spin about n removed
      if constexpr (kRolling == RollingKind::kPaper) {
        // M = alpha |w_r|^2 R |F_n|, capped so that it cannot reverse w_r in
        // one step, even with every other contact of the body pushing the
        // same way. Per unit |w_r| (M = m |w_r|): m = alpha |w_r| R F_n, and
        // the cap is the rate at which |w_r| may fall, share |w_r|/dt less
        // what friction already takes, over the inertia sum.
        const double w2 = lane::Dot(w_r, w_r);
        double allowed = b.limit_share[l] * k.inv_dt;  // 1/s^2 per rad/s
        if constexpr (kFriction) {
          const double slowing = -b.arm_inertia[l] * lane::Dot(lane::Cross(n, f_t), w_r) / w2;
          allowed = std::max(0.0, allowed - std::max(0.0, slowing));
        }
        // below rolling.spin_floor the coefficient holds at alpha floor^2:
        // per unit |w_r|, alpha floor^2 / |w_r| (the limiter stops the rest)
        double spin = std::sqrt(w2);
        if constexpr (kSpinFloor) spin = std::max(spin, k.spin_floor2 / spin);
        const double per_rate =
            std::min(b.alpha[l] * spin * b.r_roll[l] * f_n, allowed / b.inv_inertia_sum[l]);
        moment = lane::Select(w2 > 0.0, (-per_rate) * w_r, moment);
        if constexpr (kSpinFloor) {
          // with the floor, twisting (spin about n, which neither the
          // paper's law nor friction resists) meets the same constant
          // coefficient alpha floor^2, under the same limiter
          const V3 w_n = lane::Dot(n, w_rel) * n;
          const double twist2 = lane::Dot(w_n, w_n);
          const double per_twist =
              std::min(b.alpha[l] * k.spin_floor2 / std::sqrt(twist2) * b.r_roll[l] * f_n,
                       b.limit_share[l] * k.inv_dt / b.inv_inertia_sum[l]);
          moment = lane::Select(twist2 > 0.0, moment - per_twist * w_n, moment);
        }
      } else {
        // EPSD (Ai et al. 2011): spring k_r = 2.25 S_n mu_r^2 R*^2, plastic
        // at mu_r R* F_n, dashpot 2 zeta sqrt(I_r k_r) while elastic
        V3 rolling_spring = lane::ProjectToTangentPlane(n, lane::Load(b.rolling_spring, l));
        const double mu_r = b.rolling_friction[l];
        const double k_r = 2.25 * s_n * mu_r * mu_r * r_star * r_star;
        double stored_before = 0.0;
        if constexpr (kLedger) {
          const double k_r_before = k_r * sqrt_rd_before / sqrt_rd;
          const double stored_before_ratio =
              0.5 * lane::Dot(rolling_spring, rolling_spring) / k_r_before;
          stored_before = k_r_before > 0.0 ? stored_before_ratio : 0.0;
        }
        rolling_spring = rolling_spring - (k_r * dt) * w_r;
        const double m_max = mu_r * r_star * f_n;
        const double m2 = lane::Dot(rolling_spring, rolling_spring);
        const bool plastic = m2 > m_max * m_max;
        rolling_spring =
            lane::Select(plastic, (m_max / std::sqrt(m2)) * rolling_spring, rolling_spring);
        const double eta_r = 2.0 * epsd_damping * std::sqrt(b.rolling_inertia[l] * k_r);
        moment = lane::Select(plastic, rolling_spring, rolling_spring - eta_r * w_r);
        lane::Store(b.rolling_spring, l, rolling_spring);
        if constexpr (kLedger) {
          const double stored_ratio = 0.5 * lane::Dot(rolling_spring, rolling_spring) / k_r;
          rolling_stored = (k_r > 0.0 ? stored_ratio : 0.0) - stored_before;
        }
      }
    }
    lane::Store(b.tangential, l, f_t);
    lane::Store(b.rolling, l, moment);
    lane::Store(b.force, l, (-f_n) * n + f_t);
    if constexpr (kFriction) lane::Store(b.arm, l, lane::Cross(n, f_t));
    b.sliding[l] = sliding;
    if constexpr (kLedger) {
      // the dissipative forces' power on both bodies: the dashpot -damping n
      // against v_i - v_j, F_t against the contact point's velocity
      // v_rel + (r_i w_i + r_j w_j) x n, the moment against w_i - w_j
      b.damping_power[l] = -b.damping[l] * v_n;
      b.tangential_stored[l] = tangential_stored;
      b.rolling_stored[l] = rolling_stored;
      // and the last step's forces at this step's velocities: the dashpot
      // along the normal then, F_t against the contact point's velocity
      // about that normal (a wall's normal does not turn: its v_spin)
      const double weight = k.first_half_weight, last_weight = k.second_half_weight;
      const V3 last_n = lane::Load(b.last_normal, l);
      double lost_damping =
          weight * b.damping[l] * v_n +
          last_weight * static_cast<double>(b.last_damping[l]) * lane::Dot(last_n, v_rel);
      if constexpr (kFriction) {
        const double tangential_power = lane::Dot(f_t, v_rel + lane::Load(b.v_spin, l));
        b.damping_power[l] += (1.0 - sliding) * tangential_power;
        b.friction_power[l] = sliding * tangential_power;
        const bool pair = b.is_pair[l] != 0.0;
        const V3 last_v_spin = lane::Select(pair, lane::Cross(lane::Load(b.spin_arms, l), last_n),
                                            lane::Load(b.v_spin, l));
        const double last_power = lane::Dot(lane::Load(b.last_tangential, l), v_rel + last_v_spin);
        const auto last_slide = static_cast<double>(b.last_slide[l]);
        const double lost_tangential = weight * tangential_power + tangential_stored;
        lost_damping -=
            (1.0 - sliding) * lost_tangential + (1.0 - last_slide) * last_weight * last_power;
        b.lost_friction[l] = -(sliding * lost_tangential + last_slide * last_weight * last_power);
      }
      b.lost_damping[l] = lost_damping;
      if constexpr (kRolling != RollingKind::kNone) {
        const V3 w_rel = lane::Load(b.w_rel, l);
        b.rolling_power[l] = lane::Dot(moment, w_rel);
        b.lost_rolling[l] =
            -(weight * b.rolling_power[l] +
              last_weight * lane::Dot(lane::Load(b.last_rolling, l), w_rel) + rolling_stored);
      }
    }
  }
  if constexpr (kLedger) {
    // this step's records, in place of the last ones (a loop of its own: in
    // the one above, GCC 12 vectorised none of it)
    for (int l = 0; l < count; ++l) {
      lane::Store(b.last_normal, l, lane::Load(b.normal, l));
      b.last_damping[l] = static_cast<float>(b.damping[l]);
      b.last_slide[l] = static_cast<float>(b.sliding[l]);
      if constexpr (kFriction) lane::Store(b.last_tangential, l, lane::Load(b.tangential, l));
      if constexpr (kRolling != RollingKind::kNone)
        lane::Store(b.last_rolling, l, lane::Load(b.rolling, l));
    }
  }
}

template <bool kFriction, RollingKind kRolling, bool kLedger>
[[gnu::always_inline]] inline void EvaluateLanes(const StepConstants& k, ContactBatch& b) {
  if constexpr (kRolling == RollingKind::kPaper) {
    if (k.spin_floor2 > 0.0) return EvaluateLanesOf<kFriction, kRolling, kLedger, true>(k, b);
  }
  EvaluateLanesOf<kFriction, kRolling, kLedger, false>(k, b);
}

template <bool kFriction, RollingKind kRolling, bool kLedger>
void EvaluateBaseline(const StepConstants& k, ContactBatch& b) {
  EvaluateLanes<kFriction, kRolling, kLedger>(k, b);
}

#if defined(__x86_64__)
template <bool kFriction, RollingKind kRolling, bool kLedger>
[[gnu::target("arch=x86-64-v3")]] void EvaluateAvx2(const StepConstants& k, ContactBatch& b) {
  EvaluateLanes<kFriction, kRolling, kLedger>(k, b);
}

template <bool kFriction, RollingKind kRolling, bool kLedger>
[[gnu::target("arch=x86-64-v4")]] void EvaluateAvx512(const StepConstants& k, ContactBatch& b) {
  EvaluateLanes<kFriction, kRolling, kLedger>(k, b);
}
#endif

}  // namespace kernel

template <bool kFriction, RollingKind kRolling, bool kLedger>
void EvaluateContacts(const StepConstants& k, ContactBatch& b) {
#if defined(__x86_64__)
  switch (ActiveKernelIsa()) {
    case KernelIsa::kAvx512:
      return kernel::EvaluateAvx512<kFriction, kRolling, kLedger>(k, b);
    case KernelIsa::kAvx2:
      return kernel::EvaluateAvx2<kFriction, kRolling, kLedger>(k, b);
    case KernelIsa::kBaseline:
      break;
  }
#endif
  kernel::EvaluateBaseline<kFriction, kRolling, kLedger>(k, b);
}

// every combination of effects the force stage is specialised on
#define SEGFILL_EVALUATE_CONTACTS(kFriction, kRolling)                                            \
  template void EvaluateContacts<kFriction, kRolling, true>(const StepConstants&, ContactBatch&); \
  template void EvaluateContacts<kFriction, kRolling, false>(const StepConstants&, ContactBatch&);
SEGFILL_EVALUATE_CONTACTS(false, RollingKind::kNone)
SEGFILL_EVALUATE_CONTACTS(true, RollingKind::kNone)
SEGFILL_EVALUATE_CONTACTS(false, RollingKind::kPaper)
SEGFILL_EVALUATE_CONTACTS(true, RollingKind::kPaper)
SEGFILL_EVALUATE_CONTACTS(false, RollingKind::kEpsd)
SEGFILL_EVALUATE_CONTACTS(true, RollingKind::kEpsd)
#undef SEGFILL_EVALUATE_CONTACTS

}  // namespace segfill
