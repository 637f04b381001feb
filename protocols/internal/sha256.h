// SHA-256 (FIPS 180-4, by OpenSSL) of a byte string, for protocol and
// stimulus hashes.
#ifndef RELIEF_PROTOCOLS_INTERNAL_SHA256_H_
#define RELIEF_PROTOCOLS_INTERNAL_SHA256_H_

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

namespace relief::protocols::internal {

/// The SHA-256 digest of `bytes` as 64 lower-case hex digits.
std::string Sha256Hex(std::string_view bytes);

/// The same digest of bytes given a piece at a time.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void Update(const void* data, size_t size);
  /// The digest of everything given; the object is not to be used after.
  std::string Hex();

 private:
  struct Context;
  std::unique_ptr<Context> context_;
};

}  // namespace relief::protocols::internal

#endif  // RELIEF_PROTOCOLS_INTERNAL_SHA256_H_
