// The contact law, evaluated for a batch of contacts at once: Hertz normal
// force with a dashpot that never pulls, Mindlin tangential spring with
// Coulomb sliding, rolling resistance per the scene's model (none, the
// paper's mu_rol = alpha w^2, or EPSD). SI units throughout.
//
// The force stage (step.cc) loads up to kContactLanes touching contacts, pair
// or wall, into a ContactBatch (structure of arrays), calls EvaluateContacts
// and reads the results back. The lanes are independent and every branch of
// the law is a select, so the compiler evaluates several contacts per
// instruction. On x86-64 the kernel is also compiled for x86-64-v3 (AVX2) and
// the loader picks the variant the CPU runs; both compute the same IEEE
// operations in the same order (the engine is built with -ffp-contract=off),
// so a run's result does not depend on the CPU it ran on.
#pragma once

#include <algorithm>
#include <cmath>

#include "model.h"

namespace segfill {

// Contacts per batch: two AVX2 vectors of doubles per operation.
inline constexpr int kContactLanes = 8;

// Step constants of the contact laws.
struct StepConstants {
  double dt;            // s
  double inv_dt;        // 1/s
  double epsd_damping;  // EPSD rolling damping ratio
};

// The geometry and kinematics of one contact, from body i's side.
// The fields an effect does not use stay zero.
struct ContactInput {
  Vec3 normal = Vec3::Zero();    // unit, from i towards j (or the wall)
  double overlap = 0.0;          // m, > 0
  Vec3 v_rel = Vec3::Zero();     // v_i - v_j (centres), m/s
  Vec3 v_spin = Vec3::Zero();    // tangential contact-point velocity from spin, m/s (friction)
  Vec3 w_rel = Vec3::Zero();     // w_i - w_j, rad/s
  double r_star = 0.0;           // m
  double m_star = 0.0;           // kg
  double r_roll = 0.0;           // m, arm of the paper's rolling moment
  double inv_inertia_sum = 0.0;  // 1/I_i + 1/I_j, 1/(kg m^2)
  double limit_share = 0.0;      // 1 / contacts of the busier body: the limiter's share
  double arm_inertia = 0.0;      // r_i / I_i - r_j / I_j: spin change per unit n x F_t, 1/(kg m)
  double rolling_inertia = 0.0;  // EPSD: [1/(I_i + m_i r_i^2) + 1/(I_j + m_j r_j^2)]^-1
};

// A pair contact as the contact stage finds it: the kernel derives the
// normal, overlap, R*, m*, the spin's contact-point velocity, the rolling arm
// and the limiter's share from these (vectorised, as the law itself).
struct PairInput {
  Vec3 separation = Vec3::Zero();         // x_j - x_i, m
  double distance2 = 0.0;                 // |x_j - x_i|^2 < (r_i + r_j)^2, m^2
  double radius_i = 0.0, radius_j = 0.0;  // m
  double inv_mass_sum = 0.0;              // 1/m_i + 1/m_j, 1/kg
  Vec3 spin_arms = Vec3::Zero();          // r_i w_i + r_j w_j, m/s (friction)
  double busiest = 1.0;                   // max(candidates of i, of j, 1) (rolling)
  Vec3 v_rel = Vec3::Zero();              // v_i - v_j, m/s
  Vec3 w_rel = Vec3::Zero();              // w_i - w_j, rad/s (rolling)
  double inv_inertia_sum = 0.0;           // 1/I_i + 1/I_j, 1/(kg m^2) (rolling)
  double arm_inertia = 0.0;               // r_i / I_i - r_j / I_j, 1/(kg m) (rolling)
  double rolling_inertia = 0.0;           // EPSD, as ContactInput's
};

// What one contact exerts on body i (body j gets the opposite force and
// rolling moment), and what its non-potential springs stored this step.
struct ContactOutput {
  double normal_force = 0.0;       // f_n >= 0, N, along -n
  double damping = 0.0;            // f_n - f_elastic, N (> 0 pushes apart)
  Vec3 tangential = Vec3::Zero();  // F_t, N
  Vec3 rolling = Vec3::Zero();     // rolling moment, N m
  double tangential_stored = 0.0;  // J, change of the Mindlin spring energy this step
  double rolling_stored = 0.0;     // J, change of the EPSD spring energy this step
  bool sliding = false;            // F_t sat on the Coulomb limit
  // power of the contact's dissipative forces and moments on both bodies at
  // the lane's velocities, W (<= 0 while they take energy out): the dashpots
  // and a sticking F_t; a sliding F_t; the rolling moment
  double damping_power = 0.0;
  double friction_power = 0.0;
  double rolling_power = 0.0;
  Vec3 force = Vec3::Zero();  // on body i, -f_n n + F_t, N
  Vec3 arm = Vec3::Zero();    // n x F_t, N: body i's torque is r_i arm + M, body j's r_j arm - M
};

// One vector quantity over the lanes of a batch.
struct LaneVectors {
  alignas(64) double x[kContactLanes], y[kContactLanes], z[kContactLanes];
  void Set(int lane, const Vec3& v) { x[lane] = v.x(), y[lane] = v.y(), z[lane] = v.z(); }
  Vec3 Get(int lane) const { return {x[lane], y[lane], z[lane]}; }
};
using LaneScalars = double[kContactLanes];

// Up to kContactLanes contacts: their inputs, the history springs they carry
// in and out, and the contact law's results. Value-initialise it
// (ContactBatch b{}): a lane's fields of effects that are off, and a pair
// lane's derived inputs before the kernel, are then zeros from the start.
struct ContactBatch {
  int count = 0;
  // inputs (ContactInput, lane by lane)
  LaneVectors normal, v_rel, v_spin, w_rel;
  alignas(64) LaneScalars overlap, r_star, m_star, r_roll, inv_inertia_sum, limit_share,
      arm_inertia, rolling_inertia;
  // the pair's coefficients (PairCoefficients, lane by lane)
  alignas(64) LaneScalars youngs_star, shear_star, damping_prefactor,
      tangential_damping_scale, friction, alpha, rolling_friction;
  // history, updated in place: tangential spring (m) and EPSD spring (N m)
  LaneVectors spring, rolling_spring;
  // a pair lane's raw geometry (PairInput; is_pair 1), from which the kernel
  // sets its inputs above; a lane put in with its inputs has is_pair 0
  LaneVectors separation, spin_arms;
  alignas(64) LaneScalars is_pair, distance2, radius_i, radius_j, inv_mass_sum, busiest;
  // results (ContactOutput, lane by lane; sliding 1 or 0)
  LaneVectors tangential, rolling, force, arm;
  alignas(64) LaneScalars normal_force, damping, tangential_stored, rolling_stored, sliding,
      damping_power, friction_power, rolling_power;

  // Puts a contact into the next lane with its inputs; returns the lane.
  // Only the fields of the effects on are written (as the kernel reads).
  template <bool kFriction, RollingKind kRolling>
  int Add(const ContactInput& in, const PairCoefficients& c, const Vec3& spring_in,
          const Vec3& rolling_spring_in) {
    const int l = AddInputs<kFriction, kRolling, true>(in, c, spring_in, rolling_spring_in);
    is_pair[l] = 0.0;
    // a geometry the kernel derives (and discards) without dividing by zero
    separation.Set(l, Vec3::Zero());
    distance2[l] = radius_i[l] = radius_j[l] = inv_mass_sum[l] = 1.0;
    if constexpr (kFriction) spin_arms.Set(l, Vec3::Zero());
    if constexpr (kRolling != RollingKind::kNone) busiest[l] = 1.0;
    return l;
  }

  // Puts a pair contact into the next lane, its inputs to be derived by the
  // kernel; returns the lane.
  template <bool kFriction, RollingKind kRolling>
  int AddPair(const PairInput& in, const PairCoefficients& c, const Vec3& spring_in,
              const Vec3& rolling_spring_in) {
    ContactInput given;
    given.v_rel = in.v_rel, given.w_rel = in.w_rel;
    given.inv_inertia_sum = in.inv_inertia_sum, given.arm_inertia = in.arm_inertia;
    given.rolling_inertia = in.rolling_inertia;
    const int l = AddInputs<kFriction, kRolling, false>(given, c, spring_in, rolling_spring_in);
    is_pair[l] = 1.0;
    separation.Set(l, in.separation);
    distance2[l] = in.distance2, radius_i[l] = in.radius_i, radius_j[l] = in.radius_j;
    inv_mass_sum[l] = in.inv_mass_sum;
    if constexpr (kFriction) spin_arms.Set(l, in.spin_arms);
    if constexpr (kRolling != RollingKind::kNone) busiest[l] = in.busiest;
    return l;
  }

 private:
  // kGeometry: the normal, overlap, R*, m*, spin velocity, rolling arm and
  // limiter share are given (else the kernel derives them)
  template <bool kFriction, RollingKind kRolling, bool kGeometry>
  int AddInputs(const ContactInput& in, const PairCoefficients& c, const Vec3& spring_in,
                const Vec3& rolling_spring_in) {
    const int l = count++;
    v_rel.Set(l, in.v_rel);
    youngs_star[l] = c.youngs_star, damping_prefactor[l] = c.damping_prefactor;
    if constexpr (kGeometry) {
      normal.Set(l, in.normal);
      overlap[l] = in.overlap, r_star[l] = in.r_star, m_star[l] = in.m_star;
      if constexpr (kFriction) v_spin.Set(l, in.v_spin);
      if constexpr (kRolling != RollingKind::kNone) {
        r_roll[l] = in.r_roll, limit_share[l] = in.limit_share;
      }
    }
    if constexpr (kFriction) {
      shear_star[l] = c.shear_star, tangential_damping_scale[l] = c.tangential_damping_scale;
      friction[l] = c.friction;
      spring.Set(l, spring_in);
    }
    if constexpr (kRolling != RollingKind::kNone) w_rel.Set(l, in.w_rel);
    if constexpr (kRolling == RollingKind::kPaper) {
      inv_inertia_sum[l] = in.inv_inertia_sum, arm_inertia[l] = in.arm_inertia;
      alpha[l] = c.alpha;
    }
    if constexpr (kRolling == RollingKind::kEpsd) {
      rolling_inertia[l] = in.rolling_inertia, rolling_friction[l] = c.rolling_friction;
      rolling_spring.Set(l, rolling_spring_in);
    }
    return l;
  }

 public:
  ContactOutput Output(int l) const {
    ContactOutput out;
    out.normal_force = normal_force[l];
    out.damping = damping[l];
    out.tangential = tangential.Get(l);
    out.rolling = rolling.Get(l);
    out.tangential_stored = tangential_stored[l];
    out.rolling_stored = rolling_stored[l];
    out.sliding = sliding[l] != 0.0;
    out.damping_power = damping_power[l];
    out.friction_power = friction_power[l];
    out.rolling_power = rolling_power[l];
    out.force = force.Get(l);
    out.arm = arm.Get(l);
    return out;
  }
};

namespace lane {

// A 3-vector of one lane, as plain doubles the vectoriser can follow.
struct V3 {
  double x, y, z;
};
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double Dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 Cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline V3 Select(bool c, V3 a, V3 b) { return {c ? a.x : b.x, c ? a.y : b.y, c ? a.z : b.z}; }
inline V3 Load(const LaneVectors& v, int l) { return {v.x[l], v.y[l], v.z[l]}; }
inline void Store(LaneVectors& v, int l, V3 a) { v.x[l] = a.x, v.y[l] = a.y, v.z[l] = a.z; }

// Keeps a history spring in the tangent plane of normal n, at its length.
inline V3 ProjectToTangentPlane(V3 n, V3 spring) {
  const double length2 = Dot(spring, spring);
  const double along = Dot(n, spring);
  const V3 projected = spring - along * n;
  // the contact turns little per step: rescale by 1/sqrt(1 - eps) with
  // eps = along^2/length^2, as a series while eps is small (error < 1e-16);
  // a zero spring stays zero
  const double ratio = along * along / length2;
  const double eps = length2 > 0.0 ? ratio : 0.0;
  const double exact = std::sqrt(1.0 / (1.0 - eps));
  const double series = 1.0 + eps * (0.5 + 0.375 * eps);
  const double scale = eps < 1e-6 ? series : (eps < 1.0 ? exact : 1.0);
  return scale * projected;
}

}  // namespace lane

// Evaluates the contact law on every lane of the batch and updates the
// lanes' history springs.
template <bool kFriction, RollingKind kRolling>
#if defined(__x86_64__)
[[gnu::target_clones("arch=x86-64-v3", "default")]]
#endif
void EvaluateContacts(const StepConstants& k, ContactBatch& b) {
  using lane::V3;
  const double dt = k.dt;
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
  }
  for (int l = 0; l < count; ++l) {
    const V3 n = lane::Load(b.normal, l);
    const double overlap = b.overlap[l], r_star = b.r_star[l];
    const double sqrt_rd = std::sqrt(r_star * overlap);
    const double s_n = 2.0 * b.youngs_star[l] * sqrt_rd;  // N/m
    const double f_elastic = 2.0 / 3.0 * s_n * overlap;   // (4/3) E* sqrt(R*) delta^1.5
    const V3 v_rel = lane::Load(b.v_rel, l);
    const double v_n = lane::Dot(v_rel, n);  // approach speed, m/s
    const double eta_n = b.damping_prefactor[l] * std::sqrt(s_n * b.m_star[l]);
    const double f_n = std::max(0.0, f_elastic + eta_n * v_n);
    b.normal_force[l] = f_n;
    b.damping[l] = f_n - f_elastic;
    // the springs' energy as measured at the end of the last step, at the
    // stiffness of the overlap then (delta - v_n dt): the tangential and EPSD
    // springs are not potentials (their stiffness follows the overlap), so
    // what they gain or lose by that is theirs to account, not the bodies'
    [[maybe_unused]] const double sqrt_rd_before =
        std::sqrt(r_star * std::max(0.0, overlap - v_n * dt));

    V3 f_t{0.0, 0.0, 0.0};
    double sliding = 0.0, tangential_stored = 0.0, rolling_stored = 0.0;
    if constexpr (kFriction) {
      const V3 v_t = v_rel - v_n * n + lane::Load(b.v_spin, l);
      V3 spring = lane::ProjectToTangentPlane(n, lane::Load(b.spring, l));
      const double s_t = 8.0 * b.shear_star[l] * sqrt_rd;
      const double stored_before =
          0.5 * (8.0 * b.shear_star[l] * sqrt_rd_before) * lane::Dot(spring, spring);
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
        const double per_rate = std::min(b.alpha[l] * std::sqrt(w2) * b.r_roll[l] * f_n,
                                         allowed / b.inv_inertia_sum[l]);
        moment = lane::Select(w2 > 0.0, (-per_rate) * w_r, moment);
      } else {
        // EPSD (Ai et al. 2011): spring k_r = 2.25 S_n mu_r^2 R*^2, plastic
        // at mu_r R* F_n, dashpot 2 zeta sqrt(I_r k_r) while elastic
        V3 rolling_spring = lane::ProjectToTangentPlane(n, lane::Load(b.rolling_spring, l));
        const double mu_r = b.rolling_friction[l];
        const double k_r = 2.25 * s_n * mu_r * mu_r * r_star * r_star;
        const double k_r_before = k_r * sqrt_rd_before / sqrt_rd;
        const double stored_before_ratio =
            0.5 * lane::Dot(rolling_spring, rolling_spring) / k_r_before;
        const double stored_before = k_r_before > 0.0 ? stored_before_ratio : 0.0;
        rolling_spring = rolling_spring - (k_r * dt) * w_r;
        const double m_max = mu_r * r_star * f_n;
        const double m2 = lane::Dot(rolling_spring, rolling_spring);
        const bool plastic = m2 > m_max * m_max;
        rolling_spring =
            lane::Select(plastic, (m_max / std::sqrt(m2)) * rolling_spring, rolling_spring);
        const double eta_r = 2.0 * k.epsd_damping * std::sqrt(b.rolling_inertia[l] * k_r);
        moment = lane::Select(plastic, rolling_spring, rolling_spring - eta_r * w_r);
        lane::Store(b.rolling_spring, l, rolling_spring);
        const double stored_ratio = 0.5 * lane::Dot(rolling_spring, rolling_spring) / k_r;
        rolling_stored = (k_r > 0.0 ? stored_ratio : 0.0) - stored_before;
      }
    }
    lane::Store(b.tangential, l, f_t);
    lane::Store(b.rolling, l, moment);
    lane::Store(b.force, l, (-f_n) * n + f_t);
    if constexpr (kFriction) lane::Store(b.arm, l, lane::Cross(n, f_t));
    // the dissipative forces' power on both bodies: the dashpot -damping n
    // against v_i - v_j, F_t against the contact point's velocity
    // v_rel + (r_i w_i + r_j w_j) x n, the moment against w_i - w_j
    b.damping_power[l] = -b.damping[l] * v_n;
    if constexpr (kFriction) {
      const double tangential_power = lane::Dot(f_t, v_rel + lane::Load(b.v_spin, l));
      b.damping_power[l] += (1.0 - sliding) * tangential_power;
      b.friction_power[l] = sliding * tangential_power;
    }
    if constexpr (kRolling != RollingKind::kNone)
      b.rolling_power[l] = lane::Dot(moment, lane::Load(b.w_rel, l));
    b.sliding[l] = sliding;
    b.tangential_stored[l] = tangential_stored;
    b.rolling_stored[l] = rolling_stored;
  }
}

}  // namespace segfill
