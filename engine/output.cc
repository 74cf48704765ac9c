#include "output.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <stdexcept>

namespace segfill {

void WriteFileAtomically(const std::filesystem::path& path, const std::string& content) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << content;
    out.flush();
    if (!out) throw std::runtime_error(tmp.string() + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error(path.string() + ": " + ec.message());
}

std::string BedCsv(const std::vector<BedRecord>& bed) {
  std::string out = "id,x,y,z,vx,vy,vz,wx,wy,wz,d,material\n";
  char line[512];
  for (const BedRecord& p : bed) {
    std::snprintf(
        line, sizeof line, "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,",
        static_cast<long long>(p.id), p.x, p.y, p.z, p.vx, p.vy, p.vz, p.wx, p.wy, p.wz, p.d);
    out += line;
    out += p.material;
    out += '\n';
  }
  return out;
}

std::vector<BedRecord> BedRecords(const Model& model, const State& s) {
  std::vector<size_t> order(s.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return s.id[a] < s.id[b]; });
  std::vector<BedRecord> bed;
  bed.reserve(s.size());
  for (size_t i : order) {
    bed.push_back(BedRecord{s.id[i], s.x[i].x(), s.x[i].y(), s.x[i].z(), s.v[i].x(), s.v[i].y(),
                            s.v[i].z(), s.w[i].x(), s.w[i].y(), s.w[i].z(), 2.0 * s.radius[i],
                            model.materials[static_cast<size_t>(s.material[i])].name});
  }
  return bed;
}

namespace {
void AppendVectorArray(std::string* out, const char* name, const std::vector<Vec3>& values) {
  *out += "        <DataArray type=\"Float64\" Name=\"";
  *out += name;
  *out += "\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  char buf[96];
  for (const Vec3& v : values) {
    std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", v.x(), v.y(), v.z());
    *out += buf;
  }
  *out += "        </DataArray>\n";
}
}  // namespace

std::string StateVtp(const Model& model, const State& s, const std::vector<double>& class_edges) {
  const size_t n = s.size();
  std::string out;
  out += "<?xml version=\"1.0\"?>\n";
  out += "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <PolyData>\n";
  out += "    <Piece NumberOfPoints=\"" + std::to_string(n) +
         "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
  out += "      <PointData Scalars=\"diameter\" Vectors=\"velocity\">\n";
  char buf[96];
  out += "        <DataArray type=\"Float64\" Name=\"diameter\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%.9g\n", 2.0 * s.radius[i]);
    out += buf;
  }
  out += "        </DataArray>\n";
  out += "        <DataArray type=\"Int32\" Name=\"size_class\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) {
    const double d = 2.0 * s.radius[i];
    int cls = 0;
    for (size_t c = 0; c + 1 < class_edges.size(); ++c) {
      const bool last = c + 2 == class_edges.size();
      if (d >= class_edges[c] && (d < class_edges[c + 1] || (last && d <= class_edges[c + 1]))) {
        cls = static_cast<int>(c) + 1;
      }
    }
    out += std::to_string(cls) + "\n";
  }
  out += "        </DataArray>\n";
  out += "        <DataArray type=\"Int64\" Name=\"id\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) out += std::to_string(s.id[i]) + "\n";
  out += "        </DataArray>\n";
  out += "        <DataArray type=\"Int32\" Name=\"material\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) out += std::to_string(s.material[i]) + "\n";
  out += "        </DataArray>\n";
  AppendVectorArray(&out, "velocity", s.v);
  AppendVectorArray(&out, "angular_velocity", s.w);
  out += "      </PointData>\n      <Points>\n";
  AppendVectorArray(&out, "points", s.x);
  out += "      </Points>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
  (void)model;
  return out;
}

std::string PvdCollection(const std::vector<std::pair<double, std::string>>& entries) {
  std::string out =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n";
  char buf[64];
  for (const auto& [time, file] : entries) {
    std::snprintf(buf, sizeof buf, "%.9g", time);
    out +=
        "    <DataSet timestep=\"" + std::string(buf) + "\" part=\"0\" file=\"" + file + "\"/>\n";
  }
  out += "  </Collection>\n</VTKFile>\n";
  return out;
}

}  // namespace segfill
