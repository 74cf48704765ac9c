// Reading a bed for the analysis from files written by segfill or by other
// codes: a CSV with a header, or a LAMMPS/LIGGGHTS text dump. Lengths in m.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/segregation.h"

namespace segfill::analysis {

// CSV with a header row holding at least x, z and d (m; "diameter", or
// "radius" doubled, when there is no d). Other columns are ignored, blank
// lines and lines starting with '#' skipped. Appends to *out; on failure
// returns false and sets *error to "line N: reason".
bool ParseBedCsv(std::string_view text, std::vector<BedParticle>* out, std::string* error);

// LAMMPS/LIGGGHTS text dump (`dump custom`): the last `ITEM: ATOMS` block,
// columns x|xu|xs and z|zu|zs (scaled ones mapped through ITEM: BOX BOUNDS)
// and radius or diameter, taken as SI (units si). Appends to *out.
bool ParseLammpsDump(std::string_view text, std::vector<BedParticle>* out, std::string* error);

// The whole file as text; false with *error "PATH: cannot open".
bool ReadTextFile(const std::filesystem::path& path, std::string* text, std::string* error);

// Reads a bed file, telling the formats apart by content: a first non-blank
// line starting with "ITEM:" is a dump, anything else a CSV. *error names
// the file on failure.
bool ReadBedFile(const std::filesystem::path& path, std::vector<BedParticle>* out,
                 std::string* error);

// The readers' pieces, for the analysis's other CSV readers
// (trace_summary.cc): a line's comma-separated fields, trimmed of blanks and
// quotes; a whole field as a number (nullopt otherwise); the next line of
// text (without '\n') from *pos on, advancing it, false at the end.
std::vector<std::string_view> CsvFields(std::string_view line);
std::optional<double> FieldNumber(std::string_view field);
bool NextLine(std::string_view text, size_t* pos, std::string_view* line);

}  // namespace segfill::analysis
