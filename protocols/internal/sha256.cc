#include "sha256.h"

#include <openssl/evp.h>

#include "relief/base/check.h"

namespace relief::protocols::internal {

// OpenSSL's SHA-256 (it uses the CPU's SHA instructions where there are
// any; a hand-written one cost a quarter of `relief stimuli`'s CPU time in
// re-reading the files it wrote, docs/PERFORMANCE.md).
std::string Sha256Hex(std::string_view bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  RELIEF_CHECK(EVP_Digest(bytes.data(), bytes.size(), digest, &len,
                          EVP_sha256(), nullptr) == 1 &&
                   len == 32,
               "OpenSSL's SHA-256 failed");
  static const char kDigits[] = "0123456789abcdef";
  std::string hex(64, '0');
  for (unsigned int i = 0; i < len; ++i) {
    hex[2 * i] = kDigits[digest[i] >> 4];
    hex[2 * i + 1] = kDigits[digest[i] & 0xf];
  }
  return hex;
}

}  // namespace relief::protocols::internal
