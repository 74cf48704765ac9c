#include "output.h"

#include <algorithm>
#include <bit>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace segfill {

static_assert(std::endian::native == std::endian::little, "the .vtp files say LittleEndian");
static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 arrays are written as they lie");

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

void AppendBase64(std::string* out, const unsigned char* data, size_t n) {
  static constexpr char kDigits[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const size_t start = out->size();
  out->resize(start + 4 * ((n + 2) / 3));
  char* o = out->data() + start;
  size_t i = 0;
  for (; i + 3 <= n; i += 3, o += 4) {
    const uint32_t v = uint32_t{data[i]} << 16 | uint32_t{data[i + 1]} << 8 | data[i + 2];
    o[0] = kDigits[v >> 18], o[1] = kDigits[(v >> 12) & 63];
    o[2] = kDigits[(v >> 6) & 63], o[3] = kDigits[v & 63];
  }
  if (i < n) {
    const uint32_t v = uint32_t{data[i]} << 16 | (i + 1 < n ? uint32_t{data[i + 1]} << 8 : 0u);
    o[0] = kDigits[v >> 18], o[1] = kDigits[(v >> 12) & 63];
    o[2] = i + 1 < n ? kDigits[(v >> 6) & 63] : '=';
    o[3] = '=';
  }
}

template <typename T>
constexpr const char* VtkType() {
  if constexpr (std::is_same_v<T, double>) return "Float64";
  if constexpr (std::is_same_v<T, int64_t>) return "Int64";
  if constexpr (std::is_same_v<T, int32_t>) return "Int32";
}

// One binary DataArray as VTK writes it: base64 of the UInt64 byte count,
// then base64 of the values (two base64 runs, each padded).
template <typename T>
void AppendArray(std::string* out, const char* name, int components, const T* values,
                 size_t count) {
  *out += "        <DataArray type=\"";
  *out += VtkType<T>();
  *out += "\" Name=\"";
  *out += name;
  *out += "\" NumberOfComponents=\"" + std::to_string(components) + "\" format=\"binary\">\n";
  const uint64_t bytes = count * components * sizeof(T);
  AppendBase64(out, reinterpret_cast<const unsigned char*>(&bytes), sizeof bytes);
  AppendBase64(out, reinterpret_cast<const unsigned char*>(values), bytes);
  *out += "\n        </DataArray>\n";
}

template <typename T>
void AppendArray(std::string* out, const char* name, const std::vector<T>& values) {
  AppendArray(out, name, 1, values.data(), values.size());
}

void AppendArray(std::string* out, const char* name, const std::vector<Vec3>& values) {
  AppendArray(out, name, 3, values.empty() ? nullptr : values[0].data(), values.size());
}

void AppendHeader(std::string* out, size_t points, size_t verts, size_t polys) {
  *out += "<?xml version=\"1.0\"?>\n";
  *out +=
      "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n  <PolyData>\n";
  *out += "    <Piece NumberOfPoints=\"" + std::to_string(points) + "\" NumberOfVerts=\"" +
          std::to_string(verts) + "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" +
          std::to_string(polys) + "\">\n";
}

const char* const kFooter = "    </Piece>\n  </PolyData>\n</VTKFile>\n";

// Cells of `corners` points each, numbered in order: connectivity and offsets.
void AppendCells(std::string* out, const char* element, size_t cells, size_t corners) {
  std::vector<int64_t> connectivity(cells * corners), offsets(cells);
  std::iota(connectivity.begin(), connectivity.end(), int64_t{0});
  for (size_t c = 0; c < cells; ++c) offsets[c] = static_cast<int64_t>((c + 1) * corners);
  *out += "      <";
  *out += element;
  *out += ">\n";
  AppendArray(out, "connectivity", connectivity);
  AppendArray(out, "offsets", offsets);
  *out += "      </";
  *out += element;
  *out += ">\n";
}

int SizeClass(double d, const std::vector<double>& edges) {
  int cls = 0;
  for (size_t c = 0; c + 1 < edges.size(); ++c) {
    const bool last = c + 2 == edges.size();
    if (d >= edges[c] && (d < edges[c + 1] || (last && d <= edges[c + 1]))) {
      cls = static_cast<int>(c) + 1;
    }
  }
  return cls;
}

}  // namespace

std::string StateVtp(const Model& model, const State& s, const std::vector<double>& class_edges) {
  (void)model;
  const size_t n = s.size();
  std::vector<double> diameter(n);
  std::vector<int32_t> size_class(n);
  for (size_t i = 0; i < n; ++i) {
    diameter[i] = 2.0 * s.radius[i];
    size_class[i] = SizeClass(diameter[i], class_edges);
  }
  std::string out;
  out.reserve(512 + n * 4 * (3 * 3 * 8 + 8 + 8 + 8 + 4 + 4 + 16) / 3);
  AppendHeader(&out, n, n, 0);
  out += "      <PointData Scalars=\"diameter\" Vectors=\"velocity\">\n";
  AppendArray(&out, "diameter", diameter);
  AppendArray(&out, "radius", s.radius);
  AppendArray(&out, "size_class", size_class);
  AppendArray(&out, "id", s.id);
  AppendArray(&out, "material", s.material);
  AppendArray(&out, "velocity", s.v);
  AppendArray(&out, "angular_velocity", s.w);
  out += "      </PointData>\n      <Points>\n";
  AppendArray(&out, "points", s.x);
  out += "      </Points>\n";
  AppendCells(&out, "Verts", n, 1);
  out += kFooter;
  return out;
}

namespace {

// Quadrilaterals with an object and a material each.
struct Faces {
  std::vector<Vec3> corners;  // four per face
  std::vector<int32_t> object, material;

  void Add(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, int obj, int mat) {
    corners.insert(corners.end(), {a, b, c, d});
    object.push_back(obj);
    material.push_back(mat);
  }
  // The sides of the box lo..hi (x_min, x_max, y_min, y_max), its floor and,
  // unless open, its top.
  void AddBox(const Vec3& lo, const Vec3& hi, bool floor, bool top, int obj, int mat) {
    const auto p = [&](int i, int j, int k) {
      return Vec3(i ? hi.x() : lo.x(), j ? hi.y() : lo.y(), k ? hi.z() : lo.z());
    };
    Add(p(0, 0, 0), p(0, 1, 0), p(0, 1, 1), p(0, 0, 1), obj, mat);
    Add(p(1, 0, 0), p(1, 0, 1), p(1, 1, 1), p(1, 1, 0), obj, mat);
    Add(p(0, 0, 0), p(0, 0, 1), p(1, 0, 1), p(1, 0, 0), obj, mat);
    Add(p(0, 1, 0), p(1, 1, 0), p(1, 1, 1), p(0, 1, 1), obj, mat);
    if (floor) Add(p(0, 0, 0), p(1, 0, 0), p(1, 1, 0), p(0, 1, 0), obj, mat);
    if (top) Add(p(0, 0, 1), p(0, 1, 1), p(1, 1, 1), p(1, 0, 1), obj, mat);
  }
};

Vec3 ToVec(const v1::Vec3& v) { return Vec3(v.x(), v.y(), v.z()); }

int MaterialIndex(const Model& model, const std::string& name) {
  for (size_t m = 0; m < model.materials.size(); ++m)
    if (model.materials[m].name == name) return static_cast<int>(m);
  return -1;
}

}  // namespace

std::string GeometryVtp(const Model& model) {
  const v1::Scene& scene = model.scene;
  // the scene's extent (m): boxes, the chute, explicit particles, plane points
  Eigen::AlignedBox3d extent;
  if (scene.has_container()) {
    const auto& c = scene.container();
    extent.extend(Vec3::Zero()).extend(Vec3(c.width(), c.depth(), c.height()));
  }
  Vec3 chute_lo = Vec3::Zero(), chute_hi = Vec3::Zero();
  if (scene.has_chute()) {
    const auto& ch = scene.chute();
    chute_lo = Vec3(ch.x_offset(), 0.0, ch.exit_height());
    chute_hi = Vec3(ch.x_offset() + ch.width(), ch.depth(), ch.exit_height() + ch.height());
    extent.extend(chute_lo).extend(chute_hi);
  }
  for (const auto& w : scene.walls()) {
    if (w.has_box()) extent.extend(ToVec(w.box().min())).extend(ToVec(w.box().max()));
    if (w.has_plane()) extent.extend(ToVec(w.plane().point()));
  }
  for (const InitialParticle& p : model.particles) extent.extend(p.position);
  if (extent.isEmpty()) extent.extend(Vec3::Zero());
  const double half = std::max(extent.diagonal().norm(), 0.1);  // m, a plane's half side

  Faces faces;
  if (scene.has_container()) {
    const auto& c = scene.container();
    faces.AddBox(Vec3::Zero(), Vec3(c.width(), c.depth(), c.height()), true, false, 0,
                 MaterialIndex(model, c.wall_material()));
  }
  if (scene.has_chute()) faces.AddBox(chute_lo, chute_hi, false, false, 1, -1);
  for (int i = 0; i < scene.walls_size(); ++i) {
    const auto& w = scene.walls(i);
    const int mat = MaterialIndex(model, w.material());
    if (w.has_box()) {
      faces.AddBox(ToVec(w.box().min()), ToVec(w.box().max()), true, !w.box().open_top(), 2 + i,
                   mat);
    } else if (w.has_plane()) {
      const Vec3 n = ToVec(w.plane().normal()).normalized();
      const Vec3 point = ToVec(w.plane().point());
      const Vec3 mid = extent.center() - n * n.dot(extent.center() - point);
      // spanned by two directions in the plane, along the axis least like the normal
      Eigen::Index least = 0;
      n.cwiseAbs().minCoeff(&least);
      const Vec3 u = n.cross(Vec3::Unit(least)).normalized() * half;
      const Vec3 v = n.cross(u);
      faces.Add(mid - u - v, mid + u - v, mid + u + v, mid - u + v, 2 + i, mat);
    }
  }
  const size_t polys = faces.object.size();
  std::string out;
  AppendHeader(&out, faces.corners.size(), 0, polys);
  out += "      <CellData Scalars=\"object\">\n";
  AppendArray(&out, "object", faces.object);
  AppendArray(&out, "material", faces.material);
  out += "      </CellData>\n      <Points>\n";
  AppendArray(&out, "points", faces.corners);
  out += "      </Points>\n";
  AppendCells(&out, "Polys", polys, 4);
  out += kFooter;
  return out;
}

namespace {

const char* const kPvdHead =
    "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n";
const char* const kPvdTail = "  </Collection>\n</VTKFile>\n";

std::string PvdLines(const PvdEntry& entry) {
  char time[64];
  std::snprintf(time, sizeof time, "%.9g", entry.time);
  std::string out;
  for (size_t part = 0; part < entry.files.size(); ++part) {
    out += "    <DataSet timestep=\"" + std::string(time) + "\" part=\"" + std::to_string(part) +
           "\" file=\"" + entry.files[part] + "\"/>\n";
  }
  return out;
}

}  // namespace

std::string PvdCollection(const std::vector<PvdEntry>& entries) {
  std::string out = kPvdHead;
  for (const PvdEntry& e : entries) out += PvdLines(e);
  out += kPvdTail;
  return out;
}

int PvdSeries::Open(int keep) {
  std::string head = kPvdHead;
  int kept = 0;
  if (keep > 0) {
    std::ifstream in(path_, std::ios::binary);
    std::string line, lines;
    bool in_collection = false;
    while (in && std::getline(in, line)) {
      if (!in_collection) {
        lines += line + "\n";
        in_collection = line.find("<Collection>") != std::string::npos;
        continue;
      }
      if (line.find("<DataSet ") == std::string::npos) break;
      // a time begins with its part 0 (or a line without a part)
      const bool first_part =
          line.find(" part=") == std::string::npos || line.find(" part=\"0\"") != std::string::npos;
      if (first_part && ++kept > keep) {
        --kept;
        break;
      }
      lines += line + "\n";
    }
    if (in_collection) {
      head = std::move(lines);
    } else {
      kept = 0;  // no collection there: a new one
    }
  }
  WriteFileAtomically(path_, head + kPvdTail);
  tail_ = static_cast<int64_t>(head.size());
  return kept;
}

void PvdSeries::Append(const PvdEntry& entry) {
  if (tail_ < 0) Open(0);
  const std::string lines = PvdLines(entry);
  std::fstream file(path_, std::ios::in | std::ios::out | std::ios::binary);
  file.seekp(tail_);
  file << lines << kPvdTail;
  file.flush();
  if (!file) throw std::runtime_error(path_.string() + ": write failed");
  tail_ += static_cast<int64_t>(lines.size());
}

}  // namespace segfill
