#include "analysis/bed_readers.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <optional>
#include <sstream>

namespace segfill::analysis {
namespace {

std::string_view Trim(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '"'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> Split(std::string_view line, bool on_comma) {
  std::vector<std::string_view> fields;
  if (on_comma) {
    size_t start = 0;
    while (true) {
      const size_t end = line.find(',', start);
      fields.push_back(Trim(line.substr(start, end - start)));
      if (end == std::string_view::npos) break;
      start = end + 1;
    }
  } else {
    size_t k = 0;
    while (k < line.size()) {
      while (k < line.size() && (line[k] == ' ' || line[k] == '\t' || line[k] == '\r')) ++k;
      const size_t start = k;
      while (k < line.size() && line[k] != ' ' && line[k] != '\t' && line[k] != '\r') ++k;
      if (k > start) fields.push_back(line.substr(start, k - start));
    }
  }
  return fields;
}

std::optional<double> ToDouble(std::string_view s) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

int FindColumn(const std::vector<std::string_view>& names,
               std::initializer_list<const char*> want) {
  for (const char* w : want) {
    const auto it = std::find(names.begin(), names.end(), std::string_view(w));
    if (it != names.end()) return static_cast<int>(it - names.begin());
  }
  return -1;
}

// how a particle's diameter is read: column index and factor (2 for a radius)
struct SizeColumn {
  int index = -1;
  double factor = 1.0;
};

bool ParseRows(std::string_view text, size_t pos, int line_no, bool on_comma, int ix, int iz,
               SizeColumn size, double x_lo, double x_scale, double z_lo, double z_scale,
               std::optional<int64_t> expected, std::vector<BedParticle>* out, std::string* error) {
  const int needed = std::max({ix, iz, size.index}) + 1;
  std::string_view line;
  int64_t rows = 0;
  while ((!expected || rows < *expected) && NextLine(text, &pos, &line)) {
    ++line_no;
    const std::string_view t = Trim(line);
    if (t.empty() || t.front() == '#') continue;
    if (!on_comma && t.starts_with("ITEM:")) break;
    const auto fields = Split(t, on_comma);
    if (static_cast<int>(fields.size()) < needed) {
      *error = "line " + std::to_string(line_no) + ": " + std::to_string(fields.size()) +
               " fields, need at least " + std::to_string(needed);
      return false;
    }
    const auto x = ToDouble(fields[ix]);
    const auto z = ToDouble(fields[iz]);
    const auto d = ToDouble(fields[size.index]);
    if (!x || !z || !d) {
      *error = "line " + std::to_string(line_no) + ": not a number in the x, z or size column";
      return false;
    }
    out->push_back({x_lo + *x * x_scale, z_lo + *z * z_scale, *d * size.factor});
    ++rows;
  }
  if (expected && rows < *expected) {
    *error =
        "dump ends after " + std::to_string(rows) + " of " + std::to_string(*expected) + " atoms";
    return false;
  }
  return true;
}

}  // namespace

bool NextLine(std::string_view text, size_t* pos, std::string_view* line) {
  if (*pos >= text.size()) return false;
  const size_t end = text.find('\n', *pos);
  *line = text.substr(*pos, end == std::string_view::npos ? std::string_view::npos : end - *pos);
  *pos = end == std::string_view::npos ? text.size() : end + 1;
  return true;
}

std::vector<std::string_view> CsvFields(std::string_view line) { return Split(Trim(line), true); }

std::optional<double> FieldNumber(std::string_view field) { return ToDouble(field); }

bool ParseBedCsv(std::string_view text, std::vector<BedParticle>* out, std::string* error) {
  size_t pos = 0;
  int line_no = 0;
  std::string_view line;
  while (NextLine(text, &pos, &line)) {
    ++line_no;
    const std::string_view t = Trim(line);
    if (t.empty() || t.front() == '#') continue;
    const auto names = Split(t, true);
    const int ix = FindColumn(names, {"x"});
    const int iz = FindColumn(names, {"z"});
    SizeColumn size{FindColumn(names, {"d", "diameter"}), 1.0};
    if (size.index < 0) size = {FindColumn(names, {"radius", "r"}), 2.0};
    if (ix < 0 || iz < 0 || size.index < 0) {
      *error = "line " + std::to_string(line_no) +
               ": header needs columns x, z and d (or diameter, radius)";
      return false;
    }
    return ParseRows(text, pos, line_no, true, ix, iz, size, 0.0, 1.0, 0.0, 1.0, std::nullopt, out,
                     error);
  }
  *error = "no header row";
  return false;
}

bool ParseLammpsDump(std::string_view text, std::vector<BedParticle>* out, std::string* error) {
  // find the last ATOMS block; keep the atom count and box bounds read before it
  size_t pos = 0;
  int line_no = 0;
  std::string_view line;
  size_t atoms_pos = std::string_view::npos;
  int atoms_line = 0;
  std::string_view atoms_header;
  std::optional<int64_t> count;
  std::optional<int64_t> atoms_count;
  double bounds[3][2] = {{0, 1}, {0, 1}, {0, 1}};
  double atoms_bounds[3][2] = {{0, 1}, {0, 1}, {0, 1}};
  while (NextLine(text, &pos, &line)) {
    ++line_no;
    const std::string_view t = Trim(line);
    if (t.starts_with("ITEM: NUMBER OF ATOMS") && NextLine(text, &pos, &line)) {
      ++line_no;
      const auto n = ToDouble(Trim(line));
      if (n) count = static_cast<int64_t>(*n);
    } else if (t.starts_with("ITEM: BOX BOUNDS")) {
      for (auto& b : bounds) {
        if (!NextLine(text, &pos, &line)) break;
        ++line_no;
        const auto f = Split(line, false);
        if (f.size() >= 2) {
          b[0] = ToDouble(f[0]).value_or(0.0);
          b[1] = ToDouble(f[1]).value_or(1.0);
        }
      }
    } else if (t.starts_with("ITEM: ATOMS")) {
      atoms_pos = pos;
      atoms_line = line_no;
      atoms_header = t.substr(std::string_view("ITEM: ATOMS").size());
      atoms_count = count;
      std::copy(&bounds[0][0], &bounds[0][0] + 6, &atoms_bounds[0][0]);
    }
  }
  if (atoms_pos == std::string_view::npos) {
    *error = "no ITEM: ATOMS block";
    return false;
  }
  const auto names = Split(atoms_header, false);
  int ix = FindColumn(names, {"x", "xu"});
  int iz = FindColumn(names, {"z", "zu"});
  double x_lo = 0.0, x_scale = 1.0, z_lo = 0.0, z_scale = 1.0;
  if (ix < 0 && (ix = FindColumn(names, {"xs"})) >= 0) {
    x_lo = atoms_bounds[0][0];
    x_scale = atoms_bounds[0][1] - atoms_bounds[0][0];
  }
  if (iz < 0 && (iz = FindColumn(names, {"zs"})) >= 0) {
    z_lo = atoms_bounds[2][0];
    z_scale = atoms_bounds[2][1] - atoms_bounds[2][0];
  }
  SizeColumn size{FindColumn(names, {"diameter", "d"}), 1.0};
  if (size.index < 0) size = {FindColumn(names, {"radius"}), 2.0};
  if (ix < 0 || iz < 0 || size.index < 0) {
    *error = "line " + std::to_string(atoms_line) +
             ": ITEM: ATOMS needs columns x (or xu, xs), z (or zu, zs) and radius or diameter";
    return false;
  }
  return ParseRows(text, atoms_pos, atoms_line, false, ix, iz, size, x_lo, x_scale, z_lo, z_scale,
                   atoms_count, out, error);
}

bool ReadTextFile(const std::filesystem::path& path, std::string* text, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path.string() + ": cannot open";
    return false;
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  *text = buffer.str();
  return true;
}

bool ReadBedFile(const std::filesystem::path& path, std::vector<BedParticle>* out,
                 std::string* error) {
  std::string text;
  if (!ReadTextFile(path, &text, error)) return false;
  const size_t first = text.find_first_not_of(" \t\r\n");
  const bool dump =
      first != std::string::npos && std::string_view(text).substr(first).starts_with("ITEM:");
  std::string why;
  const bool ok = dump ? ParseLammpsDump(text, out, &why) : ParseBedCsv(text, out, &why);
  if (!ok) *error = path.string() + ": " + why;
  return ok;
}

}  // namespace segfill::analysis
