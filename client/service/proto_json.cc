#include "service/proto_json.h"

#include <google/protobuf/stubs/strutil.h>

#include <cctype>

namespace segfill::cli {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

void AppendMessage(const Message& m, std::string* out);

// element index of a repeated field, or the field itself when index < 0
void AppendValue(const Message& m, const FieldDescriptor* f, int index, std::string* out) {
  const Reflection* r = m.GetReflection();
  const bool rep = index >= 0;
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32:
      *out += std::to_string(rep ? r->GetRepeatedInt32(m, f, index) : r->GetInt32(m, f));
      break;
    case FieldDescriptor::CPPTYPE_INT64:
      *out += std::to_string(rep ? r->GetRepeatedInt64(m, f, index) : r->GetInt64(m, f));
      break;
    case FieldDescriptor::CPPTYPE_UINT32:
      *out += std::to_string(rep ? r->GetRepeatedUInt32(m, f, index) : r->GetUInt32(m, f));
      break;
    case FieldDescriptor::CPPTYPE_UINT64:
      *out += std::to_string(rep ? r->GetRepeatedUInt64(m, f, index) : r->GetUInt64(m, f));
      break;
    case FieldDescriptor::CPPTYPE_DOUBLE:
      *out += analysis::JsonNumber(rep ? r->GetRepeatedDouble(m, f, index) : r->GetDouble(m, f));
      break;
    case FieldDescriptor::CPPTYPE_FLOAT:
      *out += analysis::JsonNumber(rep ? r->GetRepeatedFloat(m, f, index) : r->GetFloat(m, f));
      break;
    case FieldDescriptor::CPPTYPE_BOOL:
      *out += (rep ? r->GetRepeatedBool(m, f, index) : r->GetBool(m, f)) ? "true" : "false";
      break;
    case FieldDescriptor::CPPTYPE_ENUM:
      *out +=
          analysis::JsonString(EnumWord(rep ? r->GetRepeatedEnum(m, f, index) : r->GetEnum(m, f)));
      break;
    case FieldDescriptor::CPPTYPE_STRING: {
      const std::string s = rep ? r->GetRepeatedString(m, f, index) : r->GetString(m, f);
      if (f->type() == FieldDescriptor::TYPE_BYTES) {
        std::string b64;
        google::protobuf::Base64Escape(s, &b64);
        *out += analysis::JsonString(b64);
      } else {
        *out += analysis::JsonString(s);
      }
      break;
    }
    case FieldDescriptor::CPPTYPE_MESSAGE:
      AppendMessage(rep ? r->GetRepeatedMessage(m, f, index) : r->GetMessage(m, f), out);
      break;
  }
}

void AppendMessage(const Message& m, std::string* out) {
  if (m.GetDescriptor() == v1::Segregation::descriptor()) {
    *out += analysis::SegregationJson(static_cast<const v1::Segregation&>(m));
    return;
  }
  const Reflection* r = m.GetReflection();
  *out += "{";
  bool first = true;
  for (int k = 0; k < m.GetDescriptor()->field_count(); ++k) {
    const FieldDescriptor* f = m.GetDescriptor()->field(k);
    const bool unset = !f->is_repeated() && f->has_presence() && !r->HasField(m, f);
    if (unset && f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) continue;
    *out += first ? "" : ",";
    first = false;
    *out += analysis::JsonString(f->name()) + ":";
    if (unset) {
      *out += "null";
    } else if (f->is_map()) {
      *out += "{";
      const int n = r->FieldSize(m, f);
      for (int e = 0; e < n; ++e) {
        const Message& entry = r->GetRepeatedMessage(m, f, e);
        const FieldDescriptor* key = entry.GetDescriptor()->field(0);
        std::string key_text;
        AppendValue(entry, key, -1, &key_text);
        if (key_text.empty() || key_text.front() != '"') key_text = "\"" + key_text + "\"";
        *out += (e ? "," : "") + key_text + ":";
        AppendValue(entry, entry.GetDescriptor()->field(1), -1, out);
      }
      *out += "}";
    } else if (f->is_repeated()) {
      *out += "[";
      const int n = r->FieldSize(m, f);
      for (int e = 0; e < n; ++e) {
        *out += e ? "," : "";
        AppendValue(m, f, e, out);
      }
      *out += "]";
    } else {
      AppendValue(m, f, -1, out);
    }
  }
  *out += "}";
}

}  // namespace

std::string EnumWord(const google::protobuf::EnumValueDescriptor* value) {
  const google::protobuf::EnumDescriptor* type = value->type();
  std::string prefix = type->value(0)->name();  // the values' common prefix, to an '_'
  for (int k = 1; k < type->value_count(); ++k) {
    const std::string& name = type->value(k)->name();
    size_t n = 0;
    while (n < prefix.size() && n < name.size() && prefix[n] == name[n]) ++n;
    prefix.resize(n);
  }
  const size_t cut = prefix.rfind('_');
  std::string word = value->name().substr(cut == std::string::npos ? 0 : cut + 1);
  for (char& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return word;
}

std::string CsvNumber(double v) {
  const std::string s = analysis::JsonNumber(v);
  return s == "null" ? "" : s;
}

std::string ToJson(const google::protobuf::Message& message) {
  std::string json;
  AppendMessage(message, &json);
  return json;
}

}  // namespace segfill::cli
