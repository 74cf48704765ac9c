#include "service/scene_paths.h"

#include <google/protobuf/util/json_util.h>

#include "offline/cli.h"

namespace segfill::cli {

using google::protobuf::Value;

std::string JsonOf(const google::protobuf::Message& m) {
  std::string json;
  (void)google::protobuf::util::MessageToJsonString(m, &json);
  return json;
}

// a label value: strings bare, anything else as JSON
std::string ValueText(const Value& v) {
  return v.kind_case() == Value::kStringValue ? v.string_value() : JsonOf(v);
}

bool ParseJson(const std::string& text, Value* value, std::string* error) {
  const auto status = google::protobuf::util::JsonStringToMessage(text, value);
  if (!status.ok()) *error = std::string(status.message());
  return status.ok();
}

// Sets root.PATH = value; PATH like "chute.feed_velocity" or "materials[1].density".
bool SetPath(Value* root, const std::string& path, const Value& value, std::string* error) {
  Value* cur = root;
  size_t pos = 0;
  while (pos < path.size()) {
    if (path[pos] == '[') {
      const size_t close = path.find(']', pos);
      int index = -1;
      if (close == std::string::npos || !ParseInt(path.substr(pos + 1, close - pos - 1), &index)) {
        *error = path + ": bad index";
        return false;
      }
      if (cur->kind_case() != Value::kListValue || index < 0 ||
          index >= cur->list_value().values_size()) {
        *error = path + ": no entry [" + std::to_string(index) + "] in the base scene";
        return false;
      }
      cur = cur->mutable_list_value()->mutable_values(index);
      pos = close + 1;
      if (pos < path.size() && path[pos] == '.') ++pos;
      continue;
    }
    const size_t end = path.find_first_of(".[", pos);
    const std::string name = path.substr(pos, end == std::string::npos ? end : end - pos);
    if (name.empty()) {
      *error = path + ": empty field name";
      return false;
    }
    if (cur->kind_case() != Value::kStructValue) cur->mutable_struct_value();
    cur = &(*cur->mutable_struct_value()->mutable_fields())[name];
    pos = end == std::string::npos ? path.size() : end + (path[end] == '.' ? 1 : 0);
  }
  *cur = value;
  return true;
}

const Value* GetPath(const Value& root, const std::string& path) {
  const Value* cur = &root;
  size_t pos = 0;
  while (pos < path.size()) {
    if (path[pos] == '[') {
      const size_t close = path.find(']', pos);
      int index = -1;
      if (close == std::string::npos || !ParseInt(path.substr(pos + 1, close - pos - 1), &index) ||
          cur->kind_case() != Value::kListValue || index < 0 ||
          index >= cur->list_value().values_size())
        return nullptr;
      cur = &cur->list_value().values(index);
      pos = close + 1;
      if (pos < path.size() && path[pos] == '.') ++pos;
      continue;
    }
    const size_t end = path.find_first_of(".[", pos);
    const std::string name = path.substr(pos, end == std::string::npos ? end : end - pos);
    if (cur->kind_case() != Value::kStructValue) return nullptr;
    const auto& fields = cur->struct_value().fields();
    const auto it = fields.find(name);
    if (it == fields.end()) return nullptr;
    cur = &it->second;
    pos = end == std::string::npos ? path.size() : end + (path[end] == '.' ? 1 : 0);
  }
  return cur;
}

Value ValueFromText(const std::string& text) {
  Value v;
  std::string ignored;
  if (ParseJson(text, &v, &ignored)) return v;
  v.Clear();
  v.set_string_value(text);
  return v;
}

}  // namespace segfill::cli
