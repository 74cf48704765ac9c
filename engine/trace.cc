#include "trace.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <tuple>

#include "analysis/bed_readers.h"
#include "neighbor_search.h"

namespace segfill {

namespace detail {

void TraceLanes::Keep(const ContactBatch& b, const size_t* first, const int64_t* second) {
  using lane::V3;
  const TraceCapture& capture = *capture_;
  const State& s = *capture.state_;
  for (int l = 0; l < b.count; ++l) {
    const size_t i = first[l];
    const int64_t code = second[l];
    const int64_t j = code >= 0    ? code
                      : code <= -2 ? s.contacts.partner[static_cast<size_t>(-2 - code)]
                                   : -1;
    if (!capture.Traced(i) && !(j >= 0 && capture.Traced(static_cast<size_t>(j)))) continue;
    const auto uj = static_cast<size_t>(std::max<int64_t>(j, 0));
    TraceSample t;
    t.particle = s.id[i];
    t.other = j >= 0 ? s.id[uj] : -1;
    t.wall = j >= 0 ? -1 : capture.WallOf(i, b, l);
    // the law's results and inputs
    t.overlap = b.overlap[l];
    t.normal = b.normal.Get(l);
    t.normal_force = b.normal_force[l];
    t.damping = b.damping[l];
    t.sliding = b.sliding[l] != 0.0;
    t.tangential = b.tangential.Get(l);
    t.rolling = b.rolling.Get(l);
    // the velocities as the law forms them from its inputs (the same
    // operations: the same bits)
    const V3 n = lane::Load(b.normal, l);
    const V3 v_rel = lane::Load(b.v_rel, l);
    const double v_n = lane::Dot(v_rel, n);
    V3 v_spin = lane::Load(b.v_spin, l);
    const auto spin = [&](size_t k) { return V3{s.w[k].x(), s.w[k].y(), s.w[k].z()}; };
    const V3 w_j = j >= 0 ? spin(uj) : V3{0.0, 0.0, 0.0};
    if (!capture.friction_) {
      // (the law needs none without friction) the spin's part, as it would form it
      const double r_j = j >= 0 ? s.radius[uj] : 0.0;
      v_spin = lane::Cross(s.radius[i] * spin(i) + r_j * w_j, n);
    }
    const V3 v_t = v_rel - v_n * n + v_spin;
    const V3 w_rel = spin(i) - w_j;
    const V3 w_r = w_rel - lane::Dot(n, w_rel) * n;
    t.normal_velocity = v_n;
    t.tangential_velocity = Vec3(v_t.x, v_t.y, v_t.z);
    t.rolling_spin = Vec3(w_r.x, w_r.y, w_r.z);
    samples_.push_back(t);
  }
}

TraceCapture::TraceCapture(const Model& model, std::vector<int64_t> ids)
    : model_(model), ids_(std::move(ids)) {
  std::sort(ids_.begin(), ids_.end());
  ids_.erase(std::unique(ids_.begin(), ids_.end()), ids_.end());
}

void TraceCapture::Clear() {
  for (TraceLanes& lanes : lanes_) lanes.samples_.clear();
}

void TraceCapture::Begin(const State& s, int threads, bool friction) {
  if (state_ != &s || traced_rebuilds_ != s.neighbor_rebuilds || traced_.size() != s.size()) {
    // the particles are renumbered (and released) only at a rebuild
    traced_.assign(s.size(), 0);
    for (size_t i = 0; i < s.size(); ++i)
      traced_[i] = std::binary_search(ids_.begin(), ids_.end(), s.id[i]) ? 1 : 0;
    traced_rebuilds_ = s.neighbor_rebuilds;
  }
  state_ = &s;
  friction_ = friction;
  lanes_.resize(static_cast<size_t>(std::max(threads, 1)));
  for (TraceLanes& lanes : lanes_) lanes.capture_ = this;
}

std::vector<TraceSample> TraceCapture::Take() {
  std::vector<TraceSample> all;
  for (TraceLanes& lanes : lanes_) {
    all.insert(all.end(), lanes.samples_.begin(), lanes.samples_.end());
    lanes.samples_.clear();
  }
  return all;
}

int TraceCapture::WallOf(size_t i, const ContactBatch& b, int l) const {
  const ContactList& cl = state_->contacts;
  const Vec3 normal = b.normal.Get(l);
  for (int32_t k = cl.wall_row[i]; k < cl.wall_row[i + 1]; ++k) {
    const int w = cl.wall[static_cast<size_t>(k)];
    const WallPlane& wall = model_.walls[static_cast<size_t>(w)];
    // as the contact stage queued it: normal -wall.normal, overlap r - distance
    if (-wall.normal == normal &&
        state_->radius[i] - WallDistance(wall, state_->x[i]) == b.overlap[l])
      return w;
  }
  return -1;
}

}  // namespace detail

namespace {

// The ids whose contacts the force stage keeps: every entry's particle and
// other particle.
std::vector<int64_t> TracedIds(const v1::Output& output) {
  std::vector<int64_t> ids;
  for (const v1::TracedContact& t : output.traces()) {
    ids.push_back(t.particle());
    if (t.has_other_particle()) ids.push_back(t.other_particle());
  }
  return ids;
}

// The sample seen from body j's side.
TraceSample FromOtherSide(TraceSample t) {
  std::swap(t.particle, t.other);
  t.normal = -t.normal;
  t.tangential = -t.tangential;
  t.tangential_velocity = -t.tangential_velocity;
  t.rolling = -t.rolling;
  t.rolling_spin = -t.rolling_spin;
  return t;
}

// smaller id, pairs before walls, then the other id or the wall
std::tuple<int64_t, int, int64_t> OrderKey(const TraceSample& t) {
  if (t.wall >= 0) return {t.particle, 1, t.wall};
  return {std::min(t.particle, t.other), 0, std::max(t.particle, t.other)};
}

void AppendNumber(std::string* out, double v) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out->append(buf, ec == std::errc() ? end : buf);
}

void AppendVector(std::string* out, const Vec3& v) {
  AppendNumber(out, v.norm());
  for (int a = 0; a < 3; ++a) {
    out->push_back(',');
    AppendNumber(out, v[a]);
  }
}

// The step of a row of traces.csv (its second column); -1 when it has none.
int64_t RowStep(std::string_view line) {
  const std::vector<std::string_view> fields = analysis::CsvFields(line);
  if (fields.size() < 2) return -1;
  const auto step = analysis::FieldNumber(fields[1]);
  return step ? static_cast<int64_t>(*step) : -1;
}

}  // namespace

std::vector<int> PlanesOfSceneWall(const Model& model, int index) {
  // labelled "walls[index]", a box's faces "walls[index].x_min" and the like
  const std::string label = "walls[" + std::to_string(index) + "]";
  std::vector<int> planes;
  for (size_t w = 0; w < model.walls.size(); ++w) {
    const std::string& l = model.walls[w].label;
    if (l == label || l.starts_with(label + ".")) planes.push_back(static_cast<int>(w));
  }
  return planes;
}

ContactTracer::ContactTracer(const Model& model)
    : model_(model), capture_(model, TracedIds(model.scene.output())) {
  const v1::Output& output = model.scene.output();
  interval_ = output.has_trace_interval() ? std::max<int64_t>(1, output.trace_interval()) : 1;
  for (const v1::TracedContact& t : output.traces()) {
    Target target;
    target.particle = t.particle();
    switch (t.partner_case()) {
      case v1::TracedContact::kOtherParticle:
        target.kind = Target::kPair;
        target.other = t.other_particle();
        break;
      case v1::TracedContact::kWall:
        target.kind = Target::kWall;
        target.planes = PlanesOfSceneWall(model, t.wall());
        break;
      case v1::TracedContact::kAnyWall:
        target.kind = Target::kAnyWall;
        break;
      case v1::TracedContact::kFirstContacts:
      case v1::TracedContact::PARTNER_NOT_SET:  // (refused by ValidateScene)
        target.kind = Target::kFirstContacts;
        target.first_contacts = t.first_contacts();
        break;
    }
    targets_.push_back(std::move(target));
  }
}

void ContactTracer::Arm(int64_t step, Workspace* ws) {
  armed_ = active() && step % interval_ == 0;
  capture_.Clear();
  ws->trace = armed_ ? &capture_ : nullptr;
}

int64_t ContactTracer::Match(int64_t a, int64_t b, int wall) {
  int64_t side = -1;
  for (Target& t : targets_) {
    bool traced = false;
    switch (t.kind) {
      case Target::kPair:
        traced =
            wall < 0 && ((a == t.particle && b == t.other) || (a == t.other && b == t.particle));
        break;
      case Target::kWall:
        traced = wall >= 0 && a == t.particle &&
                 std::find(t.planes.begin(), t.planes.end(), wall) != t.planes.end();
        break;
      case Target::kAnyWall:
        traced = wall >= 0 && a == t.particle;
        break;
      case Target::kFirstContacts: {
        if (a != t.particle && (wall >= 0 || b != t.particle)) break;
        const int64_t partner = wall >= 0 ? -1 - wall : a == t.particle ? b : a;
        traced = std::find(t.claimed.begin(), t.claimed.end(), partner) != t.claimed.end();
        if (!traced && static_cast<int64_t>(t.claimed.size()) < t.first_contacts) {
          t.claimed.push_back(partner);
          traced = true;
        }
        break;
      }
    }
    if (traced && side < 0) side = t.particle;
  }
  return side;
}

std::vector<TraceSample> ContactTracer::Collect(const State& s, Workspace* ws) {
  ws->trace = nullptr;
  if (!armed_) return {};
  armed_ = false;
  std::vector<TraceSample> kept = capture_.Take();
  std::sort(kept.begin(), kept.end(),
            [](const TraceSample& x, const TraceSample& y) { return OrderKey(x) < OrderKey(y); });
  std::vector<TraceSample> traced;
  for (const TraceSample& t : kept) {
    const int64_t side = Match(t.particle, t.other, t.wall);
    if (side < 0) continue;
    traced.push_back(side == t.particle ? t : FromOtherSide(t));
    traced.back().step = s.step;
    traced.back().time = s.time;
  }
  return traced;
}

void ContactTracer::Replay(const std::vector<analysis::TraceRow>& rows) {
  std::map<std::string, int> wall_index;
  for (size_t w = 0; w < model_.walls.size(); ++w)
    wall_index[model_.walls[w].label] = static_cast<int>(w);
  for (const analysis::TraceRow& r : rows) {
    const auto wall = wall_index.find(r.wall);
    if (!r.wall.empty() && wall == wall_index.end()) continue;  // (not this scene's)
    Match(r.i, r.j, r.wall.empty() ? -1 : wall->second);
  }
}

std::string TraceCsvRow(const Model& model, const TraceSample& t) {
  std::string row;
  AppendNumber(&row, t.time);
  row += ',';
  row += std::to_string(t.step);
  row += ',';
  row += std::to_string(t.particle);
  row += ',';
  if (t.wall < 0) row += std::to_string(t.other);
  row += ',';
  if (t.wall >= 0) row += model.walls[static_cast<size_t>(t.wall)].label;
  for (const double v : {t.overlap, t.normal_force, t.damping}) {
    row += ',';
    AppendNumber(&row, v);
  }
  row += t.sliding ? ",1," : ",0,";
  AppendVector(&row, t.tangential);
  row += ',';
  AppendNumber(&row, t.normal_velocity);
  for (const Vec3* v : {&t.tangential_velocity, &t.rolling, &t.rolling_spin}) {
    row += ',';
    AppendVector(&row, *v);
  }
  for (int a = 0; a < 3; ++a) {
    row += ',';
    AppendNumber(&row, t.normal[a]);
  }
  row += '\n';
  return row;
}

bool TraceFile::Open(const std::filesystem::path& path, int64_t resumed_step,
                     std::vector<analysis::TraceRow>* kept, std::string* error) {
  std::string text;
  std::string read_error;
  const bool continued = resumed_step >= 0 && analysis::ReadTextFile(path, &text, &read_error);
  if (continued) {
    // the rows up to the step: the header, then whole lines while their
    // step is not past it (the rows are in step order)
    size_t keep = 0, pos = 0;
    std::string_view line;
    for (bool header = true; analysis::NextLine(text, &pos, &line); header = false) {
      if (pos == text.size() && text.back() != '\n') break;  // a line cut short
      if (!header && RowStep(line) > resumed_step) break;
      keep = pos;
    }
    text.resize(keep);
    std::string parse_error;
    if (!text.empty() && !analysis::ParseTraceCsv(text, kept, &parse_error)) {
      *error = path.string() + ": " + parse_error;
      return false;
    }
    std::error_code ec;
    std::filesystem::resize_file(path, keep, ec);
    if (ec) {
      *error = path.string() + ": " + ec.message();
      return false;
    }
  }
  const bool fresh = !continued || text.empty();
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  out_.open(path, fresh ? std::ios::binary | std::ios::trunc : std::ios::binary | std::ios::app);
  if (fresh) out_ << analysis::kTraceCsvHeader << '\n';
  if (!out_) {
    *error = path.string() + ": cannot write the contact traces";
    return false;
  }
  return true;
}

void TraceFile::Append(const Model& model, const std::vector<TraceSample>& samples) {
  for (const TraceSample& t : samples) out_ << TraceCsvRow(model, t);
}

void TraceFile::Flush() { out_.flush(); }

}  // namespace segfill
