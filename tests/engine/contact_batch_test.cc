#include "contact_batch.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>

#include "contact_laws.h"

namespace segfill {
namespace {

constexpr StepConstants kStep{1e-5, 1e5, 0.3};

PairCoefficients Glass() {
  PairCoefficients c;
  c.youngs_star = 2.6e9;
  c.shear_star = 1.1e9;
  c.damping_prefactor = 0.5;
  c.tangential_damping_scale = std::sqrt(4.0 * 1.1e9 / 2.6e9);
  c.friction = 0.3;
  c.alpha = 0.02;
  c.rolling_friction = 0.1;
  return c;
}

// A contact of two 4 mm spheres, 1 um deep, moving and spinning.
ContactInput Touching(double overlap) {
  ContactInput in;
  in.normal = Vec3(0.6, 0.0, 0.8);
  in.overlap = overlap;
  in.v_rel = Vec3(0.01, -0.02, 0.005);
  in.v_spin = Vec3(0.003, 0.001, -0.002).cross(in.normal);  // tangential, as (r w) x n
  in.w_rel = Vec3(1.0, -2.0, 0.5);
  in.r_star = 0.001;
  in.m_star = 3e-5;
  in.r_roll = 0.002;
  in.inv_inertia_sum = 2e8;
  in.limit_share = 0.25;
  in.arm_inertia = 1e5;
  in.rolling_inertia = 1e-9;
  return in;
}

template <bool kFriction, RollingKind kRolling>
ContactOutput EvaluateOne(const ContactInput& in, const PairCoefficients& c, Vec3* spring) {
  ContactBatch b{};
  b.Add<kFriction, kRolling>(in, c, *spring, Vec3::Zero());
  EvaluateContacts<kFriction, kRolling>(kStep, b);
  *spring = b.spring.Get(0);
  return b.Output(0);
}

TEST(ContactBatch, AtRestTheNormalForceIsHertz) {
  ContactInput in = Touching(1e-6);
  in.v_rel.setZero(), in.v_spin.setZero(), in.w_rel.setZero();
  Vec3 spring = Vec3::Zero();
  const ContactOutput out = EvaluateOne<true, RollingKind::kPaper>(in, Glass(), &spring);
  EXPECT_DOUBLE_EQ(out.normal_force, contact::HertzForce(2.6e9, 0.001, 1e-6));
  EXPECT_EQ(out.damping, 0.0);
  EXPECT_EQ(out.tangential, Vec3::Zero());
  EXPECT_EQ(out.rolling, Vec3::Zero());  // w_r = 0: no rolling moment, no 0/0
  EXPECT_FALSE(out.sliding);
}

TEST(ContactBatch, TheDashpotNeverPulls) {
  ContactInput in = Touching(1e-9);
  in.v_rel = -5.0 * in.normal;  // separating fast: elastic + viscous < 0
  Vec3 spring = Vec3::Zero();
  const ContactOutput out = EvaluateOne<false, RollingKind::kNone>(in, Glass(), &spring);
  EXPECT_EQ(out.normal_force, 0.0);
  EXPECT_DOUBLE_EQ(out.damping, -contact::HertzForce(2.6e9, 0.001, 1e-9));
}

TEST(ContactBatch, ASlidingContactSitsOnTheCoulombLimit) {
  const ContactInput in = Touching(1e-6);
  // a stretched spring far beyond mu f_n / S_t
  Vec3 spring = 1e-3 * in.normal.cross(Vec3::UnitY()).normalized();
  const ContactOutput out = EvaluateOne<true, RollingKind::kNone>(in, Glass(), &spring);
  ASSERT_TRUE(out.sliding);
  EXPECT_NEAR(out.tangential.norm(), 0.3 * out.normal_force, 1e-12 * out.normal_force);
  EXPECT_NEAR(out.tangential.dot(in.normal), 0.0, 1e-12 * out.normal_force);
  // the spring holds the force: F_t = -S_t xi
  const double s_t = contact::MindlinTangentialStiffness(1.1e9, 0.001, 1e-6);
  EXPECT_LT((out.tangential + s_t * spring).norm(), 1e-12 * out.normal_force);
}

TEST(ContactBatch, ThePapersRollingMomentIsAlphaOmegaSquaredRFn) {
  ContactInput in = Touching(1e-6);
  in.w_rel = Vec3(0.0, 0.3, 0.0);  // normal to n: all of it rolls
  in.limit_share = 1e6;            // the one-step cap far away
  Vec3 spring = Vec3::Zero();
  const ContactOutput out = EvaluateOne<false, RollingKind::kPaper>(in, Glass(), &spring);
  const Vec3 w_r = in.w_rel - in.normal * in.normal.dot(in.w_rel);
  const double expected = 0.02 * w_r.squaredNorm() * in.r_roll * out.normal_force;
  EXPECT_NEAR(out.rolling.norm(), expected, 1e-12 * expected);
  EXPECT_NEAR(out.rolling.normalized().dot(w_r.normalized()), -1.0, 1e-12);
}

// The power of the dissipative forces, which the force stage books: the
// dashpot -eta v_n^2 (eta = c0 sqrt(S_n m*)), a sliding contact's friction
// -mu f_n |v_t|, the paper's rolling moment -alpha |w_r|^3 R f_n.
TEST(ContactBatch, TheDissipativePowerIsTheRateOfWorkOfTheDissipativeForces) {
  const PairCoefficients c = Glass();
  ContactInput in = Touching(1e-6);
  in.v_rel = 0.01 * in.normal + Vec3(0.0, 0.5, 0.0);  // approaching at 1 cm/s, sliding at 0.5 m/s
  in.v_spin.setZero();
  in.w_rel = Vec3(0.0, 0.3, 0.0);  // normal to n
  in.limit_share = 1e6;            // the rolling cap far away
  Vec3 spring = Vec3::Zero();
  const ContactOutput out = EvaluateOne<true, RollingKind::kPaper>(in, c, &spring);
  const double v_n = 0.01;
  const double stiffness = contact::HertzNormalStiffness(c.youngs_star, in.r_star, in.overlap);
  const double eta = c.damping_prefactor * std::sqrt(stiffness * in.m_star);
  ASSERT_TRUE(out.sliding);
  EXPECT_NEAR(out.damping_power, -eta * v_n * v_n, 1e-9 * eta * v_n * v_n);
  const Vec3 v_t = in.v_rel - v_n * in.normal;
  const double sliding = c.friction * out.normal_force * v_t.norm();
  EXPECT_NEAR(out.friction_power, -sliding, 1e-9 * sliding);
  const double rolling = c.alpha * std::pow(0.3, 3) * in.r_roll * out.normal_force;
  EXPECT_NEAR(out.rolling_power, -rolling, 1e-9 * rolling);

  // sticking, the tangential force's power is the damping's
  in.v_rel = 0.01 * in.normal + Vec3(0.0, 1e-6, 0.0);
  spring.setZero();
  const ContactOutput stick = EvaluateOne<true, RollingKind::kNone>(in, c, &spring);
  ASSERT_FALSE(stick.sliding);
  EXPECT_EQ(stick.friction_power, 0.0);
  EXPECT_EQ(stick.rolling_power, 0.0);
  const double tangential = stick.tangential.dot(in.v_rel);
  EXPECT_NEAR(stick.damping_power, -eta * v_n * v_n + tangential, 1e-9 * eta * v_n * v_n);
  EXPECT_LT(tangential, 0.0);
}

// The energy ledger's bookings per lane: this step's dissipative power at
// the first half's weight, the last step's forces (the lane's ledger record)
// at this step's velocities at the second half's, less what the springs
// stored; a pair's contact point spins about the normal of the last step, a
// wall's (whose normal does not turn) about its own.
TEST(ContactBatch, TheLedgerBooksThisStepsFirstHalfAndTheLastStepsSecondHalf) {
  const PairCoefficients c = Glass();
  StepConstants step = kStep;
  step.first_half_weight = 2e-6, step.second_half_weight = 3e-6;  // s
  ContactBatch b{};
  PairInput pair;
  pair.separation = Vec3(0.0024, 0.0, 0.0032);  // 4 mm apart, 1 um deep for two 2 mm radii
  pair.distance2 = pair.separation.squaredNorm();
  pair.radius_i = pair.radius_j = 0.5 * (0.004 + 1e-6);
  pair.inv_mass_sum = 1.0 / 3e-5;
  pair.spin_arms = Vec3(0.003, 0.001, -0.002);
  pair.v_rel = Vec3(0.01, -0.02, 0.005);
  pair.w_rel = Vec3(1.0, -2.0, 0.5);
  pair.inv_inertia_sum = 2e8, pair.arm_inertia = 1e5;
  b.AddPair<true, RollingKind::kPaper>(pair, c, Vec3::Zero(), Vec3::Zero());
  const ContactInput wall = Touching(1e-6);
  b.Add<true, RollingKind::kPaper>(wall, c, Vec3::Zero(), Vec3::Zero());
  // the last step's records: the pair's normal turned from its present one
  // (0.6, 0, 0.8), its F_t slid; the wall's stuck
  const Eigen::Vector3f last_normal[2] = {Eigen::Vector3f(0.64f, 0.0f, 0.768f),
                                          Eigen::Vector3f(0.6f, 0.0f, 0.8f)};
  const Eigen::Vector3f last_tangential[2] = {Eigen::Vector3f(-1e-3f, 2e-3f, 0.8e-3f),
                                              Eigen::Vector3f(2e-3f, -1e-3f, -1.5e-3f)};
  const Eigen::Vector3f last_rolling[2] = {Eigen::Vector3f(1e-7f, -2e-7f, 0.0f),
                                           Eigen::Vector3f(-3e-7f, 1e-7f, 2e-7f)};
  const float last_damping[2] = {4e-3f, -2e-3f}, last_slide[2] = {1.0f, 0.0f};
  for (int l = 0; l < 2; ++l) {
    b.last_normal.Set(l, last_normal[l]);
    b.last_tangential.Set(l, last_tangential[l]);
    b.last_rolling.Set(l, last_rolling[l]);
    b.last_damping[l] = last_damping[l], b.last_slide[l] = last_slide[l];
  }
  EvaluateContacts<true, RollingKind::kPaper>(step, b);
  const Vec3 v_rel[2] = {pair.v_rel, wall.v_rel}, w_rel[2] = {pair.w_rel, wall.w_rel};
  const Vec3 last_spin[2] = {pair.spin_arms.cross(last_normal[0].cast<double>()), wall.v_spin};
  for (int l = 0; l < 2; ++l) {
    const ContactOutput out = b.Output(l);
    const double last_tangential_power =
        last_tangential[l].cast<double>().dot(v_rel[l] + last_spin[l]);
    const double last_damping_power =
        -static_cast<double>(last_damping[l]) * last_normal[l].cast<double>().dot(v_rel[l]);
    const double slid = last_slide[l], slides = out.sliding ? 1.0 : 0.0;
    const double damping = -2e-6 * out.damping_power - (1.0 - slides) * out.tangential_stored -
                           3e-6 * (last_damping_power + (1.0 - slid) * last_tangential_power);
    const double friction = -2e-6 * out.friction_power - slides * out.tangential_stored -
                            3e-6 * slid * last_tangential_power;
    const double rolling = -2e-6 * out.rolling_power - out.rolling_stored -
                           3e-6 * last_rolling[l].cast<double>().dot(w_rel[l]);
    const double scale = 1e-12 * (std::abs(damping) + std::abs(friction) + std::abs(rolling));
    EXPECT_NEAR(b.lost_damping[l], damping, scale) << "lane " << l;
    EXPECT_NEAR(b.lost_friction[l], friction, scale) << "lane " << l;
    EXPECT_NEAR(b.lost_rolling[l], rolling, scale) << "lane " << l;
    // the second half is no rounding: each account's share differs from the first half's
    EXPECT_GT(std::abs(b.lost_damping[l] + 2e-6 * out.damping_power), 1e3 * scale);
  }
}

TEST(ContactBatch, ALanesResultDoesNotDependOnItsLaneOrNeighbours) {
  const PairCoefficients c = Glass();
  const ContactInput probe = Touching(2e-6);
  const Vec3 spring_in(1e-7, 2e-7, -1.5e-7);
  ContactBatch alone{};
  alone.Add<true, RollingKind::kEpsd>(probe, c, spring_in, Vec3::Zero());
  EvaluateContacts<true, RollingKind::kEpsd>(kStep, alone);

  ContactBatch full{};
  for (int l = 0; l < kContactLanes; ++l) {
    const bool is_probe = l == 5;
    ContactInput other = Touching(1e-7 * (l + 1));
    other.w_rel *= -3.0 * l;
    full.Add<true, RollingKind::kEpsd>(is_probe ? probe : other, c,
                                       is_probe ? spring_in : Vec3(1e-6, 0, 0), Vec3::Zero());
  }
  EvaluateContacts<true, RollingKind::kEpsd>(kStep, full);
  const ContactOutput a = alone.Output(0), b = full.Output(5);
  EXPECT_EQ(a.normal_force, b.normal_force);
  EXPECT_EQ(a.damping, b.damping);
  EXPECT_EQ(a.tangential, b.tangential);
  EXPECT_EQ(a.rolling, b.rolling);
  EXPECT_EQ(a.tangential_stored, b.tangential_stored);
  EXPECT_EQ(a.rolling_stored, b.rolling_stored);
  EXPECT_EQ(alone.spring.Get(0), full.spring.Get(5));
  EXPECT_EQ(alone.rolling_spring.Get(0), full.rolling_spring.Get(5));
}

TEST(ContactBatch, APairLaneDerivesTheInputsOfItsGeometry) {
  // spheres of 3 and 5 mm radius, 10 um deep, masses 0.3 and 1.4 g
  const double r_i = 0.003, r_j = 0.005, m_i = 3e-4, m_j = 1.4e-3;
  const Vec3 d = (r_i + r_j - 1e-5) * Vec3(2.0, -1.0, 2.0).normalized();
  const Vec3 w_i(3.0, 1.0, -2.0), w_j(-1.0, 4.0, 0.5);
  PairInput raw;
  raw.separation = d;
  raw.distance2 = d.squaredNorm();
  raw.radius_i = r_i, raw.radius_j = r_j;
  raw.inv_mass_sum = 1.0 / m_i + 1.0 / m_j;
  raw.spin_arms = r_i * w_i + r_j * w_j;
  raw.busiest = 4.0;
  raw.v_rel = Vec3(0.02, 0.01, -0.03);
  raw.w_rel = w_i - w_j;
  raw.inv_inertia_sum = 1e7, raw.arm_inertia = 2e3;
  ContactInput given = Touching(0.0);  // what the wall path is handed
  given.normal = d.normalized();
  given.overlap = 1e-5;
  given.r_star = r_i * r_j / (r_i + r_j);
  given.m_star = m_i * m_j / (m_i + m_j);
  given.v_rel = raw.v_rel, given.w_rel = raw.w_rel;
  given.v_spin = raw.spin_arms.cross(given.normal);
  given.r_roll = 2.0 * given.r_star;
  given.limit_share = 0.25;
  given.inv_inertia_sum = raw.inv_inertia_sum, given.arm_inertia = raw.arm_inertia;
  ContactBatch b{};
  b.Add<true, RollingKind::kPaper>(given, Glass(), Vec3::Zero(), Vec3::Zero());
  b.AddPair<true, RollingKind::kPaper>(raw, Glass(), Vec3::Zero(), Vec3::Zero());
  EvaluateContacts<true, RollingKind::kPaper>(kStep, b);
  // the lane handed its inputs keeps them
  EXPECT_EQ(b.normal.Get(0), given.normal);
  EXPECT_EQ(b.overlap[0], given.overlap);
  EXPECT_EQ(b.v_spin.Get(0), given.v_spin);
  EXPECT_EQ(b.limit_share[0], given.limit_share);
  EXPECT_NEAR((b.normal.Get(1) - given.normal).norm(), 0.0, 1e-15);
  EXPECT_NEAR(b.overlap[1], 1e-5, 1e-17);
  EXPECT_DOUBLE_EQ(b.r_star[1], given.r_star);
  EXPECT_DOUBLE_EQ(b.m_star[1], given.m_star);
  EXPECT_DOUBLE_EQ(b.r_roll[1], given.r_roll);
  EXPECT_EQ(b.limit_share[1], 0.25);
  EXPECT_NEAR((b.v_spin.Get(1) - given.v_spin).norm(), 0.0, 1e-15);
  const ContactOutput a = b.Output(0), p = b.Output(1);
  EXPECT_NEAR(p.normal_force, a.normal_force, 1e-9 * a.normal_force);
  EXPECT_NEAR((p.tangential - a.tangential).norm(), 0.0, 1e-9 * a.normal_force);
  EXPECT_NEAR((p.rolling - a.rolling).norm(), 0.0, 1e-9 * a.rolling.norm());
}

// EPSD's dashpot acts on the bodies' inertias about the contact point in
// series, [1/(I_i + m_i r_i^2) + 1/(I_j + m_j r_j^2)]^-1, which the kernel
// derives for a pair lane; a wall lane keeps the one it was handed.
TEST(ContactBatch, APairLaneDerivesItsRollingInertia) {
  const double r_i = 0.003, r_j = 0.005, m_i = 3e-4, m_j = 1.4e-3;
  const double inertia_i = 0.4 * m_i * r_i * r_i, inertia_j = 0.4 * m_j * r_j * r_j;  // kg m^2
  const Vec3 d = (r_i + r_j - 1e-5) * Vec3(1.0, 2.0, -2.0).normalized();
  PairInput raw;
  raw.separation = d;
  raw.distance2 = d.squaredNorm();
  raw.radius_i = r_i, raw.radius_j = r_j;
  raw.inv_mass_sum = 1.0 / m_i + 1.0 / m_j;
  raw.v_rel = Vec3(0.02, 0.01, -0.03);
  raw.w_rel = Vec3(3.0, -1.0, 0.5);
  raw.inv_inertia_i = 1.0 / inertia_i, raw.inv_inertia_j = 1.0 / inertia_j;
  raw.mass_i = m_i, raw.mass_j = m_j;
  ContactInput wall = Touching(1e-6);
  wall.rolling_inertia = 2.5e-9;
  ContactBatch b{};
  b.AddPair<true, RollingKind::kEpsd>(raw, Glass(), Vec3::Zero(), Vec3::Zero());
  b.Add<true, RollingKind::kEpsd>(wall, Glass(), Vec3::Zero(), Vec3::Zero());
  EvaluateContacts<true, RollingKind::kEpsd>(kStep, b);
  // a solid sphere's inertia about a point of its surface, 1.4 m r^2
  const double about_i = 1.4 * m_i * r_i * r_i, about_j = 1.4 * m_j * r_j * r_j;
  EXPECT_NEAR(b.rolling_inertia[0], about_i * about_j / (about_i + about_j), 1e-14 * about_i);
  EXPECT_EQ(b.rolling_inertia[1], 2.5e-9);
}

// The impact cycles' states of a batch's contacts, as a contact list keeps
// them: zeros, each a fresh contact.
using ImpactStates = std::array<ImpactCycle, kContactLanes>;
ImpactStates FreshImpacts() { return ImpactStates{}; }

// A full batch of contacts unlike each other: deep and shallow, approaching
// and separating, sticking and sliding, spinning and not; their impact
// cycles kept in impacts (null: on the explicit law).
template <bool kFriction, RollingKind kRolling>
ContactBatch VariedBatch(ImpactStates* impacts = nullptr) {
  ContactBatch b{};
  for (int l = 0; l < kContactLanes; ++l) {
    ContactInput in = Touching(1e-7 * (1 + 3 * l));
    const bool sticks = l % 4 == 3;  // slow, its spring relaxed
    in.v_rel = (sticks ? 1e-4 : (l % 3 == 0 ? -1.0 : 0.7) * (l + 1)) * in.v_rel;
    in.v_spin = (sticks ? 1e-4 : 1.0) * in.v_spin;
    in.w_rel = (l == 2 ? 0.0 : 1.5 * l - 4.0) * in.w_rel;
    in.limit_share = l % 2 == 0 ? 0.25 : 1e6;
    const Vec3 spring = (l % 4 == 1 ? 1e-3 : (sticks ? 0.0 : 1e-8 * l)) * Vec3(0.8, 0.1, -0.6);
    const Vec3 rolling_spring = (l % 3 == 2 ? 1e-2 : 1e-9 * l) * Vec3(-0.2, 1.0, 0.3);
    if (l % 2 == 0) {
      b.Add<kFriction, kRolling>(in, Glass(), spring, rolling_spring);
      continue;
    }
    // a pair lane, its inputs derived from the geometry by the kernel
    const double r_i = 0.002 + 1e-4 * l, r_j = 0.003;
    const Vec3 d = (r_i + r_j - in.overlap) * Vec3(1.0, -0.5 * l, 2.0).normalized();
    PairInput raw;
    raw.separation = d;
    raw.distance2 = d.squaredNorm();
    raw.radius_i = r_i, raw.radius_j = r_j;
    raw.inv_mass_sum = 1.0 / 9e-5 + 1.0 / 3e-4;
    raw.spin_arms = (sticks ? 1e-4 : 1.0) * Vec3(0.01 * l, -0.02, 0.005);
    raw.busiest = l;
    raw.v_rel = in.v_rel, raw.w_rel = in.w_rel;
    raw.inv_inertia_sum = in.inv_inertia_sum, raw.arm_inertia = in.arm_inertia;
    raw.inv_inertia_i = 1.0 / (1.4e-10 * (1 + l)), raw.inv_inertia_j = 1.0 / 1.1e-9;
    raw.mass_i = 9e-5, raw.mass_j = 3e-4;
    b.AddPair<kFriction, kRolling>(raw, Glass(), spring, rolling_spring);
  }
  // the ledger's records of the last step, some slid
  for (int l = 0; l < kContactLanes; ++l) {
    b.last_normal.Set(l, Eigen::Vector3f(0.6f, 0.01f * l, 0.8f).normalized());
    b.last_damping[l] = 1e-3f * (l % 5 - 2);
    b.last_slide[l] = l % 3 == 0 ? 1.0f : 0.0f;
    b.last_tangential.Set(l, Eigen::Vector3f(1e-3f * l, -2e-3f, 5e-4f));
    b.last_rolling.Set(l, Eigen::Vector3f(-1e-7f, 2e-8f * l, 3e-7f));
    b.impact_state[l] = impacts != nullptr ? &(*impacts)[static_cast<size_t>(l)] : nullptr;
    b.impact_steps_left[l] =
        impacts != nullptr ? (*impacts)[static_cast<size_t>(l)].steps_left : -1.0;
  }
  return b;
}

// Whether two evaluated batches hold the same bits in every result and
// updated spring (with_ledger: also in the energy ledger's outputs).
::testing::AssertionResult SameResults(const ContactBatch& a, const ContactBatch& b,
                                       bool with_ledger = true) {
  const auto same = [](const auto& x, const auto& y) { return std::memcmp(&x, &y, sizeof x) == 0; };
  const bool l = with_ledger;
  const std::pair<const char*, bool> fields[] = {
      {"normal_force", same(a.normal_force, b.normal_force)},
      {"damping", same(a.damping, b.damping)},
      {"tangential_stored", !l || same(a.tangential_stored, b.tangential_stored)},
      {"rolling_stored", !l || same(a.rolling_stored, b.rolling_stored)},
      {"sliding", same(a.sliding, b.sliding)},
      {"damping_power", !l || same(a.damping_power, b.damping_power)},
      {"friction_power", !l || same(a.friction_power, b.friction_power)},
      {"rolling_power", !l || same(a.rolling_power, b.rolling_power)},
      {"lost_damping", !l || same(a.lost_damping, b.lost_damping)},
      {"lost_friction", !l || same(a.lost_friction, b.lost_friction)},
      {"lost_rolling", !l || same(a.lost_rolling, b.lost_rolling)},
      {"tangential", same(a.tangential, b.tangential)},
      {"rolling", same(a.rolling, b.rolling)},
      {"force", same(a.force, b.force)},
      {"arm", same(a.arm, b.arm)},
      {"spring", same(a.spring, b.spring)},
      {"rolling_spring", same(a.rolling_spring, b.rolling_spring)},
      {"cycled", same(a.cycled, b.cycled)},
      {"normal", same(a.normal, b.normal)}};
  for (const auto& [name, equal] : fields)
    if (!equal) return ::testing::AssertionFailure() << name << " differs";
  return ::testing::AssertionSuccess();
}

// Every variant of the kernel the CPU runs computes the same bits as the
// baseline: the same IEEE operations in the same order (no contraction into
// fused multiply-adds), so a run does not depend on the CPU it ran on; with
// impacts sub-cycled (engine/impact_cycle.h) too.
template <bool kFriction, RollingKind kRolling>
void ExpectEveryVariantComputesTheSameBits(bool sub_cycled = false) {
  const KernelIsa chosen = ActiveKernelIsa();
  ASSERT_TRUE(UseKernelIsa(KernelIsa::kBaseline));
  StepConstants step = kStep;
  step.first_half_weight = 5e-6, step.second_half_weight = 5e-6;  // s
  step.sub_cycle_impacts = sub_cycled, step.gravity_z = -9.81;
  ImpactStates baseline_impacts = FreshImpacts();
  ContactBatch baseline =
      VariedBatch<kFriction, kRolling>(sub_cycled ? &baseline_impacts : nullptr);
  EvaluateContacts<kFriction, kRolling>(step, baseline);
  int cycled = 0;
  for (int l = 0; l < kContactLanes; ++l) cycled += baseline.cycled[l] != 0.0;
  if (sub_cycled) {
    EXPECT_GT(cycled, 0);  // the approaching lanes are fresh impacts
  }
  int compared = 0;
  for (const KernelIsa isa : {KernelIsa::kAvx2, KernelIsa::kAvx512}) {
    if (!UseKernelIsa(isa)) continue;
    ImpactStates impacts = FreshImpacts();
    ContactBatch b = VariedBatch<kFriction, kRolling>(sub_cycled ? &impacts : nullptr);
    EvaluateContacts<kFriction, kRolling>(step, b);
    EXPECT_TRUE(SameResults(b, baseline)) << "variant " << static_cast<int>(isa);
    EXPECT_EQ(impacts, baseline_impacts) << "impact states, variant " << static_cast<int>(isa);
    ++compared;
  }
  UseKernelIsa(chosen);
  if (compared == 0) GTEST_SKIP() << "this CPU runs only the baseline variant";
}

TEST(ContactBatch, EveryInstructionSetTheCpuRunsComputesTheSameBits) {
  // the batch holds sliding and sticking lanes: both sides of the Coulomb select
  ContactBatch probe = VariedBatch<true, RollingKind::kEpsd>();
  EvaluateContacts<true, RollingKind::kEpsd>(kStep, probe);
  int sliding = 0;
  for (int l = 0; l < kContactLanes; ++l) sliding += probe.sliding[l] != 0.0;
  ASSERT_GT(sliding, 0);
  ASSERT_LT(sliding, kContactLanes);
  ExpectEveryVariantComputesTheSameBits<true, RollingKind::kPaper>();
  ExpectEveryVariantComputesTheSameBits<true, RollingKind::kEpsd>();
  ExpectEveryVariantComputesTheSameBits<false, RollingKind::kNone>();
  ExpectEveryVariantComputesTheSameBits<true, RollingKind::kPaper>(/*sub_cycled=*/true);
  ExpectEveryVariantComputesTheSameBits<false, RollingKind::kNone>(/*sub_cycled=*/true);
}

// Without the energy ledger the kernel skips what the springs stored and the
// dissipative forces' power, and nothing else: forces, moments and springs
// are the same bits, and the ledger's outputs stay as they were (zeros).
template <bool kFriction, RollingKind kRolling>
void ExpectTheLedgerChangesNoForce() {
  ContactBatch with = VariedBatch<kFriction, kRolling>();
  EvaluateContacts<kFriction, kRolling, true>(kStep, with);
  ContactBatch without = VariedBatch<kFriction, kRolling>();
  EvaluateContacts<kFriction, kRolling, false>(kStep, without);
  EXPECT_TRUE(SameResults(with, without, /*with_ledger=*/false));
  double with_power = 0.0;
  for (int l = 0; l < kContactLanes; ++l) {
    with_power += std::abs(with.damping_power[l]);
    EXPECT_EQ(without.damping_power[l], 0.0) << "lane " << l;
    EXPECT_EQ(without.friction_power[l], 0.0) << "lane " << l;
    EXPECT_EQ(without.rolling_power[l], 0.0) << "lane " << l;
    EXPECT_EQ(without.tangential_stored[l], 0.0) << "lane " << l;
    EXPECT_EQ(without.rolling_stored[l], 0.0) << "lane " << l;
    EXPECT_EQ(without.lost_damping[l], 0.0) << "lane " << l;
    EXPECT_EQ(without.lost_friction[l], 0.0) << "lane " << l;
    EXPECT_EQ(without.lost_rolling[l], 0.0) << "lane " << l;
  }
  EXPECT_GT(with_power, 0.0);  // the dashpots work in this batch
}

TEST(ContactBatch, WithoutTheEnergyLedgerTheForcesAndSpringsAreTheSameBits) {
  ExpectTheLedgerChangesNoForce<true, RollingKind::kPaper>();
  ExpectTheLedgerChangesNoForce<true, RollingKind::kEpsd>();
  ExpectTheLedgerChangesNoForce<false, RollingKind::kNone>();
}

TEST(ContactBatch, ProjectingKeepsASpringsLengthAndAZeroSpringZero) {
  const lane::V3 n{0.0, 0.0, 1.0};
  const lane::V3 zero = lane::ProjectToTangentPlane(n, {0.0, 0.0, 0.0});
  EXPECT_EQ(zero.x, 0.0);
  EXPECT_EQ(zero.y, 0.0);
  EXPECT_EQ(zero.z, 0.0);
  for (const double tilt : {1e-5, 0.3}) {  // the series and the exact rescale
    const lane::V3 p = lane::ProjectToTangentPlane(n, {1.0, 0.0, tilt});
    EXPECT_NEAR(std::sqrt(lane::Dot(p, p)), std::sqrt(1.0 + tilt * tilt), 1e-15);
    EXPECT_EQ(p.z, 0.0);
  }
}

}  // namespace
}  // namespace segfill
