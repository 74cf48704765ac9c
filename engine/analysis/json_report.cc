#include "analysis/json_report.h"

#include <charconv>
#include <cmath>
#include <optional>

#include "analysis/segregation.h"

namespace segfill::analysis {
namespace {

// shortest round-trip form; null for NaN and infinities
std::string Number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  return ec == std::errc() ? std::string(buf, ptr) : "null";
}

std::string Optional(std::optional<double> v) { return v ? Number(*v) : "null"; }

std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\u00";
      out += kHex[(c >> 4) & 0xf];
      out += kHex[c & 0xf];
    } else {
      out += c;
    }
  }
  return out + "\"";
}

// "[a, b, ...]" from n items produced by item(k)
template <typename F>
std::string Array(int n, F item, const char* sep = ", ") {
  std::string out = "[";
  for (int k = 0; k < n; ++k) {
    if (k > 0) out += sep;
    out += item(k);
  }
  return out + "]";
}

}  // namespace

std::string AnalyzeJson(const v1::Segregation& seg) {
  const int nx = seg.x_sections();
  const int nz = seg.z_sections();
  const int nc = seg.classes_size();
  const auto cls = [&](int c) -> const v1::SizeClass& { return seg.classes(c); };
  std::string j = "{\n";
  j += "  \"x_range\": [" + Number(seg.x_min()) + ", " + Number(seg.x_max()) + "],\n";
  j += "  \"z_bottom\": " + Number(seg.z_bottom()) + ",\n";
  j += "  \"z_top\": " + Number(seg.z_top()) + ",\n";
  j += "  \"x_sections\": " + std::to_string(nx) + ",\n";
  j += "  \"z_sections\": " + std::to_string(nz) + ",\n";
  j += "  \"normalization\": " + Quoted(seg.normalization()) + ",\n";
  j += "  \"classes\": " +
       Array(
           nc,
           [&](int c) {
             return "{\"i\": " + std::to_string(c + 1) + ", \"d_low\": " + Number(cls(c).d_low()) +
                    ", \"d_high\": " + Number(cls(c).d_high()) +
                    ", \"count\": " + std::to_string(cls(c).count()) +
                    ", \"rows_used\": " + std::to_string(cls(c).rows_used()) + "}";
           },
           ",\n    ") +
       ",\n";
  j += "  \"segregation_index\": " +
       Array(nc,
             [&](int c) {
               return cls(c).has_segregation_index() ? Number(cls(c).segregation_index()) : "null";
             }) +
       ",\n";
  j += "  \"mean_concentration\": " +
       Array(
           nc,
           [&](int c) {
             const auto& m = cls(c).mean_concentration();
             return Array(nx,
                          [&](int x) { return x < m.size() ? Number(m[x]) : std::string("null"); });
           },
           ",\n    ") +
       ",\n";
  j += "  \"counts\": " +
       Array(
           nc,
           [&](int c) {
             return Array(nx, [&](int x) {
               return Array(nz, [&](int z) {
                 const int k = CountIndex(x, z, nz);
                 return std::to_string(k < cls(c).counts_size() ? cls(c).counts(k) : 0);
               });
             });
           },
           ",\n    ") +
       ",\n";
  j += "  \"percolation\": " +
       Array(
           seg.percolation_size(),
           [&](int k) {
             const v1::PercolationIndex& p = seg.percolation(k);
             return "{\"i\": " + std::to_string(p.i()) + ", \"j\": " + std::to_string(p.j()) +
                    ", \"range\": [" + std::to_string(p.first()) + ", " + std::to_string(p.last()) +
                    "], \"a\": " +
                    Optional(p.has_a() ? std::optional<double>(p.a()) : std::nullopt) +
                    ", \"points\": " + std::to_string(p.points()) +
                    ", \"reason\": " + (p.has_a() ? std::string("null") : Quoted(p.reason())) + "}";
           },
           ",\n    ") +
       "\n}\n";
  return j;
}

}  // namespace segfill::analysis
