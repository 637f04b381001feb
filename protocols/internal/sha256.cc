#include "sha256.h"

#include <openssl/evp.h>

#include "relief/base/check.h"

namespace relief::protocols::internal {

// OpenSSL's SHA-256 (it uses the CPU's SHA instructions where there are
// any; a hand-written one cost a quarter of `relief stimuli`'s CPU time in
// re-reading the files it wrote, docs/PERFORMANCE.md).
std::string Sha256Hex(std::string_view bytes) {
  Sha256 digest;
  digest.Update(bytes.data(), bytes.size());
  return digest.Hex();
}

struct Sha256::Context {
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  ~Context() { EVP_MD_CTX_free(ctx); }
};

Sha256::Sha256() : context_(std::make_unique<Context>()) {
  RELIEF_CHECK(context_->ctx != nullptr &&
                   EVP_DigestInit_ex(context_->ctx, EVP_sha256(), nullptr) == 1,
               "OpenSSL's SHA-256 failed");
}

Sha256::~Sha256() = default;

void Sha256::Update(const void* data, size_t size) {
  RELIEF_CHECK(EVP_DigestUpdate(context_->ctx, data, size) == 1,
               "OpenSSL's SHA-256 failed");
}

std::string Sha256::Hex() {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  RELIEF_CHECK(
      EVP_DigestFinal_ex(context_->ctx, digest, &len) == 1 && len == 32,
      "OpenSSL's SHA-256 failed");
  static const char kDigits[] = "0123456789abcdef";
  std::string hex(2 * len, '0');
  for (unsigned int i = 0; i < len; ++i) {
    hex[2 * i] = kDigits[digest[i] >> 4];
    hex[2 * i + 1] = kDigits[digest[i] & 0xf];
  }
  return hex;
}

}  // namespace relief::protocols::internal
