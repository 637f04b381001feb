// RELIEF_CHECK: programmer errors (STYLE lesson 4) abort with a reason.
#ifndef RELIEF_PROTOCOLS_INTERNAL_CHECK_H_
#define RELIEF_PROTOCOLS_INTERNAL_CHECK_H_

#include <cstdio>
#include <cstdlib>
#include <string>

#define RELIEF_CHECK(condition, reason)                                \
  do {                                                                 \
    if (!(condition)) {                                                \
      std::fprintf(stderr, "%s:%d: check failed: %s: %s\n", __FILE__,  \
                   __LINE__, #condition, std::string(reason).c_str()); \
      std::abort();                                                    \
    }                                                                  \
  } while (0)

#endif  // RELIEF_PROTOCOLS_INTERNAL_CHECK_H_
