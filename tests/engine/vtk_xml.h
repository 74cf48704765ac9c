// Reads the VTK XML files a run writes, for tests: a real XML parser
// (expat) into a small element tree, and the base64 binary arrays decoded.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace segfill::testing {

struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::string text;  // character data directly inside
  std::vector<std::unique_ptr<XmlElement>> children;

  // The elements named name at any depth below this one, in document order.
  std::vector<const XmlElement*> Find(const std::string& name) const;
  // The first DataArray below with Name="name", or nullptr.
  const XmlElement* DataArray(const std::string& name) const;
  std::string Attribute(const std::string& key) const;
};

// Parses xml; on a syntax error (or a document that is not complete) returns
// nullptr with expat's message and line in *error.
std::unique_ptr<XmlElement> ParseXml(const std::string& xml, std::string* error);
std::unique_ptr<XmlElement> ParseXmlFile(const std::filesystem::path& path, std::string* error);

// The bytes of a format="binary" DataArray written with header_type UInt64:
// a base64 run of the byte count, then one of the values. Empty and *error
// set when the text does not decode or the count does not match.
std::string DecodeBinaryArray(const XmlElement& array, std::string* error);

// The values of a binary DataArray as T, bit for bit.
template <typename T>
std::vector<T> ArrayValues(const XmlElement& array, std::string* error) {
  const std::string bytes = DecodeBinaryArray(array, error);
  std::vector<T> values(bytes.size() / sizeof(T));
  if (!values.empty()) std::memcpy(values.data(), bytes.data(), values.size() * sizeof(T));
  return values;
}

}  // namespace segfill::testing
