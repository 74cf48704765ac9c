#include "scene_io.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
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

namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Value;

bool Is64BitInteger(const FieldDescriptor* f) {
  return f->cpp_type() == FieldDescriptor::CPPTYPE_INT64 ||
         f->cpp_type() == FieldDescriptor::CPPTYPE_UINT64;
}

// a decimal string of a 64-bit integer as a number, when a double holds it exactly
void IntegerAsNumber(Value* v) {
  if (v->kind_case() != Value::kStringValue) return;
  const std::string& text = v->string_value();
  char* end = nullptr;
  errno = 0;
  const long double x = std::strtold(text.c_str(), &end);
  if (errno != 0 || end != text.c_str() + text.size() || std::fabs(x) > 9007199254740992.0L) return;
  v->set_number_value(static_cast<double>(x));
}

// walks the JSON value beside the message type it came from
void IntegersAsNumbers(const google::protobuf::Descriptor* type, Value* v) {
  if (!type || v->kind_case() != Value::kStructValue) return;
  for (auto& [name, field_value] : *v->mutable_struct_value()->mutable_fields()) {
    const FieldDescriptor* f = type->FindFieldByName(name);
    if (!f) continue;
    std::vector<Value*> items;
    if (f->is_map()) {
      for (auto& [key, item] : *field_value.mutable_struct_value()->mutable_fields())
        items.push_back(&item);
      f = f->message_type()->FindFieldByName("value");
    } else if (f->is_repeated() && field_value.kind_case() == Value::kListValue) {
      for (Value& item : *field_value.mutable_list_value()->mutable_values())
        items.push_back(&item);
    } else {
      items.push_back(&field_value);
    }
    for (Value* item : items) {
      if (Is64BitInteger(f)) {
        IntegerAsNumber(item);
      } else if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
        IntegersAsNumbers(f->message_type(), item);
      }
    }
  }
}

}  // namespace

std::string ReadableJson(const google::protobuf::Message& message, bool all_fields) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = all_fields;
  std::string json;
  (void)google::protobuf::util::MessageToJsonString(message, &json, options);
  Value tree;
  if (!google::protobuf::util::JsonStringToMessage(json, &tree).ok()) return json;
  IntegersAsNumbers(message.GetDescriptor(), &tree);
  options.add_whitespace = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(tree, &out, options);
  return out;
}

std::string SceneToJson(const v1::Scene& scene) { return ReadableJson(scene, false); }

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
