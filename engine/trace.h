// Contact traces (output.traces; docs/outputs.md): the numbers the contact
// law computed for chosen contacts, step by step, in traces.csv.
//
// In a step that traces, the force stage's batcher hands each evaluated
// batch to its thread's TraceLanes (ContactBatcher::Flush), which keeps the
// lanes that touch a traced particle: the contact law's own results
// (overlap, normal, forces, moment) and inputs (velocities), no number
// computed again. In the other steps, and in a scene without traces,
// Workspace::trace is null and the force stage takes one branch per batch.
// After the step the ContactTracer picks the traced contacts out of what was
// kept, in a fixed order whatever the thread count, from their particle's
// side, and TraceFile appends them to traces.csv; a run resumed from a
// checkpoint continues the file after the rows up to its step.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "analysis/trace_summary.h"
#include "contact_batch.h"
#include "model.h"
#include "state.h"
#include "step.h"

namespace segfill {

// One traced contact in one step, from body i's side: what the contact law
// computed in that step (at the half-step velocities velocity Verlet gives it).
struct TraceSample {
  int64_t step = 0;
  double time = 0.0;                        // s
  int64_t particle = 0;                     // id of body i
  int64_t other = -1;                       // id of body j; -1 for a wall
  int wall = -1;                            // index into Model::walls; -1 for a pair
  double overlap = 0.0;                     // m
  Vec3 normal = Vec3::Zero();               // unit, from i towards j or the wall
  double normal_force = 0.0;                // N, >= 0, on i along -normal
  double damping = 0.0;                     // N, the dashpot's part of normal_force
  bool sliding = false;                     // F_t on the Coulomb limit
  Vec3 tangential = Vec3::Zero();           // N, F_t on i
  double normal_velocity = 0.0;             // m/s, (v_i - v_j).normal, > 0 approaching
  Vec3 tangential_velocity = Vec3::Zero();  // m/s, the contact point's, i's less j's
  Vec3 rolling = Vec3::Zero();              // N m, the rolling moment on i
  Vec3 rolling_spin = Vec3::Zero();         // rad/s, w_i - w_j less its part along normal
};

namespace detail {

class TraceCapture;

// One thread's share of a force stage that traces.
class TraceLanes {
 public:
  // Keeps the lanes of the evaluated batch b that touch a traced particle,
  // from the side of the lane's first body: particle index first[l]; its
  // second as the batcher numbers it, second[l] >= 0 a particle index, -1 a
  // wall, -2 - k the partner of pair candidate k.
  void Keep(const ContactBatch& b, const size_t* first, const int64_t* second);

 private:
  friend class TraceCapture;
  const TraceCapture* capture_ = nullptr;
  std::vector<TraceSample> samples_;
};

// What the force stage keeps in a step that traces (Workspace::trace).
class TraceCapture {
 public:
  // ids: the particles whose contacts are kept
  TraceCapture(const Model& model, std::vector<int64_t> ids);
  // Forgets what the last stage kept.
  void Clear();
  // Before the force stage on s, with threads threads and, with friction,
  // the contact-point velocity the law computed (else the spin's part is
  // added here, as the law would).
  void Begin(const State& s, int threads, bool friction);
  // Thread t's lanes.
  TraceLanes* Lanes(int t) { return &lanes_[static_cast<size_t>(t)]; }
  // What the stage kept, every thread's, in no particular order.
  std::vector<TraceSample> Take();

 private:
  friend class TraceLanes;
  bool Traced(size_t index) const { return traced_[index] != 0; }
  // the wall of particle index i whose contact lane l of b is (its
  // candidates' walls compared with the lane's normal and overlap); -1: none
  int WallOf(size_t i, const ContactBatch& b, int l) const;

  const Model& model_;
  std::vector<int64_t> ids_;  // sorted
  const State* state_ = nullptr;
  bool friction_ = false;
  // per particle index, 1 when traced: made for a list (and its numbering)
  std::vector<uint8_t> traced_;
  int64_t traced_rebuilds_ = -1;
  std::vector<TraceLanes> lanes_;
};

}  // namespace detail

// The scene's output.traces through a run: which steps trace, which of the
// contacts the force stage kept are traced (and which partners the
// "first_contacts" entries have claimed), and from which side.
class ContactTracer {
 public:
  explicit ContactTracer(const Model& model);
  bool active() const { return !targets_.empty(); }
  // Before the force stage that computes step `step` (the initial forces:
  // step 0): points ws->trace at the capture when the step is on the trace
  // interval, else leaves it null.
  void Arm(int64_t step, Workspace* ws);
  // After it (s the state then): the traced contacts, one sample each, from
  // the side of the first output.traces entry that traces them, ordered by
  // the smaller particle id, then pairs before walls, then the other id or
  // the wall; ws->trace is null again.
  std::vector<TraceSample> Collect(const State& s, Workspace* ws);
  // A resumed run: the partners the "first_contacts" entries claimed, from
  // the rows written before its checkpoint (in their order).
  void Replay(const std::vector<analysis::TraceRow>& rows);

 private:
  struct Target {
    enum Kind { kPair, kWall, kAnyWall, kFirstContacts } kind = kPair;
    int64_t particle = 0;
    int64_t other = -1;            // kPair
    std::vector<int> planes;       // kWall: the Model::walls of the scene's wall
    int64_t first_contacts = 0;    // kFirstContacts
    std::vector<int64_t> claimed;  // kFirstContacts: other ids, and -1 - wall for walls
  };
  // The id whose side a contact of particles a and b (wall: a and wall w)
  // is traced from, or -1 when no entry traces it; claims a partner for the
  // "first_contacts" entries with room.
  int64_t Match(int64_t a, int64_t b, int wall);

  const Model& model_;
  std::vector<Target> targets_;
  int64_t interval_ = 1;
  detail::TraceCapture capture_;
  bool armed_ = false;
};

// The planes (indices into Model::walls) of the scene's walls[index]: the
// plane, or the box's faces.
std::vector<int> PlanesOfSceneWall(const Model& model, int index);

// traces.csv: analysis::kTraceCsvHeader, then a row per sample, every number
// the shortest decimal that reads back as the same double.
class TraceFile {
 public:
  // A new file at path with its header; or, for a run resumed at
  // resumed_step (>= 0), the file continued after its rows up to that step
  // (later ones, written after the checkpoint, are dropped; kept gets the
  // rows kept). False with *error when it cannot be written.
  bool Open(const std::filesystem::path& path, int64_t resumed_step,
            std::vector<analysis::TraceRow>* kept, std::string* error);
  void Append(const Model& model, const std::vector<TraceSample>& samples);
  // Makes the rows so far reach the file (before a checkpoint).
  void Flush();

 private:
  std::ofstream out_;
};

// One row of traces.csv (with its '\n').
std::string TraceCsvRow(const Model& model, const TraceSample& t);

}  // namespace segfill
