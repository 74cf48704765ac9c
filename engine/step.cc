#include "step.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <numbers>
#include <type_traits>

#include "block_queues.h"
#include "contact_batch.h"
#include "contact_laws.h"
#include "neighbor_search.h"
#include "refill.h"

namespace segfill {

namespace {

// Rows per block of the deterministic reductions: sums are formed per block
// in a fixed order, then over blocks, whatever the thread count.
constexpr size_t kBlock = 256;

size_t BlockCount(size_t n) { return (n + kBlock - 1) / kBlock; }

// Particles per block of the force stage, for n particles: a sixteenth of
// them, in whole reduction blocks. A pair whose second particle lies beyond
// its block leaves that particle's share in its record, to be read back;
// larger blocks leave fewer (on the 20k yardstick bed a quarter of the
// candidate pairs at 256 particles per block, an eighth at its 1,280), and
// sixteen of them still spread over the threads. The size depends on n
// only, so the sums do not depend on the thread count.
size_t ForceBlockSize(size_t n) { return std::max(kBlock, BlockCount(n / 16) * kBlock); }

// The cost of the blocks of particles before each block, prefix sums
// (size blocks + 1): the force stage's measured seconds per block
// (Workspace::block_seconds) once every block has been timed, else its
// candidates, pair and wall, and particles.
std::vector<double> CostBefore(const ContactList& cl, const std::vector<double>& block_seconds,
                               size_t n, size_t block, size_t blocks) {
  const bool timed =
      block_seconds.size() == blocks && std::all_of(block_seconds.begin(), block_seconds.end(),
                                                    [](double seconds) { return seconds > 0.0; });
  std::vector<double> cost_before(blocks + 1, 0.0);
  for (size_t b = 0; b < blocks; ++b) {
    const size_t begin = b * block, end = std::min(n, (b + 1) * block);
    const auto work = static_cast<double>(cl.row[end] - cl.row[begin] + cl.wall_row[end] -
                                          cl.wall_row[begin] + static_cast<int32_t>(end - begin));
    cost_before[b + 1] = cost_before[b] + (timed ? block_seconds[b] : work);
  }
  return cost_before;
}

// The blocks [first, last) that thread t of threads owns in the force stage:
// contiguous runs of about equal cost, so that none waits long for the
// others and each keeps the same particles (in its cache) from step to step
// and from stage to stage; a thread done early takes blocks from the back of
// another's run (BlockQueues). Which thread runs a block changes none of the
// block's sums, so the results do not depend on it.
std::pair<size_t, size_t> ThreadBlocks(const std::vector<double>& cost_before, int t, int threads) {
  const size_t blocks = cost_before.size() - 1;
  const auto split = [&](int k) -> size_t {
    if (k <= 0) return 0;
    if (k >= threads) return blocks;
    // the block boundary nearest to k / threads of the cost
    const double target = cost_before.back() * k / threads;
    const auto at = std::lower_bound(cost_before.begin(), cost_before.end() - 1, target);
    const auto b = static_cast<size_t>(at - cost_before.begin());
    return b > 0 && target - cost_before[b - 1] < cost_before[b] - target ? b - 1 : b;
  };
  return {split(t), split(t + 1)};
}

// The particles [begin, end) of thread t of threads in the kick and drift:
// those of its blocks in the last force stage (Workspace::thread_begin)
// while the team and the particles are the same, else an equal share.
std::pair<size_t, size_t> ThreadParticles(const Workspace& ws, size_t n, int t, int threads) {
  const std::vector<size_t>& begin = ws.thread_begin;
  const auto k = static_cast<size_t>(t);
  if (begin.size() == static_cast<size_t>(threads) + 1 && begin.back() == n)
    return {begin[k], begin[k + 1]};
  const auto share = [&](size_t m) { return n * m / static_cast<size_t>(threads); };
  return {share(k), share(k + 1)};
}

// True when every component of a and b is finite (x - x is 0 unless x is
// infinite or NaN), inline: Eigen's allFinite is a call in the large loops.
[[gnu::always_inline]] inline bool BothFinite(const Vec3& a, const Vec3& b) {
  const Vec3 zero = (a - a) + (b - b);
  return zero.x() + zero.y() + zero.z() == 0.0;
}

// *to += c from, component by component, inline (Eigen's += of a scaled
// vector is a call in the large loops).
[[gnu::always_inline]] inline void AddScaled(double c, const Vec3& from, Vec3* to) {
  to->x() += c * from.x();
  to->y() += c * from.y();
  to->z() += c * from.z();
}

// One turn of a wait for another thread (a few dozen cycles: the core's
// pipeline and its sibling hyperthread are left to the others).
inline void SpinPause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// *first = i when i comes before it (-1: none yet).
inline void KeepFirst(size_t i, int64_t* first) {
  if (*first < 0 || static_cast<int64_t>(i) < *first) *first = static_cast<int64_t>(i);
}

// What the drift of a step found of the particles' half skins: whether one
// lies farther than its half skin from where the contact list was built
// (the list may miss its contacts: rebuild before the forces), and the
// least slack, m, any particle would have left after a second drift of the
// same length. The next drift differs from this one by dt^2 F/m (F the
// force the step computes, NextDriftStaysWithinSkin), so a slack larger
// than that for every particle means no particle passes its half skin in
// the next drift: it can run in the force stage.
struct DriftSkin {
  bool beyond = false;
  double slack = std::numeric_limits<double>::infinity();  // m
  // particle i, now at x with velocity v
  [[gnu::always_inline]] void Check(const State& s, size_t i, const Vec3& x, const Vec3& v,
                                    double dt) {
    const Vec3 moved = x - s.x_at_build[i];
    Vec3 ahead = moved;
    AddScaled(dt, v, &ahead);
    const double h = s.half_skin[i];  // m
    beyond = beyond || moved.squaredNorm() > h * h;
    // h - a = (h^2 - a^2) / (h + a) >= (h^2 - a^2) / (2 h): a lower bound
    // without a square root
    slack = std::min(slack, (h * h - ahead.squaredNorm()) * (0.5 / h));
  }
  void operator|=(const DriftSkin& o) {
    beyond = beyond || o.beyond;
    slack = std::min(slack, o.slack);
  }
};

// The opening kick of velocity Verlet and the drift of particle i:
// v += dt/2 F/m (w += dt/2 T/I with rotation), x += dt v; a position or spin
// not finite keeps the first such particle in *bad, and skin what the half
// skins say. The new values are kept in locals and stored once: read back
// from the arrays just after their components were stored one by one, they
// waited for the stores (a vector load is not forwarded from them).
[[gnu::always_inline]] inline void KickAndDrift(State& s, size_t i, double dt, bool rotation,
                                                DriftSkin* skin, int64_t* bad) {
  Vec3 v = s.v[i], w = s.w[i], x = s.x[i];
  AddScaled(0.5 * dt * s.inv_mass[i], s.force[i], &v);
  if (rotation) AddScaled(0.5 * dt * s.inv_inertia[i], s.torque[i], &w);
  AddScaled(dt, v, &x);
  s.v[i] = v, s.x[i] = x;
  if (rotation) s.w[i] = w;
  if (!BothFinite(x, w)) KeepFirst(i, bad);
  skin->Check(s, i, x, v, dt);
}

// What the force stage does besides the forces (ComputeForces).
struct ForceStageOptions {
  bool drift = false;        // the opening kick and drift first, chunk by chunk
  bool closing_kick = true;  // the closing kick (not for the initial forces)
};

// What it found: the first particle whose position (in its drift) or
// velocity (after its closing kick) is not finite, or -1; and, with the
// drift, what DriftSkin found.
struct ForceStageOutcome {
  int64_t bad_position = -1;
  int64_t bad_velocity = -1;
  DriftSkin skin;
  double max_acceleration2 = 0.0;  // m^2/s^4, the largest |F/m|^2 of the closing kick
};

// True when a drift whose DriftSkin is skin, followed by a force stage whose
// largest |F/m|^2 is max_acceleration2, leaves every particle within its
// half skin after the next drift (whose displacements differ from this
// one's by dt^2 F/m; 1 pm covers the rounding).
bool NextDriftStaysWithinSkin(const DriftSkin& skin, double max_acceleration2, double dt) {
  return !skin.beyond && skin.slack > dt * dt * std::sqrt(max_acceleration2) + 1e-12;
}

// The chunks of kBlock particles the force stage runs in, for the contact
// list (Workspace::chunk_plan): through which chunk its rows' partners reach,
// and from which chunk on rows list pairs with its particles.
const ChunkPlan& PlanChunks(const State& s, Workspace* ws) {
  const ContactList& cl = s.contacts;
  const size_t n = s.size(), chunks = BlockCount(n);
  ChunkPlan& plan = ws->chunk_plan;
  if (plan.list == cl.partner.data() && plan.pairs == cl.partner.size() &&
      plan.rebuilds == s.neighbor_rebuilds && plan.drift_through.size() == chunks)
    return plan;
  plan.drift_through.resize(chunks);
  plan.gather_after.resize(chunks);
  // the share records, block by block in pair order
  const size_t block = ForceBlockSize(n);
  ResizeForRefill(&plan.record_slot, cl.partner.size());
  int32_t shares = 0;
  for (size_t begin = 0; begin < n; begin += block) {
    const size_t end = std::min(n, begin + block);
    for (int32_t k = cl.row[begin]; k < cl.row[end]; ++k) {
      const bool later = static_cast<size_t>(cl.partner[static_cast<size_t>(k)]) >= end;
      plan.record_slot[static_cast<size_t>(k)] = later ? shares++ : -1;
    }
  }
  plan.share_records = static_cast<size_t>(shares);
  for (size_t c = 0; c < chunks; ++c) {
    const size_t begin = c * kBlock, end = std::min(n, (c + 1) * kBlock);
    size_t last = end - 1, first = begin;
    // a row's partners come after it, a particle's pairs' first bodies before it
    for (int32_t k = cl.row[begin]; k < cl.row[end]; ++k)
      last = std::max(last, static_cast<size_t>(cl.partner[static_cast<size_t>(k)]));
    for (size_t j = begin; j < end; ++j) {
      if (cl.partner_row[j] == cl.partner_row[j + 1]) continue;
      const int32_t k = cl.partner_pair[static_cast<size_t>(cl.partner_row[j])];
      first = std::min(first, static_cast<size_t>(cl.owner[static_cast<size_t>(k)]));
    }
    plan.drift_through[c] = last / kBlock;
    plan.gather_after[c] = first / kBlock;
  }
  plan.list = cl.partner.data();
  plan.pairs = cl.partner.size();
  plan.rebuilds = s.neighbor_rebuilds;
  return plan;
}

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
  void BookInto(EnergyAccounts* accounts) const {
    accounts->dissipated_damping += damping;
    accounts->dissipated_friction += friction;
    accounts->dissipated_rolling += rolling;
  }
};

struct Absent {};

// What the force stage keeps of a pair whose second particle lies in a later
// block: that particle's share of the contact's forces, from the first
// particle's side, with only the fields the effects need. A candidate out of
// contact holds zeros.
template <bool kFriction, RollingKind kRolling>
struct ShareRecord {
  Vec3 normal;          // unit, first particle towards the second
  double normal_force;  // f_n >= 0, N
  [[no_unique_address]] std::conditional_t<kFriction, Vec3, Absent> tangential;  // F_t, N
  [[no_unique_address]] std::conditional_t<kRolling != RollingKind::kNone, Vec3, Absent>
      rolling;  // rolling moment, N m

  void Clear() {
    normal.setZero();
    normal_force = 0.0;
    if constexpr (kFriction) tangential.setZero();
    if constexpr (kRolling != RollingKind::kNone) rolling.setZero();
  }
};

// What the energy ledger keeps of one contact (a pair's, from the first
// particle's side, or a wall's) for the second half of its dissipation, with
// only the fields the effects need, in single precision and padded to whole
// 16 B (48 B for Hertz-Mindlin with rolling, 88 B in double precision,
// which the 200k bed streams from memory each step): the batcher moves four
// lanes' records at a time in 16 B pieces, transposed, between the records
// and the batch (ContactBatcher::LoadLedgerRecords). The booking's relative
// rounding, about 6e-8, is far below the ledger's other errors
// (docs/validation.md). A candidate out of contact holds zeros.
template <bool kFriction, RollingKind kRolling>
struct alignas(16) LedgerRecord {
  using Vec3f = Eigen::Vector3f;
  Vec3f normal;   // unit, first particle towards the second
  float damping;  // f_n - f_elastic, N
  float slide;    // 1 when F_t sat on the Coulomb limit, else 0
  [[no_unique_address]] std::conditional_t<kFriction, Vec3f, Absent> tangential;  // F_t, N
  [[no_unique_address]] std::conditional_t<kRolling != RollingKind::kNone, Vec3f, Absent>
      rolling;  // rolling moment, N m

  // (no short cut: a branch here mispredicts in the force stage's sorting)
  bool acting() const {
    return static_cast<bool>(static_cast<int>(normal.x() != 0.0f) |
                             static_cast<int>(normal.y() != 0.0f) |
                             static_cast<int>(normal.z() != 0.0f));
  }
  void Clear() {
    normal.setZero();
    damping = 0.0f, slide = 0.0f;
    if constexpr (kFriction) tangential.setZero();
    if constexpr (kRolling != RollingKind::kNone) rolling.setZero();
  }
};
// the floats in the order ContactBatcher::RecordFields names them, then the pad
static_assert(sizeof(LedgerRecord<true, RollingKind::kPaper>) == 48);
static_assert(sizeof(LedgerRecord<true, RollingKind::kNone>) == 32);
static_assert(sizeof(LedgerRecord<false, RollingKind::kPaper>) == 32);
static_assert(sizeof(LedgerRecord<false, RollingKind::kNone>) == 32);

// Candidates ahead whose partner the contact stage prefetches
// (Workspace::prefetch_min_bytes): 8 ran the 200k bed 1.08-1.28x faster
// than none, 16 less, and prefetching a row's partners two rows ahead less
// again (bench/RESULTS.md).
constexpr size_t kPrefetchAhead = 8;

// Candidates ahead whose ledger record the sort loop prefetches (every line
// of them is asked for, some twice): with 88 B records 16 ran
// the 20k yardstick about 1.02-1.03x and the 200k bed 1.02x faster than none
// when each ran alone, 32 no faster than 16 (bench/RESULTS.md, "Fourteenth
// session"); with 44 B records the 200k bed runs 1.03-1.04x faster than
// without ("Seventeenth session").
constexpr size_t kRecordPrefetchAhead = 16;

// What the contact stage asks for of a particle ahead: its position,
// velocity, spin and radius (the arrays' addresses, taken once).
struct PrefetchedArrays {
  const Vec3* x;
  const Vec3* v;
  const Vec3* w;
  const double* radius;
  explicit PrefetchedArrays(const State& s)
      : x(s.x.data()), v(s.v.data()), w(s.w.data()), radius(s.radius.data()) {}
  void Prefetch(int32_t j) const {
    const auto p = static_cast<size_t>(j);
    __builtin_prefetch(&x[p]);
    __builtin_prefetch(&v[p]);
    __builtin_prefetch(&w[p]);
    __builtin_prefetch(&radius[p]);
  }
};

// Bytes of the arrays the force stage reads and writes for n particles and
// the given number of pair candidates.
template <bool kFriction, RollingKind kRolling, bool kLedger>
size_t ForceStageBytes(size_t n, size_t candidates, size_t share_records) {
  // x, v, w, force, torque; radius, mass, inverse mass and inertia; material, degree
  constexpr size_t kParticle = 5 * sizeof(Vec3) + 4 * sizeof(double) + 2 * sizeof(int32_t);
  // partner, owner and record slot, the springs, the ledger's record
  constexpr size_t kCandidate = 3 * sizeof(int32_t) + (kFriction ? sizeof(Vec3) : 0) +
                                (kRolling == RollingKind::kEpsd ? sizeof(Vec3) : 0) +
                                (kLedger ? sizeof(LedgerRecord<kFriction, kRolling>) : 0);
  return n * kParticle + candidates * kCandidate +
         share_records * sizeof(ShareRecord<kFriction, kRolling>);
}

// The records of a buffer of the contact list, count of them: as they are
// when it holds count (the ledger's: the last step's, with their second
// halves of dissipation pending), else zeros (nothing pending: a fresh list).
template <typename Record>
Record* RecordsIn(std::vector<std::byte>* buffer, size_t count) {
  const size_t bytes = count * sizeof(Record);
  if (buffer->size() != bytes) AssignForRefill(buffer, bytes, std::byte{0});
  return reinterpret_cast<Record*>(buffer->data());
}

// How the bodies of a contact move against each other: v_rel = v_i - v_j,
// spin_arms = r_i w_i + r_j w_j (the contact point's velocity from spin is
// spin_arms x n; friction), w_rel = w_i - w_j (a wall's side zero). The
// fields an effect does not use stay zero. PairMotion and WallMotion are
// always inlined: the force stage's loop is past GCC's inlining budget, and
// as calls they cost 17 % more instructions per step (callgrind).
struct RelativeMotion {
  Vec3 v_rel = Vec3::Zero();      // m/s
  Vec3 spin_arms = Vec3::Zero();  // m/s
  Vec3 w_rel = Vec3::Zero();      // rad/s
};

template <bool kFriction, RollingKind kRolling>
[[gnu::always_inline]] inline RelativeMotion PairMotion(const State& s, size_t i, size_t j) {
  RelativeMotion m;
  m.v_rel = s.v[i] - s.v[j];
  if constexpr (kFriction) m.spin_arms = s.radius[i] * s.w[i] + s.radius[j] * s.w[j];
  if constexpr (kRolling != RollingKind::kNone) m.w_rel = s.w[i] - s.w[j];
  return m;
}

template <bool kFriction, RollingKind kRolling>
[[gnu::always_inline]] inline RelativeMotion WallMotion(const State& s, size_t i) {
  RelativeMotion m;
  m.v_rel = s.v[i];
  if constexpr (kFriction) m.spin_arms = s.radius[i] * s.w[i];
  if constexpr (kRolling != RollingKind::kNone) m.w_rel = s.w[i];
  return m;
}

// Velocity Verlet changes the kinetic energy over a step by dt F(t).v(t),
// and v(t) is the mean of the half-step velocities v(t - dt/2) and
// v(t + dt/2). So a contact's dissipative forces are booked in two halves:
// at the velocities the contact stage sees when it computes them, and at the
// next half step's, when the next step's contact stage (or a rebuild) comes
// to the record. For a contact that still touches the contact law books both
// (ContactBatch::lost_damping); this books the second of one that parted (or
// of every record, at a rebuild): weight (s) times the power of rec's
// dissipative forces at the bodies' motion now.
template <bool kFriction, RollingKind kRolling>
inline void BookPending(const LedgerRecord<kFriction, kRolling>& rec, const RelativeMotion& m,
                        double weight, Dissipation* lost) {
  const Vec3 normal = rec.normal.template cast<double>();
  lost->damping += weight * static_cast<double>(rec.damping) * normal.dot(m.v_rel);
  if constexpr (kFriction) {
    const Vec3 tangential = rec.tangential.template cast<double>();
    const double power = tangential.dot(m.v_rel + m.spin_arms.cross(normal));
    const auto slide = static_cast<double>(rec.slide);
    lost->friction -= slide * weight * power;
    lost->damping -= (1.0 - slide) * weight * power;
  }
  if constexpr (kRolling != RollingKind::kNone)
    lost->rolling -= weight * rec.rolling.template cast<double>().dot(m.w_rel);
}

// A candidate out of contact: nothing acts (its records, when given, are
// cleared: a record that does not act is known to be zeros), the history
// springs relax.
template <bool kFriction, RollingKind kRolling>
void ClearContact(ShareRecord<kFriction, kRolling>* share,
                  LedgerRecord<kFriction, kRolling>* ledger, Vec3* spring, Vec3* rolling_spring) {
  if (share != nullptr) share->Clear();
  if (ledger != nullptr) ledger->Clear();
  if constexpr (kFriction) spring->setZero();
  if constexpr (kRolling == RollingKind::kEpsd) rolling_spring->setZero();
}

// The touching contacts of one block of particles, batched for the contact
// law: each lane remembers its bodies and where its record and history
// springs live; a full batch is evaluated, its forces and torques added to
// the bodies (both, by Newton's third law, when the second particle is in
// the block; else its share goes to its share record) and its records
// written. kLedger: the contacts' dissipation is booked
// (output.energy_balance) by the contact law, this step's first half and the
// last step's second half from the ledger's records (ContactBatch::lost_damping).
template <bool kFriction, RollingKind kRolling, bool kLedger>
class ContactBatcher {
 public:
  using Share = ShareRecord<kFriction, kRolling>;
  using Ledger = LedgerRecord<kFriction, kRolling>;

  // s: the particles, whose force and torque arrays take the sums; lost
  // the contacts' dissipation (constants has the halves' weights); max_ratio
  // the largest overlap over the smaller diameter
  // shares: the block's share records, share_slot per pair candidate
  // (ChunkPlan::record_slot)
  ContactBatcher(const StepConstants& constants, State* s, Dissipation* lost, double* max_ratio,
                 Share* shares, const int32_t* share_slot)
      : constants_(constants),
        s_(*s),
        lost_(lost),
        max_ratio_(max_ratio),
        shares_(shares),
        share_slot_(share_slot) {}
  ~ContactBatcher() { Flush(); }

  // Queues a touching contact of particle i (a wall's with its inputs,
  // ContactInput; a pair's with its geometry, PairInput) whose second body
  // takes its share now (second >= 0, a particle of the block), or later
  // from the share record of pair candidate k (second = -2 - k: a slot
  // looked up only for these), or is a wall (-1), whose ledger record is
  // ledger (kLedger) and whose history springs are spring (friction) and
  // rolling_spring (EPSD).
  template <typename Input>
  [[gnu::always_inline]] void Add(const Input& in, const PairCoefficients& c, size_t i,
                                  int64_t second, Ledger* ledger, Vec3* spring,
                                  Vec3* rolling_spring) {
    const Vec3 zero = Vec3::Zero();
    const Vec3& spring_in = kFriction ? *spring : zero;
    const Vec3& rolling_in = kRolling == RollingKind::kEpsd ? *rolling_spring : zero;
    int l;
    if constexpr (std::is_same_v<Input, PairInput>) {
      l = batch_.AddPair<kFriction, kRolling>(in, c, spring_in, rolling_in);
    } else {
      l = batch_.Add<kFriction, kRolling>(in, c, spring_in, rolling_in);
    }
    first_[l] = i, second_[l] = second;
    ledger_[l] = ledger;
    spring_[l] = spring, rolling_spring_[l] = rolling_spring;
    if (batch_.count == kContactLanes) Flush();
  }

  // Pair candidate k's share record (none: its second particle is in the
  // block); a select, not a branch (near a block's end, rows mix partners
  // within and beyond it).
  [[gnu::always_inline]] Share* ShareOf(size_t k) const {
    const int32_t slot = share_slot_[k];
    Share* const share = shares_ + std::max(slot, 0);
    return slot >= 0 ? share : nullptr;
  }

  // Evaluates the queued contacts and hands out their results. Add and
  // Flush are always inlined: the force stage is past GCC's inlining
  // budget, and with Flush called at each chunk's end GCC made both calls,
  // which ran the 20k yardstick 1.04-1.13x slower (bench/RESULTS.md,
  // "Sixteenth session").
  [[gnu::always_inline]] void Flush() {
    if (batch_.count == 0) return;
    if constexpr (kLedger) LoadLedgerRecords();
    EvaluateContacts<kFriction, kRolling, kLedger>(constants_, batch_);
    // the sums in locals over the lanes (registers; the members are pointers)
    Dissipation lost = *lost_;
    double max_ratio = *max_ratio_;
    for (int l = 0; l < batch_.count; ++l) {
      // the smaller diameter: a wall's particle has R* = r
      const double d_min = batch_.is_pair[l] != 0.0
                               ? 2.0 * std::min(batch_.radius_i[l], batch_.radius_j[l])
                               : 2.0 * batch_.r_star[l];
      if (batch_.overlap[l] > max_ratio * d_min) max_ratio = batch_.overlap[l] / d_min;
      const ContactOutput out = batch_.Output(l);
      if constexpr (kLedger) {
        lost.damping += batch_.lost_damping[l];
        if constexpr (kFriction) lost.friction += batch_.lost_friction[l];
        if constexpr (kRolling != RollingKind::kNone) lost.rolling += batch_.lost_rolling[l];
      }
      const Vec3 normal = batch_.normal.Get(l);
      if constexpr (kFriction) *spring_[l] = batch_.spring.Get(l);
      if constexpr (kRolling == RollingKind::kEpsd)
        *rolling_spring_[l] = batch_.rolling_spring.Get(l);
      // on the first body the force and the torque r_i arm + M; on the
      // second the opposite force and r_j arm - M
      const size_t i = first_[l];
      AddScaled(1.0, out.force, &s_.force[i]);
      if constexpr (kFriction) AddScaled(s_.radius[i], out.arm, &s_.torque[i]);
      if constexpr (kRolling != RollingKind::kNone) AddScaled(1.0, out.rolling, &s_.torque[i]);
      if (second_[l] >= 0) {
        const auto j = static_cast<size_t>(second_[l]);
        AddScaled(-1.0, out.force, &s_.force[j]);
        if constexpr (kFriction) AddScaled(s_.radius[j], out.arm, &s_.torque[j]);
        if constexpr (kRolling != RollingKind::kNone) AddScaled(-1.0, out.rolling, &s_.torque[j]);
      } else if (second_[l] <= -2) {
        Share* const rec = ShareOf(static_cast<size_t>(-2 - second_[l]));
        rec->normal = normal;
        rec->normal_force = out.normal_force;
        if constexpr (kFriction) rec->tangential = out.tangential;
        if constexpr (kRolling != RollingKind::kNone) rec->rolling = out.rolling;
      }
    }
    if constexpr (kLedger) StoreLedgerRecords();
    *lost_ = lost;
    *max_ratio_ = max_ratio;
    batch_.count = 0;
  }

 private:
  using Floats4 = float __attribute__((vector_size(16)));
  static constexpr int kRecordChunks = static_cast<int>(sizeof(Ledger) / sizeof(Floats4));

  // The batch's arrays of the ledger records' floats, in LedgerRecord's
  // order (its size asserted with it), a pad's to a scratch array.
  void RecordFields(float* field[4 * kRecordChunks]) {
    int f = 0;
    field[f++] = batch_.last_normal.x, field[f++] = batch_.last_normal.y;
    field[f++] = batch_.last_normal.z, field[f++] = batch_.last_damping;
    field[f++] = batch_.last_slide;
    if constexpr (kFriction) {
      field[f++] = batch_.last_tangential.x, field[f++] = batch_.last_tangential.y;
      field[f++] = batch_.last_tangential.z;
    }
    if constexpr (kRolling != RollingKind::kNone) {
      field[f++] = batch_.last_rolling.x, field[f++] = batch_.last_rolling.y;
      field[f++] = batch_.last_rolling.z;
    }
    while (f < 4 * kRecordChunks) field[f++] = batch_.last_pad;
  }

  // Four lanes' rows of four floats into four fields' columns.
  [[gnu::always_inline]] static void Transpose(Floats4* r) {
    using Index = int __attribute__((vector_size(16)));
    const Floats4 t0 = __builtin_shuffle(r[0], r[1], Index{0, 4, 1, 5});
    const Floats4 t1 = __builtin_shuffle(r[2], r[3], Index{0, 4, 1, 5});
    const Floats4 t2 = __builtin_shuffle(r[0], r[1], Index{2, 6, 3, 7});
    const Floats4 t3 = __builtin_shuffle(r[2], r[3], Index{2, 6, 3, 7});
    r[0] = __builtin_shuffle(t0, t1, Index{0, 1, 4, 5});
    r[1] = __builtin_shuffle(t0, t1, Index{2, 3, 6, 7});
    r[2] = __builtin_shuffle(t2, t3, Index{0, 1, 4, 5});
    r[3] = __builtin_shuffle(t2, t3, Index{2, 3, 6, 7});
  }

  // The lanes' ledger records into the batch, four lanes at a time: 16 B
  // loads, transposed, and 16 B stores (copied float by float as each
  // contact was queued, they cost the 20k yardstick 1.07x: bench/RESULTS.md,
  // "Eighteenth session"). A batch's last lanes repeat its last record.
  [[gnu::always_inline]] void LoadLedgerRecords() {
    float* field[4 * kRecordChunks];
    RecordFields(field);
    const int count = batch_.count;
    for (int g = 0; g < count; g += 4) {
      const std::byte* rec[4];
      for (int m = 0; m < 4; ++m)
        rec[m] = reinterpret_cast<const std::byte*>(ledger_[std::min(g + m, count - 1)]);
      for (int c = 0; c < kRecordChunks; ++c) {
        Floats4 r[4];
        for (int m = 0; m < 4; ++m) std::memcpy(&r[m], rec[m] + c * sizeof(Floats4), sizeof r[m]);
        Transpose(r);
        for (int f = 0; f < 4; ++f) std::memcpy(field[4 * c + f] + g, &r[f], sizeof r[f]);
      }
    }
  }

  // The batch's new ledger records (the contact law's, in the arrays it read
  // the last ones from) to the lanes' records, four lanes at a time, as
  // LoadLedgerRecords.
  [[gnu::always_inline]] void StoreLedgerRecords() {
    float* field[4 * kRecordChunks];
    RecordFields(field);
    const int count = batch_.count;
    for (int g = 0; g < count; g += 4) {
      const int lanes = std::min(4, count - g);
      for (int c = 0; c < kRecordChunks; ++c) {
        Floats4 r[4];
        for (int f = 0; f < 4; ++f) std::memcpy(&r[f], field[4 * c + f] + g, sizeof r[f]);
        Transpose(r);
        for (int m = 0; m < lanes; ++m)
          std::memcpy(reinterpret_cast<std::byte*>(ledger_[g + m]) + c * sizeof(Floats4), &r[m],
                      sizeof r[m]);
      }
    }
  }

  const StepConstants constants_;
  State& s_;
  Dissipation* const lost_;
  double* const max_ratio_;
  Share* const shares_;
  const int32_t* const share_slot_;
  ContactBatch batch_{};
  size_t first_[kContactLanes];
  int64_t second_[kContactLanes];
  Ledger* ledger_[kContactLanes];
  Vec3* spring_[kContactLanes];
  Vec3* rolling_spring_[kContactLanes];
};

// What one block of the force stage hands to the functions that queue its
// contacts: the particles, the batcher, where the records and the pending
// halves of the dissipation go.
template <bool kFriction, RollingKind kRolling, bool kLedger>
struct BlockStage {
  using Ledger = LedgerRecord<kFriction, kRolling>;
  const Model& model;
  State& s;
  ContactBatcher<kFriction, kRolling, kLedger>& batcher;  // (it has the share records)
  Ledger* ledger;                                         // per pair candidate (the ledger's)
  Ledger* wall_ledger;                                    // per wall candidate (the ledger's)
  size_t end;      // the block's: a pair whose second particle lies beyond has a share record
  double pending;  // s, the weight of the last step's pending halves (of the parted)
  bool prefetch;   // ask for the partners kPrefetchAhead candidates ahead
  // the ledger's records are last step's: a pair's springs are zeros unless
  // its record acts (so only the parted need clearing); false on a fresh
  // list, whose springs came from the old list
  bool springs_follow_records;
  uint8_t* touched;           // per pair candidate, the ledger's (Workspace::touched)
  Dissipation* pending_lost;  // takes the pending halves of the parted
};

// Queues the touching pair contacts of rows [rows_begin, rows_end) of the
// block, and clears the apart ones. The candidates are first sorted, without
// a branch, into the touching and the apart (a branch on touching
// mispredicts in a dense bed, as does the end of a row: the loop runs over
// the rows' pairs at once), and with the ledger the apart whose record still
// acts (the pair parted in this step: the last step's second half is
// booked); then each list is worked off in order. scratch holds two
// entries per candidate of the rows (three with the ledger). A particle's sums run in the same
// order as row by row: a row's pairs add to no particle before it.
template <bool kFriction, RollingKind kRolling, bool kLedger>
[[gnu::always_inline]] inline void QueuePairContacts(
    const BlockStage<kFriction, kRolling, kLedger>& stage, size_t rows_begin, size_t rows_end,
    int32_t* scratch) {
  constexpr bool kRollingOn = kRolling != RollingKind::kNone;
  constexpr bool kEpsd = kRolling == RollingKind::kEpsd;
  State& s = stage.s;
  ContactList& cl = s.contacts;
  const size_t partners = cl.partner.size();
  const auto first_pair = static_cast<size_t>(cl.row[rows_begin]);
  const auto last_pair = static_cast<size_t>(cl.row[rows_end]);
  const size_t listed = last_pair - first_pair;
  int32_t* const touching_k = scratch;
  int32_t* const apart_k = touching_k + listed;
  int32_t* const parted_k = apart_k + listed;  // (the ledger's)
  size_t touching_count = 0, apart_count = 0, parted_count = 0;
  // the arrays in locals: the byte stores to touched may alias anything, and
  // GCC read every array's address again after each
  const int32_t* const owner = cl.owner.data();
  const int32_t* const partner = cl.partner.data();
  const PrefetchedArrays ahead(s);
  const Vec3* const x = ahead.x;
  const double* const radius = ahead.radius;
  uint8_t* const touched = stage.touched;
  const bool prefetch = stage.prefetch;
  for (size_t k = first_pair; k < last_pair; ++k) {
    const auto i = static_cast<size_t>(owner[k]);
    const auto j = static_cast<size_t>(partner[k]);
    if (prefetch && k + kPrefetchAhead < partners) ahead.Prefetch(partner[k + kPrefetchAhead]);
    // the ledger reads the touching pairs' records after the sort (the
    // pending half): ask for them while the sort runs
    if (kLedger && prefetch && k + kRecordPrefetchAhead < last_pair)
      __builtin_prefetch(&stage.ledger[k + kRecordPrefetchAhead]);
    const double reach = radius[i] + radius[j];
    const bool touching = (x[j] - x[i]).squaredNorm() < reach * reach;
    touching_k[touching_count] = static_cast<int32_t>(k);
    apart_k[apart_count] = static_cast<int32_t>(k);
    touching_count += touching ? 1 : 0;
    apart_count += touching ? 0 : 1;
    if constexpr (kLedger) {
      parted_k[parted_count] = static_cast<int32_t>(k);
      const bool acting = touched[k] != 0;  // as records[k].acting()
      touched[k] = static_cast<uint8_t>(touching);
      parted_count += static_cast<size_t>(static_cast<int>(acting) & static_cast<int>(!touching));
    }
  }
  // the last step's second half, at this half step's velocities, and the
  // record cleared (a record of a pair apart in both steps is zeros already
  // and is skipped)
  for (size_t q = 0; q < parted_count; ++q) {
    const auto k = static_cast<size_t>(parted_k[q]);
    BookPending(stage.ledger[k],
                PairMotion<kFriction, kRolling>(s, static_cast<size_t>(cl.owner[k]),
                                                static_cast<size_t>(cl.partner[k])),
                stage.pending, stage.pending_lost);
    stage.ledger[k].Clear();
    if (auto* const share = stage.batcher.ShareOf(k); share != nullptr) share->Clear();
    if (stage.springs_follow_records) {
      if constexpr (kFriction) cl.tangential[k].setZero();
      if constexpr (kEpsd) cl.rolling[k].setZero();
    }
  }
  // the springs and share records relax (but where they follow the
  // ledger's records: those of the parted were cleared above, and the
  // others are zeros)
  const size_t apart_to_clear = stage.springs_follow_records ? 0 : apart_count;
  for (size_t q = 0; q < apart_to_clear; ++q) {
    const auto k = static_cast<size_t>(apart_k[q]);
    ClearContact<kFriction, kRolling>(stage.batcher.ShareOf(k), nullptr,
                                      kFriction ? &cl.tangential[k] : nullptr,
                                      kEpsd ? &cl.rolling[k] : nullptr);
  }
  for (size_t q = 0; q < touching_count; ++q) {
    const auto k = static_cast<size_t>(touching_k[q]);
    const auto i = static_cast<size_t>(cl.owner[k]);
    const auto j = static_cast<size_t>(cl.partner[k]);
    const RelativeMotion motion = PairMotion<kFriction, kRolling>(s, i, j);
    PairInput in;
    in.separation = s.x[j] - s.x[i];
    in.distance2 = in.separation.squaredNorm();
    in.radius_i = s.radius[i], in.radius_j = s.radius[j];
    in.inv_mass_sum = s.inv_mass[i] + s.inv_mass[j];
    in.v_rel = motion.v_rel;
    in.spin_arms = motion.spin_arms;
    if constexpr (kRollingOn) {
      in.w_rel = motion.w_rel;
      in.inv_inertia_sum = s.inv_inertia[i] + s.inv_inertia[j];
      in.busiest = std::max({cl.degree[i], cl.degree[j], 1});
      in.arm_inertia = s.radius[i] * s.inv_inertia[i] - s.radius[j] * s.inv_inertia[j];
    }
    if constexpr (kEpsd) {
      const double ri = 1.0 / s.inv_inertia[i] + s.mass[i] * s.radius[i] * s.radius[i];
      const double rj = 1.0 / s.inv_inertia[j] + s.mass[j] * s.radius[j] * s.radius[j];
      in.rolling_inertia = ri * rj / (ri + rj);
    }
    const int64_t second = j < stage.end ? static_cast<int64_t>(j) : -2 - static_cast<int64_t>(k);
    stage.batcher.Add(in, stage.model.Pair(s.material[i], s.material[j]), i, second,
                      kLedger ? &stage.ledger[k] : nullptr, kFriction ? &cl.tangential[k] : nullptr,
                      kEpsd ? &cl.rolling[k] : nullptr);
  }
}

// Queues the touching wall contacts of rows [rows_begin, rows_end) of the
// block (after their pairs), and clears the apart ones.
template <bool kFriction, RollingKind kRolling, bool kLedger>
[[gnu::always_inline]] inline void QueueWallContacts(
    const BlockStage<kFriction, kRolling, kLedger>& stage, size_t rows_begin, size_t rows_end) {
  constexpr bool kRollingOn = kRolling != RollingKind::kNone;
  constexpr bool kEpsd = kRolling == RollingKind::kEpsd;
  using Ledger = LedgerRecord<kFriction, kRolling>;
  State& s = stage.s;
  ContactList& cl = s.contacts;
  for (size_t i = rows_begin; i < rows_end; ++i) {
    for (int32_t kk = cl.wall_row[i]; kk < cl.wall_row[i + 1]; ++kk) {
      const auto k = static_cast<size_t>(kk);
      const WallPlane& wall = stage.model.walls[static_cast<size_t>(cl.wall[k])];
      Vec3* const spring = kFriction ? &cl.wall_tangential[k] : nullptr;
      Vec3* const rolling_spring = kEpsd ? &cl.wall_rolling[k] : nullptr;
      const double overlap = s.radius[i] - WallDistance(wall, s.x[i]);
      const RelativeMotion motion = WallMotion<kFriction, kRolling>(s, i);
      // (a wall has no share record)
      Ledger* const rec = kLedger ? &stage.wall_ledger[k] : nullptr;
      if (overlap <= 0.0) {
        // parted: the last step's second half
        if constexpr (kLedger) {
          if (rec->acting()) BookPending(*rec, motion, stage.pending, stage.pending_lost);
        }
        ClearContact<kFriction, kRolling>(nullptr, rec, spring, rolling_spring);
        continue;
      }
      ContactInput in;
      in.normal = -wall.normal;
      in.overlap = overlap;
      in.v_rel = motion.v_rel;
      if constexpr (kFriction) in.v_spin = s.radius[i] * s.w[i].cross(in.normal);
      if constexpr (kRollingOn) {
        in.w_rel = motion.w_rel;
        in.inv_inertia_sum = s.inv_inertia[i];
        in.r_roll = s.radius[i];
        in.limit_share = 1.0 / std::max(cl.degree[i], 1);
        in.arm_inertia = s.radius[i] * s.inv_inertia[i];
      }
      if constexpr (kEpsd) {
        in.rolling_inertia = 1.0 / s.inv_inertia[i] + s.mass[i] * s.radius[i] * s.radius[i];
      }
      in.r_star = s.radius[i];
      in.m_star = s.mass[i];
      stage.batcher.Add(in, stage.model.Pair(s.material[i], wall.material), i, -1, rec, spring,
                        rolling_spring);
    }
  }
}

// The force stage, in blocks of ForceBlockSize particles: each block's pair
// and wall contacts are evaluated once each in batches of the contact law and
// their forces added to both particles of a pair within the block (Newton's
// third law). Then each particle adds the shares of its pairs listed in earlier
// blocks' rows from their share records and - with closing_kick - takes the second
// half kick of velocity Verlet. A particle's sums thus run in a fixed order
// whatever the thread count. The dissipation is booked from the dissipative
// forces' power in two halves (BookPending), less what the tangential and
// EPSD springs stored; the Hertz spring is a potential and left to the
// measured energy. Without the kick (the initial forces act over half a
// step) each half weighs dt/4. Without kLedger nothing is booked.
//
// The stage runs as one sweep over the particles in chunks of kBlock, so
// that a chunk's arrays are read from memory once per step, not once per
// pass (on beds larger than the last-level cache each pass streams them):
// with stage_options.drift, a chunk takes the opening kick and drift just before the
// first rows whose pairs reach it (ChunkPlan::drift_through), and a chunk's
// gather and closing kick run as soon as every row listing one of its
// particles is done (ChunkPlan::gather_after), else after the barrier.
// Neither changes an operation or its order, so the results are those of
// the passes one after the other.
template <bool kFriction, RollingKind kRolling, bool kLedger>
ForceStageOutcome ComputeForces(const Model& model, State& s, Workspace& ws,
                                const ForceStageOptions& stage_options) {
  const bool closing_kick = stage_options.closing_kick;
  constexpr bool kRotation = kFriction || kRolling != RollingKind::kNone;
  constexpr bool kRollingOn = kRolling != RollingKind::kNone;
  ContactList& cl = s.contacts;
  const size_t n = s.size();
  const double dt = model.numerics.time_step;
  const double booked = closing_kick ? 0.5 * dt : 0.25 * dt;  // s, each half
  const double pending = cl.pending_booking_dt;
  const StepConstants constants{dt, 1.0 / dt, model.numerics.epsd_damping_ratio, booked, pending};
  using Share = ShareRecord<kFriction, kRolling>;
  using Ledger = LedgerRecord<kFriction, kRolling>;
  const size_t partners = cl.partner.size();
  // with the ledger, a pair's springs are zeros unless its record acts,
  // except on a fresh list (BlockStage::springs_follow_records)
  const bool springs_follow = kLedger && cl.ledger_records.size() == partners * sizeof(Ledger);
  Ledger* const ledger = RecordsIn<Ledger>(&cl.ledger_records, kLedger ? partners : 0);
  Ledger* const wall_ledger =
      RecordsIn<Ledger>(&cl.wall_ledger_records, kLedger ? cl.wall.size() : 0);
  // the flags follow the records: on a fresh list none acts; a resumed run
  // has its records read back, and the flags are taken from them
  if (kLedger && !springs_follow) {
    AssignForRefill(&ws.touched, partners, uint8_t{0});
  } else if (kLedger && ws.touched.size() != partners) {
    ResizeForRefill(&ws.touched, partners);
    for (size_t k = 0; k < partners; ++k) ws.touched[k] = ledger[k].acting() ? 1 : 0;
  }
  const ChunkPlan& plan = PlanChunks(s, &ws);
  Share* const shares = RecordsIn<Share>(&cl.share_records, plan.share_records);
  // (with the ledger on a list that is not fresh, the share records of the
  // pairs apart in the last stage are zeros, and those of the pairs that
  // part in this one are cleared as they part; on a fresh list every apart
  // pair's is cleared)
  const bool prefetch = ForceStageBytes<kFriction, kRolling, kLedger>(
                            n, partners, plan.share_records) >= ws.prefetch_min_bytes;
  const size_t block = ForceBlockSize(n);
  const size_t blocks = (n + block - 1) / block;
  std::vector<Dissipation> lost_by_block(blocks);
  double max_ratio = 0.0;
  const std::vector<double> cost_before = CostBefore(cl, ws.block_seconds, n, block, blocks);
  if (ws.block_seconds.size() != blocks) ws.block_seconds.assign(blocks, 0.0);
  ws.sorted_candidates.resize(static_cast<size_t>(std::max(ws.threads, 1)));
  // each thread's own blocks (ThreadBlocks), which the others may take from
  std::vector<std::pair<size_t, size_t>> runs(static_cast<size_t>(std::max(ws.threads, 1)));
  for (size_t t = 0; t < runs.size(); ++t)
    runs[t] = ThreadBlocks(cost_before, static_cast<int>(t), static_cast<int>(runs.size()));
  BlockQueues queues(runs);
  int64_t taken_from_others = 0;
  const size_t chunks = BlockCount(n);
  // per chunk: its drift (0 to do, 1 under way, 2 done), and whether its
  // rows' contacts are done (flushed: their forces and records written)
  const std::unique_ptr<std::atomic<uint8_t>[]> drifted(new std::atomic<uint8_t>[chunks]);
  const std::unique_ptr<std::atomic<uint8_t>[]> rows_done(new std::atomic<uint8_t>[chunks]);
  for (size_t c = 0; c < chunks; ++c) {
    drifted[c].store(stage_options.drift ? 0 : 2, std::memory_order_relaxed);
    rows_done[c].store(0, std::memory_order_relaxed);
  }
  const double half_dt = 0.5 * dt;  // s
  // the opening kick and drift of chunk c (the operations of Step's own
  // pass), and its forces set to gravity; what it finds is kept in locals
  // first (the threads' outcomes share a cache line)
  const auto drift_chunk = [&](size_t c, ForceStageOutcome* out) [[gnu::noinline]] {
    DriftSkin skin;
    int64_t bad_position = -1;
    for (size_t i = c * kBlock; i < std::min(n, (c + 1) * kBlock); ++i) {
      KickAndDrift(s, i, dt, kRotation, &skin, &bad_position);
      s.force[i] = s.mass[i] * model.gravity;
      if constexpr (kRotation) s.torque[i].setZero();
    }
    out->skin |= skin;
    if (bad_position >= 0) KeepFirst(static_cast<size_t>(bad_position), &out->bad_position);
  };
  // chunks [first, last] drifted: each by the first thread to need it, the
  // others wait for it
  const auto drift_chunks = [&](size_t first, size_t last, ForceStageOutcome* out) {
    for (size_t c = first; c <= last; ++c) {
      uint8_t state = drifted[c].load(std::memory_order_acquire);
      if (state == 2) continue;
      if (state == 0 && drifted[c].compare_exchange_strong(state, 1, std::memory_order_acq_rel)) {
        drift_chunk(c, out);
        drifted[c].store(2, std::memory_order_release);
        continue;
      }
      while (drifted[c].load(std::memory_order_acquire) != 2) SpinPause();
    }
  };
  // the shares of chunk c's particles in pairs listed in earlier blocks'
  // rows, then the closing kick
  const auto gather_chunk = [&](size_t c, ForceStageOutcome* out) [[gnu::noinline]] {
    const size_t begin = c * kBlock, end = std::min(n, (c + 1) * kBlock);
    double max_acceleration2 = 0.0;  // m^2/s^4 (a local: see drift_chunk)
    // pairs from the block's first row on were added by the contact stage
    const int32_t own_pairs = cl.row[begin / block * block];
    for (size_t j = begin; j < end; ++j) {
      Vec3 f = s.force[j];
      Vec3 t = kRotation ? s.torque[j] : Vec3::Zero();
      // partner_pair is ascending: the pairs of earlier rows come first
      for (int32_t q = cl.partner_row[j]; q < cl.partner_row[j + 1]; ++q) {
        const int32_t k = cl.partner_pair[static_cast<size_t>(q)];
        if (k >= own_pairs) break;
        const Share& rec = shares[static_cast<size_t>(plan.record_slot[static_cast<size_t>(k)])];
        AddScaled(rec.normal_force, rec.normal, &f);
        if constexpr (kFriction) {
          AddScaled(-1.0, rec.tangential, &f);
          AddScaled(s.radius[j], rec.normal.cross(rec.tangential), &t);
        }
        if constexpr (kRollingOn) AddScaled(-1.0, rec.rolling, &t);
      }
      s.force[j] = f;
      if constexpr (kRotation) s.torque[j] = t;
      if (!closing_kick) continue;
      // (in locals, as in KickAndDrift)
      Vec3 v = s.v[j], w = s.w[j];
      AddScaled(half_dt * s.inv_mass[j], f, &v);
      s.v[j] = v;
      if constexpr (kRotation) {
        AddScaled(half_dt * s.inv_inertia[j], t, &w);
        s.w[j] = w;
      }
      if (!BothFinite(v, w)) KeepFirst(j, &out->bad_velocity);
      max_acceleration2 =
          std::max(max_acceleration2, f.squaredNorm() * s.inv_mass[j] * s.inv_mass[j]);
    }
    out->max_acceleration2 = std::max(out->max_acceleration2, max_acceleration2);
  };
  // true when every row listing a particle of chunk c is done
  const auto gather_ready = [&](size_t c) {
    for (size_t d = plan.gather_after[c]; d <= c; ++d)
      if (rows_done[d].load(std::memory_order_acquire) == 0) return false;
    return true;
  };
  std::vector<ForceStageOutcome> outcomes(runs.size());
  std::vector<size_t> left_waiting;  // the chunks still to gather at the barrier

#pragma omp parallel num_threads(ws.threads) reduction(max : max_ratio) \
    reduction(+ : taken_from_others)
  {
    // contacts: a block writes only its own particles and records (a
    // thread whose own blocks are done takes another's: BlockQueues)
    const auto queue = static_cast<size_t>(omp_get_thread_num());
    ForceStageOutcome& out = outcomes[queue];
    // chunks whose rows this thread ran and whose gather waits for rows of
    // another thread's blocks
    std::vector<size_t> waiting;
    for (int64_t next = queues.Next(queue, &taken_from_others); next >= 0;
         next = queues.Next(queue, &taken_from_others)) {
      const auto b = static_cast<size_t>(next);
      const double started = omp_get_wtime();
      // the batcher's bookings, and the pending halves' (a sum of its own,
      // which the batcher cannot touch, so it stays in registers)
      Dissipation lost, pending_lost;
      const size_t begin = b * block, end = std::min(n, (b + 1) * block);
      if (!stage_options.drift) {
        for (size_t i = begin; i < end; ++i) {
          s.force[i] = s.mass[i] * model.gravity;
          if constexpr (kRotation) s.torque[i].setZero();
        }
      }
      ContactBatcher<kFriction, kRolling, kLedger> batcher(constants, &s, &lost, &max_ratio, shares,
                                                           plan.record_slot.data());
      // the lists' room, for the pairs of the block's fullest kBlock rows
      int32_t fullest = 0;
      for (size_t rows_begin = begin; rows_begin < end; rows_begin += kBlock)
        fullest =
            std::max(fullest, cl.row[std::min(end, rows_begin + kBlock)] - cl.row[rows_begin]);
      std::vector<int32_t>& sorted =
          ws.sorted_candidates[static_cast<size_t>(omp_get_thread_num())];
      ResizeForRefill(&sorted, (kLedger ? 3 : 2) * static_cast<size_t>(fullest));
      const BlockStage<kFriction, kRolling, kLedger> stage{
          model,        s,       batcher,  ledger,         wall_ledger,
          end,          pending, prefetch, springs_follow, ws.touched.data(),
          &pending_lost};
      for (size_t rows_begin = begin; rows_begin < end; rows_begin += kBlock) {
        const size_t rows_end = std::min(end, rows_begin + kBlock);
        const size_t chunk = rows_begin / kBlock;
        drift_chunks(chunk, plan.drift_through[chunk], &out);
        QueuePairContacts(stage, rows_begin, rows_end, sorted.data());
        QueueWallContacts(stage, rows_begin, rows_end);
        batcher.Flush();
        rows_done[chunk].store(1, std::memory_order_release);
        waiting.push_back(chunk);
        std::erase_if(waiting, [&](size_t c) {
          if (!gather_ready(c)) return false;
          gather_chunk(c, &out);
          return true;
        });
      }
      lost += pending_lost;
      lost_by_block[b] = lost;
      // smoothed over steps, so that one slow step hardly moves the split
      double& seconds = ws.block_seconds[b];
      const double took = omp_get_wtime() - started;
      seconds = seconds > 0.0 ? 0.9 * seconds + 0.1 * took : took;
    }
    // the chunks whose rows listing them were still running, shared out
#pragma omp critical
    left_waiting.insert(left_waiting.end(), waiting.begin(), waiting.end());
#pragma omp barrier
#pragma omp for schedule(static)
    for (size_t q = 0; q < left_waiting.size(); ++q) gather_chunk(left_waiting[q], &out);
  }
  // the next kick and drift gives each thread the particles of its own run
  ws.thread_begin.resize(runs.size() + 1);
  for (size_t t = 0; t < runs.size(); ++t) ws.thread_begin[t] = std::min(n, runs[t].first * block);
  ws.thread_begin.back() = n;
  ws.blocks_taken_from_others += taken_from_others;
  s.max_overlap_ratio = std::max(s.max_overlap_ratio, max_ratio);
  Dissipation total;
  for (const Dissipation& lost : lost_by_block) total += lost;
  total.BookInto(&s.energy);
  cl.pending_booking_dt = booked;
  // the first bad particle of any thread; what the drifts found
  ForceStageOutcome outcome;
  for (const ForceStageOutcome& o : outcomes) {
    if (o.bad_velocity >= 0) KeepFirst(static_cast<size_t>(o.bad_velocity), &outcome.bad_velocity);
    if (o.bad_position >= 0) KeepFirst(static_cast<size_t>(o.bad_position), &outcome.bad_position);
    outcome.skin |= o.skin;
    outcome.max_acceleration2 = std::max(outcome.max_acceleration2, o.max_acceleration2);
  }
  return outcome;
}

// The dissipation still pending in the records of the contact list, booked
// at the current velocities (zero for a fresh list).
template <bool kFriction, RollingKind kRolling, bool kLedger>
Dissipation PendingDissipation(const State& s) {
  using Ledger = LedgerRecord<kFriction, kRolling>;
  const ContactList& cl = s.contacts;
  Dissipation lost;
  if (!kLedger || cl.ledger_records.size() != cl.partner.size() * sizeof(Ledger) ||
      cl.wall_ledger_records.size() != cl.wall.size() * sizeof(Ledger))
    return lost;
  const auto* records = reinterpret_cast<const Ledger*>(cl.ledger_records.data());
  const auto* wall_records = reinterpret_cast<const Ledger*>(cl.wall_ledger_records.data());
  const double weight = cl.pending_booking_dt;
  // the list's particles (one released since it was built has no candidates)
  const size_t listed = cl.row.empty() ? 0 : cl.row.size() - 1;
  for (size_t i = 0; i < listed; ++i) {
    for (int32_t kk = cl.row[i]; kk < cl.row[i + 1]; ++kk) {
      const auto k = static_cast<size_t>(kk);
      const auto j = static_cast<size_t>(cl.partner[k]);
      BookPending(records[k], PairMotion<kFriction, kRolling>(s, i, j), weight, &lost);
    }
    for (int32_t kk = cl.wall_row[i]; kk < cl.wall_row[i + 1]; ++kk) {
      BookPending(wall_records[static_cast<size_t>(kk)], WallMotion<kFriction, kRolling>(s, i),
                  weight, &lost);
    }
  }
  return lost;
}

// Calls visit.template operator()<kFriction, kRolling, kLedger>() for the
// effects e: the one place that maps run-time effects to the compiled stages.
template <bool kLedger, typename Visit>
auto WithForceEffects(const Effects& e, Visit&& visit) {
  switch (e.rolling) {
    case RollingKind::kNone:
      return e.friction ? visit.template operator()<true, RollingKind::kNone, kLedger>()
                        : visit.template operator()<false, RollingKind::kNone, kLedger>();
    case RollingKind::kPaper:
      return e.friction ? visit.template operator()<true, RollingKind::kPaper, kLedger>()
                        : visit.template operator()<false, RollingKind::kPaper, kLedger>();
    case RollingKind::kEpsd:
      break;
  }
  return e.friction ? visit.template operator()<true, RollingKind::kEpsd, kLedger>()
                    : visit.template operator()<false, RollingKind::kEpsd, kLedger>();
}

template <typename Visit>
auto WithEffects(const Effects& e, Visit&& visit) {
  return e.energy_ledger ? WithForceEffects<true>(e, visit) : WithForceEffects<false>(e, visit);
}

Effects EffectiveEffects(const Model& model, const Workspace& ws) {
  if (!ws.force_general) return model.effects;
  Effects all;
  all.friction = true;
  all.energy_ledger = model.effects.energy_ledger;
  all.rolling =
      model.effects.rolling == RollingKind::kNone ? RollingKind::kPaper : model.effects.rolling;
  return all;
}

ForceStageOutcome ComputeAllForces(const Model& model, State& s, Workspace& ws,
                                   const ForceStageOptions& options) {
  return WithEffects(EffectiveEffects(model, ws),
                     [&]<bool kFriction, RollingKind kRolling, bool kLedger>() {
                       return ComputeForces<kFriction, kRolling, kLedger>(model, s, ws, options);
                     });
}

Dissipation PendingDissipation(const Model& model, const State& s, const Workspace& ws) {
  return WithEffects(EffectiveEffects(model, ws),
                     [&]<bool kFriction, RollingKind kRolling, bool kLedger>() {
                       return PendingDissipation<kFriction, kRolling, kLedger>(s);
                     });
}

// m, the half skin of a particle at rest: half the scene's skin (a moving
// one gets more at a rebuild, ParticleHalfSkin).
double RestingHalfSkin(const Model& model) { return 0.5 * model.numerics.neighbor_skin; }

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
  s->half_skin.push_back(RestingHalfSkin(model));  // until the rebuild it calls for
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

// s, how long a chute particle due for release may wait in the column
// (kReleaseLag d_min at the feed velocity).
double ReleaseLagTime(const Model& model) {
  const double u = model.feeder.feed_velocity;  // m/s
  return u > 0.0 ? kReleaseLag * model.d_min / u : 0.0;
}

// True when the feed of a step that ends on clock (s) may release a chute
// particle although no particle passed its half skin: one is due and has
// waited its lag time (Step, feed).
bool ChuteMayRelease(const Model& model, const State& s, double clock) {
  const Feeder& feeder = model.feeder;
  if (s.next_feed >= static_cast<int64_t>(feeder.column.size())) return false;
  const double due = feeder.release_time[static_cast<size_t>(s.next_feed)];  // s
  return due <= clock && clock - due >= ReleaseLagTime(model);
}

// Reorders the particles by cell, over cells of the smallest diameter, in
// lexicographic order with the bed's longest axis slowest and its shortest
// fastest, so that particles near in space are near in memory: a pair's
// partners lie within a few layers of cells of each other, a window of a few
// thousand particles at most, which stays in the core's cache as the force
// stage sweeps the rows. (A Morton curve, used before, keeps most pairs
// closer but sends some across the bed at its coarse boundaries: in paired
// runs the 20k bed ran 1.04-1.14x and the 200k bed 0.95-1.16x as fast by
// cells, bench/RESULTS.md.) Leaves old index -> new index in ws->old_to_new (empty
// when the order did not change).
void ReorderSpatially(State* s, Workspace* ws) {
  ws->old_to_new.clear();
  const size_t n = s->size();
  Vec3 lo = s->x[0], hi = s->x[0];
  double d_min = 2.0 * s->radius[0];
  for (size_t i = 1; i < n; ++i) {
    lo = lo.cwiseMin(s->x[i]);
    hi = hi.cwiseMax(s->x[i]);
    d_min = std::min(d_min, 2.0 * s->radius[i]);
  }
  // at most 2^21 cells per axis, so a key fits 63 bits; a stray particle
  // far out coarsens the cells
  constexpr double kCellsPerAxis = 2097151.0;
  const double cell = std::max(d_min, (hi - lo).maxCoeff() / kCellsPerAxis);
  const Vec3 span = (hi - lo) / cell;  // cells per axis, less one
  int slow = 0, fast = 0;
  span.maxCoeff(&slow);
  span.minCoeff(&fast);
  if (fast == slow) fast = (slow + 1) % 3;  // a cube
  const int mid = 3 - slow - fast;
  const auto cells = [&](int axis) { return static_cast<uint64_t>(span[axis]) + 1; };
  const uint64_t n_mid = cells(mid), n_fast = cells(fast);
  std::vector<std::pair<uint64_t, int32_t>>& keyed = ws->cell_keys;
  ResizeForRefill(&keyed, n);
  for (size_t i = 0; i < n; ++i) {
    const Vec3 c = (s->x[i] - lo) / cell;
    const auto at = [&](int axis) { return static_cast<uint64_t>(c[axis]); };
    keyed[i] = {(at(slow) * n_mid + at(mid)) * n_fast + at(fast), static_cast<int32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  bool unchanged = true;
  for (size_t k = 0; k < n && unchanged; ++k)
    unchanged = keyed[k].second == static_cast<int32_t>(k);
  if (unchanged) return;
  ResizeForRefill(&ws->old_to_new, n);
  for (size_t k = 0; k < n; ++k)
    ws->old_to_new[static_cast<size_t>(keyed[k].second)] = static_cast<int32_t>(k);
  // array[k] = old array[keyed[k].second], in place: each cycle of the
  // permutation is walked once, one element held aside (no second array)
  std::vector<bool> placed(n);
  s->ForEachParticleArray([&](auto& array) {
    placed.assign(n, false);
    for (size_t start = 0; start < n; ++start) {
      if (placed[start]) continue;
      auto held = array[start];
      size_t k = start;
      for (;;) {
        placed[k] = true;
        const auto from = static_cast<size_t>(keyed[k].second);
        if (from == start) break;
        array[k] = array[from];
        k = from;
      }
      array[k] = held;
    }
  });
}

}  // namespace

void RebuildContacts(const Model& model, State* s, Workspace& ws) {
  // the old list's pending dissipation, at the velocities of this half step
  // (as the next contact stage would have booked it); the new list's records
  // start at zero
  PendingDissipation(model, *s, ws).BookInto(&s->energy);
  s->contacts.ledger_records.clear();
  s->contacts.wall_ledger_records.clear();
  if (s->size() >= std::max<size_t>(1, ws.spatial_sort_min_particles)) {
    ReorderSpatially(s, &ws);
  } else {
    ws.old_to_new.clear();  // order kept
  }
  // keep only the history, then build the new list into the old one's
  // arrays: the two lists never coexist (memory)
  SaveHistory(s->contacts, ws.old_to_new.empty() ? nullptr : &ws.old_to_new, &ws.saved_history);
  HistoryKinds kinds;
  kinds.tangential = model.effects.friction || ws.force_general;
  kinds.rolling = model.effects.rolling == RollingKind::kEpsd;
  // each particle's half skin from its speed now: a fast one (a filling's
  // falling stream) gets a wider one, so that it does not rebuild the bed
  // every few steps
  const double floor = RestingHalfSkin(model), g = model.gravity.norm();
  for (size_t i = 0; i < s->size(); ++i) {
    s->half_skin[i] = ws.particle_skins ? ParticleHalfSkin(floor, s->v[i].norm(), g,
                                                           model.numerics.time_step, model.d_max)
                                        : floor;
  }
  BuildContactList(s->x, s->radius, s->half_skin, model.walls, ws.threads, kinds, &s->contacts);
  RestoreHistory(ws.saved_history, &s->contacts);
  s->x_at_build = s->x;
  ++s->neighbor_rebuilds;
  ws.next_drift_within_skin = -1;  // the skins changed: the next drift checks
  ws.chunk_plan.rebuilds = -1;     // a new list
}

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
  // every particle the run will have: no doubling while the chute feeds
  const size_t capacity = model.particles.size() + model.feeder.column.size();
  state->ForEachParticleArray([&](auto& array) { array.reserve(capacity); });
  for (size_t i = 0; i < model.particles.size(); ++i) {
    AppendParticle(model.particles[i], model, static_cast<int64_t>(i), state);
    state->energy.initial += MechanicalEnergy(model, *state, i);
  }
  state->next_snapshot_time = 0.0;
  RebuildContacts(model, state, *ws);
  state->neighbor_rebuilds = 0;
  // the first kick applies these forces over half a step only
  ComputeAllForces(model, *state, *ws, {.closing_kick = false});
}

std::optional<HealthError> Step(const Model& model, State* state, Workspace* ws) {
  State& s = *state;
  const double dt = model.numerics.time_step;
  const bool rotation = EffectiveEffects(model, *ws).rotation();
  const size_t n = s.size();

  // kick and drift: in the force stage, chunk by chunk, when the last
  // step's drift found that none will take a particle past its half skin
  // (DriftSkin) and no chute particle can be released (neither calls for a
  // rebuild before the forces), else here
  const bool fused = ws->fuse_drift && ws->next_drift_within_skin == s.step &&
                     ws->next_drift_state == &s && !ChuteMayRelease(model, s, s.feed_clock + dt);
  DriftSkin skin;
  int64_t bad = -1;
  if (!fused) {
#pragma omp parallel num_threads(ws->threads)
    {
      DriftSkin skin_here;
      int64_t bad_here = -1;
      const auto [begin, end] =
          ThreadParticles(*ws, n, omp_get_thread_num(), omp_get_num_threads());
      for (size_t i = begin; i < end; ++i) {
        KickAndDrift(s, i, dt, rotation, &skin_here, &bad_here);
      }
#pragma omp critical
      {
        skin |= skin_here;
        if (bad_here >= 0) KeepFirst(static_cast<size_t>(bad_here), &bad);
      }
    }
  }
  const bool beyond_skin = skin.beyond;
  const int64_t this_step = s.step + 1;
  s.time = static_cast<double>(this_step) * dt;
  const auto bad_position = [&](int64_t i) {
    return HealthError{"diverged", "particle position or spin is not finite", this_step,
                       s.id[static_cast<size_t>(i)],
                       s.x[static_cast<size_t>(i)].allFinite() ? "angular_velocity" : "position"};
  };
  if (bad >= 0) return bad_position(bad);

  // feed: the column moves down at the feed velocity while its outlet is
  // free; a heap grown up to the exit blocks it (the column waits, as a real
  // chute stops discharging), so no particle is released into another. A
  // particle that passed the exit waits in the column, moving with it, until
  // the list is rebuilt anyway or the column has carried it kReleaseLag d_min
  // past the exit (a rebuild per released particle was most of a filling's
  // rebuilds); then every particle past the exit is released at once.
  bool released = false;
  const Feeder& feeder = model.feeder;
  if (s.next_feed < static_cast<int64_t>(feeder.column.size())) {
    const double clock = s.feed_clock + dt;
    const double lag_time = ReleaseLagTime(model);
    bool blocked = false;
    while (s.next_feed < static_cast<int64_t>(feeder.column.size()) &&
           feeder.release_time[static_cast<size_t>(s.next_feed)] <= clock) {
      const double waited = clock - feeder.release_time[static_cast<size_t>(s.next_feed)];  // s
      if (!beyond_skin && !released && waited < lag_time) break;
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
  const bool rebuild = released || beyond_skin;
  if (rebuild) RebuildContacts(model, &s, *ws);

  // forces and the closing kick
  const ForceStageOutcome outcome =
      ComputeAllForces(model, s, *ws, {.drift = fused, .closing_kick = true});
  const size_t m = s.size();
  ++s.step;
  s.particle_steps += static_cast<double>(m);
  // the next step drifts in its force stage when no particle can pass its
  // half skin in it (NextDriftStaysWithinSkin) and the list is not new (its
  // skins are); a drift in the force stage that took one past (the state
  // was changed between steps: the step ran on a list a step too old)
  // leaves the next step to rebuild
  if (fused) {
    skin = outcome.skin;
    ++ws->drifts_in_force_stage;
  }
  if (fused && skin.beyond) ++ws->late_rebuilds;
  ws->next_drift_within_skin =
      !rebuild && NextDriftStaysWithinSkin(skin, outcome.max_acceleration2, dt) ? s.step : -1;
  ws->next_drift_state = &s;
  if (outcome.bad_position >= 0) return bad_position(outcome.bad_position);
  const int64_t bad_velocity = outcome.bad_velocity;
  if (bad_velocity >= 0) {
    const auto i = static_cast<size_t>(bad_velocity);
    return HealthError{"diverged", "particle velocity is not finite", s.step, s.id[i],
                       s.v[i].allFinite() ? "angular_velocity" : "velocity"};
  }
  if (s.max_overlap_ratio > kOverlapAbortRatio) {
    // an overlap beyond the smaller radius: find the pair for the report
    for (size_t i = 0; i < m; ++i) {
      for (int32_t kk = s.contacts.row[i]; kk < s.contacts.row[i + 1]; ++kk) {
        const auto j = static_cast<size_t>(s.contacts.partner[static_cast<size_t>(kk)]);
        const double overlap = s.radius[i] + s.radius[j] - (s.x[j] - s.x[i]).norm();
        if (overlap > 2.0 * kOverlapAbortRatio * std::min(s.radius[i], s.radius[j])) {
          return HealthError{"overlap",
                             "overlap of particles " + std::to_string(s.id[i]) + " and " +
                                 std::to_string(s.id[j]) + " is " + std::to_string(overlap) +
                                 " m, beyond the smaller radius: the time step is too " +
                                 "large or the stiffness too low for the impact speeds",
                             s.step, s.id[i], "overlap"};
        }
      }
      for (int32_t kk = s.contacts.wall_row[i]; kk < s.contacts.wall_row[i + 1]; ++kk) {
        const WallPlane& wall =
            model.walls[static_cast<size_t>(s.contacts.wall[static_cast<size_t>(kk)])];
        const double overlap = s.radius[i] - WallDistance(wall, s.x[i]);
        if (overlap > 2.0 * kOverlapAbortRatio * s.radius[i]) {
          return HealthError{"overlap",
                             "particle " + std::to_string(s.id[i]) + " overlaps wall " +
                                 wall.label + " by " + std::to_string(overlap) +
                                 " m, beyond its radius (" + std::to_string(s.radius[i]) +
                                 " m), at t = " + std::to_string(s.time) + " s moving at " +
                                 std::to_string(s.v[i].norm()) + " m/s",
                             s.step, s.id[i], "overlap"};
        }
      }
    }
  }
  return std::nullopt;
}

std::string OverlapWarning(double max_overlap_ratio) {
  if (!(max_overlap_ratio > kHertzRangeRatio)) return "";
  char text[320];
  std::snprintf(text, sizeof text,
                "warning: an overlap reached %.1f %% of the smaller diameter, past the %.0f %% "
                "beyond which the Hertz law is far outside its range: the stiffness is too low "
                "for this scene's impacts (numerics.stiffness_scale, docs/accuracy-cost.md)",
                100.0 * max_overlap_ratio, 100.0 * kHertzRangeRatio);
  return text;
}

EnergyAccounts ClosedEnergyAccounts(const Model& model, const State& s, const Workspace& ws) {
  EnergyAccounts closed = s.energy;
  PendingDissipation(model, s, ws).BookInto(&closed);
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

}  // namespace segfill
