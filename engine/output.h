// Files a run writes: the bed as CSV (full double precision); for ParaView,
// the particles as VTK XML PolyData (.vtp: binary arrays, one vertex cell per
// particle), the container walls and the chute as a second PolyData
// (geometry.vtp) and .pvd collections that pair the two at each time.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "runner.h"
#include "state.h"

namespace segfill {

// Writes content to path through a temporary file and a rename, so a reader
// never sees a half-written file. Throws std::runtime_error on failure.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& content);

// id,x,y,z,vx,vy,vz,wx,wy,wz,d,material with %.17g numbers.
std::string BedCsv(const std::vector<BedRecord>& bed);

// The particles of a state as one VTK PolyData document: Float64 points (m),
// one vertex cell per particle, and the point arrays diameter and radius (m),
// velocity (m/s), angular_velocity (rad/s), size_class, id and material.
// Every array is format="binary": base64 of a UInt64 byte count, then base64
// of the little-endian values (header_type="UInt64"). class_edges (m) give
// size_class (1-based, 0 outside every class).
std::string StateVtp(const Model& model, const State& state,
                     const std::vector<double>& class_edges);

// The model's solid surfaces as one VTK PolyData document of polygons: the
// container's five faces, each wall box's faces, each plane wall as a square
// large enough to span the scene, and the chute's four side faces. Cell
// arrays: object (0 container, 1 chute, 2 + i for the scene's walls[i]) and
// material (index into Model::materials; -1 for the chute).
std::string GeometryVtp(const Model& model);

// One time of a collection: its time (s) and the files of its parts, part 0
// first (the particles, then the geometry).
struct PvdEntry {
  double time = 0.0;
  std::vector<std::string> files;
};

// A whole ParaView collection (.pvd).
std::string PvdCollection(const std::vector<PvdEntry>& entries);

// A .pvd collection that grows one time at a time. Each Append writes the new
// <DataSet> lines and the closing tags where the previous closing tags began,
// so the file is complete XML after every call and an append costs the same
// however long the collection is.
class PvdSeries {
 public:
  explicit PvdSeries(std::filesystem::path path) : path_(std::move(path)) {}

  // Makes the file hold the first keep times of the collection at path (a
  // run resumed from a checkpoint continues its collection; times written
  // after that checkpoint are dropped) or, with keep 0 or no file there, an
  // empty collection. Returns the number of times kept.
  int Open(int keep);
  // Adds a time; opens an empty collection first if Open was not called.
  // Throws std::runtime_error on failure.
  void Append(const PvdEntry& entry);

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int64_t tail_ = -1;  // byte offset of the closing tags; -1 before Open
};

// The final bed records of a state, ordered by particle id.
std::vector<BedRecord> BedRecords(const Model& model, const State& state);

}  // namespace segfill
