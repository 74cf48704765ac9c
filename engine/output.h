// Files a run writes: the bed as CSV (full double precision), snapshots as
// VTK XML PolyData (.vtp, with diameter, velocity and size class) and a .pvd
// time series that ParaView opens.
#pragma once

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

// The particles of a state as one VTK PolyData document; class_edges (m)
// give the size_class point array (1-based, 0 outside every class).
std::string StateVtp(const Model& model, const State& state,
                     const std::vector<double>& class_edges);

// A ParaView collection of (time s, file name) entries.
std::string PvdCollection(const std::vector<std::pair<double, std::string>>& entries);

// The final bed records of a state, ordered by particle id.
std::vector<BedRecord> BedRecords(const Model& model, const State& state);

}  // namespace segfill
