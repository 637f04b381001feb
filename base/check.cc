#include "relief/base/check.h"

#include <cstdio>
#include <cstdlib>

namespace relief::internal {

void CheckFailed(const char* file, int line, const char* condition,
                 std::string_view reason) {
  std::fprintf(stderr, "%s:%d: check failed: %s: %.*s\n", file, line, condition,
               static_cast<int>(reason.size()), reason.data());
  std::fflush(stderr);
  std::abort();
}

}  // namespace relief::internal
