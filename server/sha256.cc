#include "server/sha256.h"

#include <openssl/evp.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>

namespace segfill::server {
namespace {

constexpr size_t kChunkBytes = 64 * 1024;

// An EVP SHA-256 context; ok() is false once any OpenSSL call has failed.
class Hasher {
 public:
  Hasher() : ctx_(EVP_MD_CTX_new(), &EVP_MD_CTX_free) {
    ok_ = ctx_ && EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr) == 1;
  }

  void Update(std::string_view data) {
    if (ok_ && !data.empty()) ok_ = EVP_DigestUpdate(ctx_.get(), data.data(), data.size()) == 1;
  }

  std::optional<std::string> HexDigest() {
    std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
    unsigned int size = 0;
    if (!ok_ || EVP_DigestFinal_ex(ctx_.get(), digest.data(), &size) != 1) return std::nullopt;
    static constexpr char kHex[] = "0123456789abcdef";
    std::string out;
    out.reserve(2 * size);
    for (unsigned int i = 0; i < size; ++i) {
      out.push_back(kHex[digest[i] >> 4]);
      out.push_back(kHex[digest[i] & 0xf]);
    }
    return out;
  }

 private:
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx_;
  bool ok_ = false;
};

}  // namespace

std::string Sha256Hex(std::string_view data) {
  Hasher h;
  h.Update(data);
  std::optional<std::string> hex = h.HexDigest();
  if (!hex) {
    // content hashes key the cache and the store: never go on with a wrong one
    std::fputs("segfill: OpenSSL SHA-256 failed\n", stderr);
    std::abort();
  }
  return *std::move(hex);
}

std::optional<std::string> Sha256FileHex(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  Hasher h;
  auto buf = std::make_unique<char[]>(kChunkBytes);
  while (in) {
    in.read(buf.get(), kChunkBytes);
    h.Update(std::string_view(buf.get(), static_cast<size_t>(in.gcount())));
  }
  if (in.bad()) return std::nullopt;
  return h.HexDigest();
}

}  // namespace segfill::server
