// SHA-256 through OpenSSL: the FIPS 180-4 vectors, as bytes and as files.
#include "server/sha256.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace segfill::server {
namespace {

namespace fs = std::filesystem;

fs::path TempFile(const std::string& name, const std::string& bytes) {
  const fs::path path =
      fs::temp_directory_path() / ("segfill-sha256-" + std::to_string(getpid()) + "-" + name);
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string("a\0b", 3)), Sha256Hex(std::string_view("a\0b", 3)));
}

TEST(Sha256, FilesInChunks) {
  // 1,000,000 bytes: fifteen whole 64 KiB chunks and a partial one
  const fs::path million = TempFile("million", std::string(1'000'000, 'a'));
  EXPECT_EQ(Sha256FileHex(million),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  EXPECT_EQ(Sha256FileHex(million), Sha256Hex(std::string(1'000'000, 'a')));
  const fs::path chunk = TempFile("chunk", std::string(64 * 1024, 'x'));
  EXPECT_EQ(Sha256FileHex(chunk), Sha256Hex(std::string(64 * 1024, 'x')));
  const fs::path empty = TempFile("empty", "");
  EXPECT_EQ(Sha256FileHex(empty),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256FileHex(TempFile("abc", "abc")), Sha256Hex("abc"));
  EXPECT_EQ(Sha256FileHex("/nonexistent/segfill-sha256"), std::nullopt);
  for (const char* name : {"million", "chunk", "empty", "abc"}) {
    fs::remove(fs::temp_directory_path() /
               ("segfill-sha256-" + std::to_string(getpid()) + "-" + name));
  }
}

}  // namespace
}  // namespace segfill::server
