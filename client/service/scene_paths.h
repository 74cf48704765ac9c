// Scene fields by path, as sweep variants and resubmit --set name them:
// "chute.feed_velocity", "materials[1].density" (the scene's snake_case
// field names, [k] for list entries), on the scene as a JSON value.
#pragma once

#include <google/protobuf/message.h>
#include <google/protobuf/struct.pb.h>

#include <string>

namespace segfill::cli {

// The message as protobuf's JSON.
std::string JsonOf(const google::protobuf::Message& m);
// A label value: strings bare, anything else as JSON.
std::string ValueText(const google::protobuf::Value& v);
// JSON text into a Value; false with *error.
bool ParseJson(const std::string& text, google::protobuf::Value* value, std::string* error);
// A --set value: JSON (a number, true, "text", [..]) or, when it does not
// parse as JSON, the bare text as a string.
google::protobuf::Value ValueFromText(const std::string& text);
// Sets root.PATH = value, creating objects on the way; false with *error for
// a bad index or an entry the list lacks.
bool SetPath(google::protobuf::Value* root, const std::string& path,
             const google::protobuf::Value& value, std::string* error);

// root.PATH, or nullptr when the path names nothing there.
const google::protobuf::Value* GetPath(const google::protobuf::Value& root,
                                       const std::string& path);

}  // namespace segfill::cli
