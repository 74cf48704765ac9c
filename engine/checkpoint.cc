#include "checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <type_traits>

#include "runner.h"
#include "scene_io.h"

namespace segfill {

namespace {

// 02: wall_time; 03: the force stage's records, whose dissipation is half
// booked; 04: the row owner of each pair candidate; 05: the engine version
// on its own, before the scene's fingerprint; 06: each particle's half skin;
// 07: the ledger's records in single precision, the shares apart; 08: the
// ledger's records padded to whole 16 B; 09: the contacts' impact cycles;
// 10: the impact cycles in 16 B
constexpr char kMagic[8] = {'S', 'E', 'G', 'F', 'C', 'K', '1', '0'};

class Writer {
 public:
  template <typename T>
  void Put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* bytes = reinterpret_cast<const char*>(&value);
    data_.append(bytes, sizeof(T));
  }
  template <typename T>
  void PutVector(const std::vector<T>& values) {
    Put<uint64_t>(values.size());
    const auto* bytes = reinterpret_cast<const char*>(values.data());
    data_.append(bytes, values.size() * sizeof(T));
  }
  void PutString(const std::string& s) {
    Put<uint64_t>(s.size());
    data_.append(s);
  }
  const std::string& data() const { return data_; }

 private:
  std::string data_;
};

class Reader {
 public:
  explicit Reader(std::string data) : data_(std::move(data)) {}
  template <typename T>
  bool Get(T* value) {
    if (pos_ + sizeof(T) > data_.size()) return false;
    std::memcpy(value, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  template <typename T>
  bool GetVector(std::vector<T>* values) {
    uint64_t n = 0;
    if (!Get(&n) || n > (data_.size() - pos_) / sizeof(T)) return false;
    values->resize(n);
    std::memcpy(static_cast<void*>(values->data()), data_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return true;
  }
  bool GetString(std::string* s) {
    uint64_t n = 0;
    if (!Get(&n) || n > data_.size() - pos_) return false;
    s->assign(data_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  bool AtEnd() const { return pos_ == data_.size(); }

 private:
  std::string data_;
  size_t pos_ = 0;
};

// FNV-1a, 64 bit: a fingerprint, not a security hash.
uint64_t Fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

template <typename Visitor>
void VisitState(State& s, Visitor&& v) {
  v(s.x), v(s.v), v(s.w), v(s.force), v(s.torque), v(s.radius), v(s.mass), v(s.inv_mass);
  v(s.inv_inertia), v(s.material), v(s.id), v(s.x_at_build), v(s.half_skin);
  ForEachListArray(s.contacts, v);
  v(s.contacts.ledger_records), v(s.contacts.wall_ledger_records);
}

}  // namespace

std::string SceneFingerprint(const Model& model) {
  return std::to_string(Fnv1a(CanonicalSceneJson(model.scene)));
}

bool WriteCheckpoint(const std::filesystem::path& path, const Model& model, const State& state,
                     std::string* error) {
  Writer w;
  w.Put(kMagic);
  w.PutString(EngineVersion());
  w.PutString(SceneFingerprint(model));
  State& s = const_cast<State&>(state);
  VisitState(s, [&](auto& vec) { w.PutVector(vec); });
  w.Put(s.step), w.Put(s.time), w.Put(s.next_feed), w.Put(s.feed_clock), w.Put(s.feed_blocked_time),
      w.Put(s.rest_since), w.Put(s.max_overlap_ratio);
  w.Put(s.neighbor_rebuilds), w.Put(s.particle_steps), w.Put(s.next_snapshot_time),
      w.Put(s.snapshot_index), w.Put(s.energy), w.Put(s.wall_time),
      w.Put(s.contacts.pending_booking_dt);

  const std::filesystem::path tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) {
    *error = tmp.string() + ": " + std::strerror(errno);
    return false;
  }
  const std::string& data = w.data();
  size_t written = 0;
  while (written < data.size()) {
    const ssize_t n = ::write(fd, data.data() + written, data.size() - written);
    if (n <= 0) {
      *error = tmp.string() + ": write failed: " + std::strerror(errno);
      ::close(fd);
      return false;
    }
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    *error = tmp.string() + ": fsync failed";
    return false;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    *error = path.string() + ": " + ec.message();
    return false;
  }
  return true;
}

bool ReadCheckpoint(const std::filesystem::path& path, const Model& model, State* state,
                    std::string* error, CheckpointRefusal* refusal, EngineCheck engine_check) {
  CheckpointRefusal ignored;
  CheckpointRefusal& why = refusal != nullptr ? *refusal : ignored;
  why = CheckpointRefusal::kUnreadable;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path.string() + ": cannot open checkpoint";
    return false;
  }
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Reader r(std::move(data));
  char magic[8];
  std::string engine, fingerprint;
  // the magic's last two characters are the format's version
  if (!r.Get(&magic) || std::memcmp(magic, kMagic, 6) != 0) {
    *error = path.string() + ": not a segfill checkpoint";
    return false;
  }
  if (std::memcmp(magic, kMagic, 8) != 0) {
    *error = path.string() + ": checkpoint format " + std::string(magic + 6, 2) +
             ", this engine reads format " + std::string(kMagic + 6, 2);
    why = CheckpointRefusal::kOtherEngine;
    return false;
  }
  if (!r.GetString(&engine) || !r.GetString(&fingerprint)) {
    *error = path.string() + ": not a segfill checkpoint";
    return false;
  }
  if (engine != EngineVersion() && engine_check == EngineCheck::kSameEngine) {
    *error =
        path.string() + ": checkpoint of engine " + engine + ", this is engine " + EngineVersion();
    why = CheckpointRefusal::kOtherEngine;
    return false;
  }
  if (fingerprint != SceneFingerprint(model)) {
    *error = path.string() + ": checkpoint belongs to another scene";
    why = CheckpointRefusal::kOtherScene;
    return false;
  }
  State s;
  bool ok = true;
  VisitState(s, [&](auto& vec) { ok = ok && r.GetVector(&vec); });
  ok = ok && r.Get(&s.step) && r.Get(&s.time) && r.Get(&s.next_feed) && r.Get(&s.feed_clock) &&
       r.Get(&s.feed_blocked_time) && r.Get(&s.rest_since) && r.Get(&s.max_overlap_ratio) &&
       r.Get(&s.neighbor_rebuilds) && r.Get(&s.particle_steps) && r.Get(&s.next_snapshot_time) &&
       r.Get(&s.snapshot_index) && r.Get(&s.energy) && r.Get(&s.wall_time) &&
       r.Get(&s.contacts.pending_booking_dt) && r.AtEnd();
  if (!ok) {
    *error = path.string() + ": checkpoint is truncated or corrupt";
    return false;
  }
  *state = std::move(s);
  why = CheckpointRefusal::kNone;
  return true;
}

}  // namespace segfill
