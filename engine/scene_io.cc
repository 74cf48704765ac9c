#include "scene_io.h"

#include <google/protobuf/util/json_util.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "scene_schema.h"

namespace segfill {

bool ParseSceneJson(const std::string& json, v1::Scene* scene, std::string* error) {
  if (const auto issues = CheckSceneJson(json); !issues.empty()) {
    *error = FormatIssues(issues);
    if (!error->empty()) error->pop_back();  // the last newline
    return false;
  }
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(json, scene, options);
  if (!status.ok()) {
    *error = "scene JSON: " + std::string(status.message());
    return false;
  }
  return true;
}

bool LoadSceneFile(const std::filesystem::path& path, v1::Scene* scene, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path.string() + ": cannot open scene file: " + std::strerror(errno);
    return false;
  }
  std::stringstream text;
  text << in.rdbuf();
  if (!ParseSceneJson(text.str(), scene, error)) {
    *error = path.string() + ": " + *error;
    return false;
  }
  return true;
}

std::string SceneToJson(const v1::Scene& scene) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  std::string json;
  (void)google::protobuf::util::MessageToJsonString(scene, &json, options);
  return json;
}

std::string CanonicalSceneJson(const v1::Scene& scene) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string json;
  (void)google::protobuf::util::MessageToJsonString(scene, &json, options);
  return json;
}

namespace {
std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::stringstream stream(line);
  while (std::getline(stream, cell, ',')) {
    while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
    while (!cell.empty() && cell.front() == ' ') cell.erase(cell.begin());
    cells.push_back(cell);
  }
  return cells;
}
}  // namespace

bool ReadParticlesCsv(const std::filesystem::path& path, const std::string& default_material,
                      std::vector<v1::Particle>* out, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = path.string() + ": cannot open particle file: " + std::strerror(errno);
    return false;
  }
  std::string line;
  if (!std::getline(in, line)) {
    *error = path.string() + ": empty file, expected a header line";
    return false;
  }
  std::map<std::string, size_t> column;
  const auto header = SplitCsvLine(line);
  for (size_t c = 0; c < header.size(); ++c) column[header[c]] = c;
  for (const char* required : {"x", "y", "z", "d"}) {
    if (!column.count(required)) {
      *error = path.string() + ": header has no column '" + required + "' (need x,y,z,d in m)";
      return false;
    }
  }
  int64_t line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line == "\r") continue;
    const auto cells = SplitCsvLine(line);
    auto number = [&](const char* name, double fallback, double* value) {
      const auto it = column.find(name);
      if (it == column.end()) {
        *value = fallback;
        return true;
      }
      if (it->second >= cells.size()) return false;
      try {
        size_t used = 0;
        *value = std::stod(cells[it->second], &used);
        return used == cells[it->second].size();
      } catch (const std::exception&) {
        return false;
      }
    };
    v1::Particle p;
    double values[10];
    const char* names[10] = {"x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "d"};
    for (int c = 0; c < 10; ++c) {
      if (!number(names[c], 0.0, &values[c])) {
        *error = path.string() + ":" + std::to_string(line_number) + ": column '" + names[c] +
                 "' is not a number";
        return false;
      }
    }
    p.mutable_position()->set_x(values[0]);
    p.mutable_position()->set_y(values[1]);
    p.mutable_position()->set_z(values[2]);
    p.mutable_velocity()->set_x(values[3]);
    p.mutable_velocity()->set_y(values[4]);
    p.mutable_velocity()->set_z(values[5]);
    p.mutable_angular_velocity()->set_x(values[6]);
    p.mutable_angular_velocity()->set_y(values[7]);
    p.mutable_angular_velocity()->set_z(values[8]);
    p.set_diameter(values[9]);
    const auto material = column.find("material");
    p.set_material(material != column.end() && material->second < cells.size()
                       ? cells[material->second]
                       : default_material);
    out->push_back(std::move(p));
  }
  return true;
}

}  // namespace segfill
