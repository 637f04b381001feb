// SHA-256 (FIPS 180-4, by OpenSSL) of a byte string, for protocol and
// stimulus hashes.
#ifndef RELIEF_PROTOCOLS_INTERNAL_SHA256_H_
#define RELIEF_PROTOCOLS_INTERNAL_SHA256_H_

#include <string>
#include <string_view>

namespace relief::protocols::internal {

/// The SHA-256 digest of `bytes` as 64 lower-case hex digits.
std::string Sha256Hex(std::string_view bytes);

}  // namespace relief::protocols::internal

#endif  // RELIEF_PROTOCOLS_INTERNAL_SHA256_H_
