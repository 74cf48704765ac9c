#include "vtk_xml.h"

#include <expat.h>

#include <fstream>
#include <sstream>

namespace segfill::testing {

std::vector<const XmlElement*> XmlElement::Find(const std::string& wanted) const {
  std::vector<const XmlElement*> found;
  for (const auto& child : children) {
    if (child->name == wanted) found.push_back(child.get());
    for (const XmlElement* e : child->Find(wanted)) found.push_back(e);
  }
  return found;
}

const XmlElement* XmlElement::DataArray(const std::string& wanted) const {
  for (const XmlElement* e : Find("DataArray"))
    if (e->Attribute("Name") == wanted) return e;
  return nullptr;
}

std::string XmlElement::Attribute(const std::string& key) const {
  const auto it = attributes.find(key);
  return it == attributes.end() ? "" : it->second;
}

namespace {

struct Builder {
  std::unique_ptr<XmlElement> root;
  std::vector<XmlElement*> open;
};

void OnStart(void* data, const XML_Char* name, const XML_Char** attributes) {
  auto* b = static_cast<Builder*>(data);
  auto element = std::make_unique<XmlElement>();
  element->name = name;
  for (int i = 0; attributes[i]; i += 2) element->attributes[attributes[i]] = attributes[i + 1];
  XmlElement* raw = element.get();
  if (b->open.empty()) {
    b->root = std::move(element);
  } else {
    b->open.back()->children.push_back(std::move(element));
  }
  b->open.push_back(raw);
}

void OnEnd(void* data, const XML_Char*) { static_cast<Builder*>(data)->open.pop_back(); }

void OnText(void* data, const XML_Char* text, int length) {
  auto* b = static_cast<Builder*>(data);
  if (!b->open.empty()) b->open.back()->text.append(text, static_cast<size_t>(length));
}

int Base64Digit(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

// Decodes one padded base64 run; false on a character outside the alphabet.
bool DecodeBase64(const std::string& text, std::string* out) {
  if (text.size() % 4 != 0) return false;
  for (size_t i = 0; i < text.size(); i += 4) {
    uint32_t v = 0;
    int pad = 0;
    for (size_t k = 0; k < 4; ++k) {
      const char c = text[i + k];
      if (c == '=' && i + 4 == text.size() && k >= 2) {
        ++pad;
        v <<= 6;
        continue;
      }
      const int d = Base64Digit(c);
      if (d < 0 || pad > 0) return false;
      v = v << 6 | static_cast<uint32_t>(d);
    }
    out->push_back(static_cast<char>(v >> 16));
    if (pad < 2) out->push_back(static_cast<char>((v >> 8) & 255));
    if (pad < 1) out->push_back(static_cast<char>(v & 255));
  }
  return true;
}

}  // namespace

std::unique_ptr<XmlElement> ParseXml(const std::string& xml, std::string* error) {
  Builder b;
  XML_Parser parser = XML_ParserCreate(nullptr);
  XML_SetUserData(parser, &b);
  XML_SetElementHandler(parser, OnStart, OnEnd);
  XML_SetCharacterDataHandler(parser, OnText);
  const bool ok =
      XML_Parse(parser, xml.data(), static_cast<int>(xml.size()), 1) != XML_STATUS_ERROR;
  if (!ok) {
    *error = std::string(XML_ErrorString(XML_GetErrorCode(parser))) + " at line " +
             std::to_string(XML_GetCurrentLineNumber(parser));
  }
  XML_ParserFree(parser);
  if (!ok) return nullptr;
  return std::move(b.root);
}

std::unique_ptr<XmlElement> ParseXmlFile(const std::filesystem::path& path, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path.string() + ": cannot read";
    return nullptr;
  }
  std::ostringstream content;
  content << in.rdbuf();
  return ParseXml(content.str(), error);
}

std::string DecodeBinaryArray(const XmlElement& array, std::string* error) {
  std::string text;
  for (char c : array.text)
    if (!std::isspace(static_cast<unsigned char>(c))) text += c;
  // the header's 8 bytes take 12 characters (one padded triple)
  std::string header, values;
  if (text.size() < 12 || !DecodeBase64(text.substr(0, 12), &header) || header.size() != 8 ||
      !DecodeBase64(text.substr(12), &values)) {
    *error = array.Attribute("Name") + ": not base64 with a UInt64 header";
    return "";
  }
  uint64_t count = 0;
  std::memcpy(&count, header.data(), sizeof count);
  if (count != values.size()) {
    *error = array.Attribute("Name") + ": header says " + std::to_string(count) +
             " bytes, data has " + std::to_string(values.size());
    return "";
  }
  return values;
}

}  // namespace segfill::testing
