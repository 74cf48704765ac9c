// SHA-256 (OpenSSL EVP) for content hashes: scenes, cache keys, bed files.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace segfill::server {

// Lowercase hex digest of the bytes.
std::string Sha256Hex(std::string_view data);

// Digest of a file's bytes; nullopt when it cannot be read.
std::optional<std::string> Sha256FileHex(const std::filesystem::path& path);

}  // namespace segfill::server
