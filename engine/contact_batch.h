// The contact law, evaluated for a batch of contacts at once: Hertz normal
// force with a dashpot that never pulls, Mindlin tangential spring with
// Coulomb sliding, rolling resistance per the scene's model (none, the
// paper's mu_rol = alpha w^2, or EPSD). SI units throughout.
//
// The force stage (force_stage.cc) loads up to kContactLanes touching contacts, pair
// or wall, into a ContactBatch (structure of arrays), calls EvaluateContacts
// and reads the results back. The lanes are independent and every branch of
// the law is a select, so the compiler evaluates several contacts per
// instruction. On x86-64 the kernel is also compiled for x86-64-v3 (AVX2)
// and x86-64-v4 (AVX-512), and the widest the CPU runs is used (KernelIsa);
// all compute the same IEEE operations in the same order (the engine is
// built with -ffp-contract=off), so a run's result does not depend on the
// CPU it ran on. A test runs every variant the CPU has and compares bits.
#pragma once

#include <algorithm>
#include <cmath>

#include "impact_cycle.h"
#include "model.h"

namespace segfill {

// The instruction sets the contact kernel is compiled for: the x86-64
// baseline (SSE2; any other architecture's own), x86-64-v3 (AVX2, FMA
// unused) and x86-64-v4 (AVX-512).
enum class KernelIsa { kBaseline, kAvx2, kAvx512 };

// Whether this CPU runs the variant.
bool CpuRuns(KernelIsa isa);
// The variant EvaluateContacts uses: the widest this CPU runs, unless
// UseKernelIsa chose another.
KernelIsa ActiveKernelIsa();
// Makes EvaluateContacts use isa from now on (tests compare the variants);
// false, and nothing changed, when the CPU does not run it.
bool UseKernelIsa(KernelIsa isa);

// Contacts per batch: two AVX-512 or four AVX2 vectors of doubles per
// operation. 16 ran the yardstick 1.10-1.15x faster than 8 with AVX-512 (and
// as fast with AVX2), and 32 no faster than 16 (bench/RESULTS.md).
inline constexpr int kContactLanes = 16;

// Step constants of the contact laws, and the energy ledger's weights (s) of
// the two halves of a contact's dissipation (see ContactBatch::lost_damping).
struct StepConstants {
  double dt;                        // s
  double inv_dt;                    // 1/s
  double epsd_damping;              // EPSD rolling damping ratio
  double first_half_weight = 0.0;   // s, of this step's dissipative power
  double second_half_weight = 0.0;  // s, of the last step's forces at this step's velocities
  double spin_floor2 = 0.0;         // (rad/s)^2, rolling.spin_floor squared (paper's law)
  // impacts sub-cycled (engine/impact_cycle.h): the lanes' impact states
  // are read and updated; gravity, m/s^2, closes a wall contact
  bool sub_cycle_impacts = false;
  double gravity_x = 0.0, gravity_y = 0.0, gravity_z = 0.0;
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
// normal, overlap, R*, m*, the spin's contact-point velocity, the rolling arm,
// the limiter's share and EPSD's rolling inertia from these (vectorised, as
// the law itself).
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
  double inv_inertia_i = 1.0;             // 1/I_i, 1/(kg m^2) (EPSD)
  double inv_inertia_j = 1.0;             // 1/I_j, 1/(kg m^2) (EPSD)
  double mass_i = 1.0, mass_j = 1.0;      // kg (EPSD)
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
template <typename Scalar>
struct LaneVectorsOf {
  alignas(64) Scalar x[kContactLanes], y[kContactLanes], z[kContactLanes];
  template <typename Vector>
  void Set(int lane, const Vector& v) {
    x[lane] = v.x(), y[lane] = v.y(), z[lane] = v.z();
  }
  Vec3 Get(int lane) const { return {x[lane], y[lane], z[lane]}; }
};
using LaneVectors = LaneVectorsOf<double>;
using LaneFloatVectors = LaneVectorsOf<float>;  // (the energy ledger's records)
using LaneScalars = double[kContactLanes];
using LaneFloats = float[kContactLanes];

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
  // the impact cycle (engine/impact_cycle.h): each lane's state in the
  // contact list (null: not kept), which only the kernel's sub-cycle reads
  // and updates, and its steps left (-1: the explicit law), so that the
  // lanes on the explicit law are passed over without a load through the
  // pointer; cycled 1 for a lane the kernel sub-cycles, with the step's
  // mean normal force (N) in cycled_force
  alignas(64) LaneScalars impact_steps_left, cycled, cycled_force;
  ImpactCycle* impact_state[kContactLanes];
  // a pair lane's raw geometry (PairInput; is_pair 1), from which the kernel
  // sets its inputs above; a lane put in with its inputs has is_pair 0
  LaneVectors separation, spin_arms;
  alignas(64) LaneScalars is_pair, distance2, radius_i, radius_j, inv_mass_sum, busiest,
      inv_inertia_i, inv_inertia_j, mass_i, mass_j;
  // results (ContactOutput, lane by lane; sliding 1 or 0)
  LaneVectors tangential, rolling, force, arm;
  alignas(64) LaneScalars normal_force, damping, tangential_stored, rolling_stored, sliding,
      damping_power, friction_power, rolling_power;
  // the energy ledger (EvaluateContacts with kLedger). In: the contact's
  // dissipative forces of the last step, as its ledger record kept them
  // (zeros for a new contact): the normal then, the dashpot force, 1 if F_t
  // slid, F_t and the rolling moment; out, in their place, this step's, in
  // single precision (the record to keep). Out too: what the contact dissipated into
  // each account, J: the first half of this step's dissipative power
  // (StepConstants::first_half_weight), the second half of the last step's
  // (those forces at this step's velocities, second_half_weight), less what
  // the tangential (into the account of its sliding) and EPSD springs stored.
  LaneFloatVectors last_normal, last_tangential, last_rolling;
  alignas(64) LaneFloats last_damping, last_slide, last_pad;  // (pad: a record's padding)
  alignas(64) LaneScalars lost_damping, lost_friction, lost_rolling;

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
    if constexpr (kRolling == RollingKind::kEpsd)
      inv_inertia_i[l] = inv_inertia_j[l] = mass_i[l] = mass_j[l] = 1.0;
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
    const int l = AddInputs<kFriction, kRolling, false>(given, c, spring_in, rolling_spring_in);
    is_pair[l] = 1.0;
    separation.Set(l, in.separation);
    distance2[l] = in.distance2, radius_i[l] = in.radius_i, radius_j[l] = in.radius_j;
    inv_mass_sum[l] = in.inv_mass_sum;
    if constexpr (kFriction) spin_arms.Set(l, in.spin_arms);
    if constexpr (kRolling != RollingKind::kNone) busiest[l] = in.busiest;
    if constexpr (kRolling == RollingKind::kEpsd) {
      inv_inertia_i[l] = in.inv_inertia_i, inv_inertia_j[l] = in.inv_inertia_j;
      mass_i[l] = in.mass_i, mass_j[l] = in.mass_j;
    }
    return l;
  }

 private:
  // kGeometry: the normal, overlap, R*, m*, spin velocity, rolling arm,
  // limiter share and rolling inertia are given (else the kernel derives them)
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
      if constexpr (kGeometry) rolling_inertia[l] = in.rolling_inertia;
      rolling_friction[l] = c.rolling_friction;
      rolling_spring.Set(l, rolling_spring_in);
    }
    return l;
  }

 public:
  // lane l's results (always inlined: the force stage is past GCC's budget)
  [[gnu::always_inline]] ContactOutput Output(int l) const {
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
inline V3 Load(const LaneFloatVectors& v, int l) {
  return {static_cast<double>(v.x[l]), static_cast<double>(v.y[l]), static_cast<double>(v.z[l])};
}
inline void Store(LaneVectors& v, int l, V3 a) { v.x[l] = a.x, v.y[l] = a.y, v.z[l] = a.z; }
inline void Store(LaneFloatVectors& v, int l, V3 a) {
  v.x[l] = static_cast<float>(a.x), v.y[l] = static_cast<float>(a.y),
  v.z[l] = static_cast<float>(a.z);
}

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
// lanes' history springs, in the variant ActiveKernelIsa names. With kLedger
// it also gives what the springs stored and the dissipative forces' power
// (the energy ledger; without it those outputs are left as they were, and
// the forces, moments and springs are the same bits). Compiled once, in
// contact_batch.cc, for every combination of effects: with the engine's
// floating-point flags (no contraction into fused multiply-adds), whichever
// code calls it.
template <bool kFriction, RollingKind kRolling, bool kLedger = true>
void EvaluateContacts(const StepConstants& k, ContactBatch& b);

}  // namespace segfill
