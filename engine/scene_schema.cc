#include "scene_schema.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>

#include "edit_distance.h"
#include "segfill/v1/scene.pb.h"

namespace segfill {

namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Value;

// Issues past this many are not listed (a hostile file may hold millions).
constexpr size_t kMaxIssues = 50;

// ", did you mean 'feed_velocity'?" when a field name is close enough.
std::string Suggestion(const Descriptor* message, const std::string& key) {
  std::string best;
  size_t best_distance = std::max<size_t>(2, key.size() / 3) + 1;
  for (int k = 0; k < message->field_count(); ++k) {
    const std::string& name = message->field(k)->name();
    const size_t d = EditDistance(key, name);
    if (d < best_distance) {
      best_distance = d;
      best = name;
    }
  }
  return best.empty() ? "" : "; did you mean '" + best + "'?";
}

// "-12", "7": what protobuf prints for a 64-bit integer.
bool IsDecimal(const std::string& s) {
  const size_t start = !s.empty() && s[0] == '-' ? 1 : 0;
  return s.size() > start && s.size() < 24 &&
         s.find_first_not_of("0123456789", start) == std::string::npos;
}

const char* KindName(const Value& v) {
  switch (v.kind_case()) {
    case Value::kNullValue:
      return "null";
    case Value::kNumberValue:
      return "a number";
    case Value::kStringValue:
      return "a string";
    case Value::kBoolValue:
      return "a boolean";
    case Value::kStructValue:
      return "an object";
    case Value::kListValue:
      return "an array";
    default:
      return "nothing";
  }
}

// A strict RFC 8259 reader that only checks: protobuf's parser takes
// trailing commas, single quotes, bare keys and repeated keys. Returns the
// first error with its line and column, or empty.
class JsonSyntax {
 public:
  explicit JsonSyntax(const std::string& text) : text_(text) {}

  std::string Check() {
    Space();
    if (!Value(0)) return error_;
    Space();
    if (at_ != text_.size()) Fail("text after the end of the JSON value");
    return error_;
  }

 private:
  static constexpr int kMaxDepth = 64;  // a scene nests 5 deep

  bool Fail(const std::string& what) {
    if (!error_.empty()) return false;
    size_t line = 1, column = 1;
    for (size_t k = 0; k < at_ && k < text_.size(); ++k) {
      if (text_[k] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    error_ = "line " + std::to_string(line) + ", column " + std::to_string(column) + ": " + what;
    return false;
  }
  void Space() {
    while (at_ < text_.size() &&
           (text_[at_] == ' ' || text_[at_] == '\t' || text_[at_] == '\n' || text_[at_] == '\r'))
      ++at_;
  }
  bool Literal(const char* word) {
    const std::string w(word);
    if (text_.compare(at_, w.size(), w) != 0) return Fail("unexpected character");
    at_ += w.size();
    return true;
  }
  bool String(std::string* out) {
    ++at_;  // the opening quote
    std::string value;
    while (at_ < text_.size()) {
      const auto c = static_cast<unsigned char>(text_[at_]);
      if (c == '"') {
        ++at_;
        if (out) *out = std::move(value);
        return true;
      }
      if (c < 0x20) return Fail("control character in a string");
      if (c == '\\') {
        ++at_;
        if (at_ >= text_.size()) break;
        const char e = text_[at_];
        if (e == 'u') {
          for (int k = 1; k <= 4; ++k) {
            if (at_ + k >= text_.size() ||
                !std::isxdigit(static_cast<unsigned char>(text_[at_ + k])))
              return Fail("bad \\u escape");
          }
          at_ += 4;
        } else if (std::string("\"\\/bfnrt").find(e) == std::string::npos) {
          return Fail(std::string("bad escape \\") + e);
        }
        value += e;
      } else {
        value += static_cast<char>(c);
      }
      ++at_;
    }
    return Fail("unterminated string");
  }
  bool Number() {
    const size_t start = at_;
    if (text_[at_] == '-') ++at_;
    auto digits = [&] {
      const size_t from = at_;
      while (at_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[at_]))) ++at_;
      return at_ > from;
    };
    if (at_ < text_.size() && text_[at_] == '0') {
      ++at_;
    } else if (!digits()) {
      return Fail("bad number");
    }
    if (at_ < text_.size() && text_[at_] == '.') {
      ++at_;
      if (!digits()) return Fail("bad number");
    }
    if (at_ < text_.size() && (text_[at_] == 'e' || text_[at_] == 'E')) {
      ++at_;
      if (at_ < text_.size() && (text_[at_] == '+' || text_[at_] == '-')) ++at_;
      if (!digits()) return Fail("bad number");
    }
    return at_ > start;
  }
  bool Value(int depth) {
    if (depth > kMaxDepth) return Fail("nested deeper than " + std::to_string(kMaxDepth));
    if (at_ >= text_.size()) return Fail("unexpected end of text");
    const char c = text_[at_];
    if (c == '{') return Object(depth);
    if (c == '[') return Array(depth);
    if (c == '"') return String(nullptr);
    if (c == 't') return Literal("true");
    if (c == 'f') return Literal("false");
    if (c == 'n') return Literal("null");
    if (c == '-' || std::isdigit(static_cast<unsigned char>(c))) return Number();
    return Fail(std::string("unexpected character '") + c + "'");
  }
  // after an element: ',' (another follows: true, *done false) or the closer
  // (*done true); anything else fails
  bool Separator(char close, bool* done) {
    Space();
    *done = false;
    if (at_ < text_.size() && text_[at_] == ',') {
      ++at_;
      Space();
      return true;
    }
    if (at_ < text_.size() && text_[at_] == close) {
      ++at_;
      *done = true;
      return true;
    }
    return Fail(std::string("expected ',' or '") + close + "'");
  }
  // the opener is at at_; true with *empty when the closer follows at once
  bool Open(char close, bool* empty) {
    ++at_;
    Space();
    *empty = at_ < text_.size() && text_[at_] == close;
    if (*empty) ++at_;
    return true;
  }
  bool Object(int depth) {
    std::set<std::string> keys;
    bool done = false;
    Open('}', &done);
    while (!done) {
      if (at_ >= text_.size() || text_[at_] != '"') return Fail("expected a quoted key");
      std::string key;
      if (!String(&key)) return false;
      if (!keys.insert(key).second) return Fail("key \"" + key + "\" given twice");
      Space();
      if (at_ >= text_.size() || text_[at_] != ':') return Fail("expected ':'");
      ++at_;
      Space();
      if (!Value(depth + 1) || !Separator('}', &done)) return false;
    }
    return true;
  }
  bool Array(int depth) {
    bool done = false;
    Open(']', &done);
    while (!done) {
      if (!Value(depth + 1) || !Separator(']', &done)) return false;
    }
    return true;
  }

  const std::string& text_;
  size_t at_ = 0;
  std::string error_;
};

class SchemaWalker {
 public:
  explicit SchemaWalker(std::vector<SceneIssue>* issues) : issues_(issues) {}

  void Message(const Value& value, const Descriptor* message, const std::string& path) {
    if (value.kind_case() != Value::kStructValue) {
      Add(path.empty() ? "json" : path,
          std::string("expected an object (") + message->name() + "), got " + KindName(value));
      return;
    }
    for (const auto& [key, child] : value.struct_value().fields()) {
      const FieldDescriptor* field = message->FindFieldByName(key);
      for (int k = 0; !field && k < message->field_count(); ++k) {
        if (message->field(k)->json_name() == key) field = message->field(k);
      }
      const std::string child_path = path.empty() ? key : path + "." + key;
      if (!field) {
        Add(child_path, "unknown field" + Suggestion(message, key));
        continue;
      }
      if (child.kind_case() == Value::kNullValue) continue;  // null = unset
      if (field->is_repeated()) {
        if (child.kind_case() != Value::kListValue) {
          Add(child_path, std::string("expected an array, got ") + KindName(child));
          continue;
        }
        const auto& items = child.list_value().values();
        for (int i = 0; i < items.size() && issues_->size() < kMaxIssues; ++i) {
          Field(items[i], field, child_path + "[" + std::to_string(i) + "]");
        }
      } else {
        Field(child, field, child_path);
      }
    }
  }

 private:
  void Add(const std::string& field, const std::string& reason) {
    if (issues_->size() < kMaxIssues) issues_->push_back({field, reason});
  }

  // An integer field: a JSON number without a fraction in [lo, hi]; 64-bit
  // fields may also come as a decimal string (protobuf prints them so).
  void Integer(const Value& v, const std::string& path, double lo, double hi, bool string_ok,
               bool unsigned_64 = false) {
    double x = 0.0;
    if (v.kind_case() == Value::kNumberValue) {
      x = v.number_value();
    } else if (string_ok && v.kind_case() == Value::kStringValue && IsDecimal(v.string_value())) {
      // a decimal string is exact: the whole 64-bit range
      errno = 0;
      const std::string& text = v.string_value();
      if (unsigned_64) {
        if (text[0] == '-' || (std::strtoull(text.c_str(), nullptr, 10), errno == ERANGE))
          Add(path, text + " is outside the field's range [0, 18446744073709551615]");
      } else if (std::strtoll(text.c_str(), nullptr, 10), errno == ERANGE) {
        Add(path, text + " is outside the field's range of a 64-bit integer");
      }
      return;
    } else {
      Add(path, std::string("expected an integer, got ") + KindName(v));
      return;
    }
    if (!std::isfinite(x) || x != std::floor(x)) {
      Add(path, "expected an integer, got a fraction");
    } else if (x < lo || x > hi) {
      char text[160];
      std::snprintf(text, sizeof text, "%.17g is outside the field's range [%.17g, %.17g]", x, lo,
                    hi);
      Add(path, text);
    }
  }

  void Field(const Value& v, const FieldDescriptor* field, const std::string& path) {
    switch (field->cpp_type()) {
      case FieldDescriptor::CPPTYPE_MESSAGE:
        Message(v, field->message_type(), path);
        return;
      case FieldDescriptor::CPPTYPE_BOOL:
        if (v.kind_case() != Value::kBoolValue)
          Add(path, std::string("expected true or false, got ") + KindName(v));
        return;
      case FieldDescriptor::CPPTYPE_STRING:
        if (v.kind_case() != Value::kStringValue)
          Add(path, std::string("expected a string, got ") + KindName(v));
        return;
      case FieldDescriptor::CPPTYPE_DOUBLE:
      case FieldDescriptor::CPPTYPE_FLOAT:
        if (v.kind_case() != Value::kNumberValue)
          Add(path, std::string("expected a number, got ") + KindName(v));
        return;
      case FieldDescriptor::CPPTYPE_INT32:
        Integer(v, path, std::numeric_limits<int32_t>::min(), std::numeric_limits<int32_t>::max(),
                false);
        return;
      case FieldDescriptor::CPPTYPE_UINT32:
        Integer(v, path, 0, std::numeric_limits<uint32_t>::max(), false);
        return;
      case FieldDescriptor::CPPTYPE_INT64:
        // within 2^53: exact in a JSON number
        Integer(v, path, -9007199254740992.0, 9007199254740992.0, true);
        return;
      case FieldDescriptor::CPPTYPE_UINT64:
        Integer(v, path, 0, 9007199254740992.0, true, true);
        return;
      case FieldDescriptor::CPPTYPE_ENUM: {
        const auto* type = field->enum_type();
        if (v.kind_case() == Value::kStringValue) {
          if (!type->FindValueByName(v.string_value())) {
            std::string names;
            for (int k = 0; k < type->value_count(); ++k)
              names += (k ? ", " : "") + type->value(k)->name();
            Add(path, "unknown value '" + v.string_value() + "' (one of " + names + ")");
          }
        } else if (v.kind_case() == Value::kNumberValue) {
          const double x = v.number_value();
          if (x != std::floor(x) || std::abs(x) > 1e9 ||
              !type->FindValueByNumber(static_cast<int>(x))) {
            Add(path, "no " + type->name() + " has the number " + std::to_string(x));
          }
        } else {
          Add(path, std::string("expected a ") + type->name() + " name, got " + KindName(v));
        }
        return;
      }
    }
  }

  std::vector<SceneIssue>* issues_;
};

}  // namespace

std::vector<SceneIssue> CheckSceneJson(const std::string& json) {
  std::vector<SceneIssue> issues;
  if (const std::string error = JsonSyntax(json).Check(); !error.empty()) {
    issues.push_back({"json", "not valid JSON: " + error});
    return issues;
  }
  Value root;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &root);
  if (!status.ok()) {
    issues.push_back({"json", "not valid JSON: " + std::string(status.message())});
    return issues;
  }
  SchemaWalker(&issues).Message(root, v1::Scene::descriptor(), "");
  return issues;
}

}  // namespace segfill
