#include "analysis/json_report.h"

#include <cctype>
#include <charconv>
#include <cmath>

#include "analysis/segregation.h"

namespace segfill::analysis {
namespace {

// "[a,b,...]" from n items produced by item(k)
template <typename F>
std::string Array(int n, F item) {
  std::string out = "[";
  for (int k = 0; k < n; ++k) {
    if (k > 0) out += ",";
    out += item(k);
  }
  return out + "]";
}

std::string Bool(bool b) { return b ? "true" : "false"; }

// "NORMALIZATION_ROW" -> "row"
std::string NormalizationWord(const std::string& name) {
  std::string word = name.starts_with("NORMALIZATION_") ? name.substr(14) : name;
  for (char& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return word;
}

}  // namespace

std::string SegregationKey(int k) { return "I_seg_" + std::to_string(k); }

std::string PercolationKey(int i, int j, int first, int last) {
  return "a_" + std::to_string(i) + "_" + std::to_string(j) + "[" + std::to_string(first) + "-" +
         std::to_string(last) + "]";
}

std::string PercolationKey(const v1::PercolationIndex& p) {
  return PercolationKey(p.i(), p.j(), p.first(), p.last());
}

std::string JsonNumber(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  return ec == std::errc() ? std::string(buf, ptr) : "null";
}

std::string JsonString(const std::string& s) {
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

std::string SegregationJson(const v1::Segregation& seg) {
  const int nx = seg.x_sections();
  const int nz = seg.z_sections();
  const auto size_class = [&](int c) {
    const v1::SizeClass& k = seg.classes(c);
    const auto& mean = k.mean_concentration();
    return "{\"class\":" + std::to_string(c + 1) + ",\"key\":" + JsonString(SegregationKey(c + 1)) +
           ",\"d_low\":" + JsonNumber(k.d_low()) + ",\"d_high\":" + JsonNumber(k.d_high()) +
           ",\"count\":" + std::to_string(k.count()) + ",\"low_count\":" + Bool(k.low_count()) +
           ",\"rows_used\":" + std::to_string(k.rows_used()) + ",\"segregation_index\":" +
           (k.has_segregation_index() ? JsonNumber(k.segregation_index()) : "null") +
           ",\"mean_concentration\":" +
           Array(nx, [&](int x) { return x < mean.size() ? JsonNumber(mean[x]) : "null"; }) +
           ",\"counts\":" +
           Array(nx,
                 [&](int x) {
                   return Array(nz, [&](int z) {
                     const int at = CountIndex(x, z, nz);
                     return std::to_string(at < k.counts_size() ? k.counts(at) : 0);
                   });
                 }) +
           "}";
  };
  const auto percolation = [&](int n) {
    const v1::PercolationIndex& p = seg.percolation(n);
    return "{\"key\":" + JsonString(PercolationKey(p)) + ",\"i\":" + std::to_string(p.i()) +
           ",\"j\":" + std::to_string(p.j()) + ",\"first\":" + std::to_string(p.first()) +
           ",\"last\":" + std::to_string(p.last()) +
           ",\"a\":" + (p.has_a() ? JsonNumber(p.a()) : "null") +
           ",\"points\":" + std::to_string(p.points()) +
           ",\"reason\":" + (p.has_a() ? "null" : JsonString(p.reason())) +
           ",\"low_count\":" + Bool(p.low_count()) + "}";
  };
  return "{\"x_sections\":" + std::to_string(nx) + ",\"z_sections\":" + std::to_string(nz) +
         ",\"x_min\":" + JsonNumber(seg.x_min()) + ",\"x_max\":" + JsonNumber(seg.x_max()) +
         ",\"z_bottom\":" + JsonNumber(seg.z_bottom()) + ",\"z_top\":" + JsonNumber(seg.z_top()) +
         ",\"normalization\":" + JsonString(NormalizationWord(seg.normalization())) +
         ",\"min_class_count\":" + std::to_string(seg.min_class_count()) +
         ",\"classes\":" + Array(seg.classes_size(), size_class) +
         ",\"percolation\":" + Array(seg.percolation_size(), percolation) + "}";
}

}  // namespace segfill::analysis
