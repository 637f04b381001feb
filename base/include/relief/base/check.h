// RELIEF_CHECK: the programmer-error channel. A broken invariant or a misuse
// of an interface (never bad input from a user or a file, which comes back
// as a relief::Status) stops the process with the file, line, condition and
// reason on stderr.
#ifndef RELIEF_BASE_CHECK_H_
#define RELIEF_BASE_CHECK_H_

#include <string>
#include <string_view>

namespace relief::internal {
/// Prints "FILE:LINE: check failed: CONDITION: REASON" and aborts.
[[noreturn]] void CheckFailed(const char* file, int line, const char* condition,
                              std::string_view reason);
}  // namespace relief::internal

/// Aborts with `reason` (anything convertible to std::string_view) when
/// `condition` is false. Always evaluated, also in release builds.
#define RELIEF_CHECK(condition, reason)                               \
  do {                                                                \
    if (!(condition)) {                                               \
      ::relief::internal::CheckFailed(__FILE__, __LINE__, #condition, \
                                      (reason));                      \
    }                                                                 \
  } while (0)

namespace relief {

/// For the options' `bool IsValid(std::string* why) const`: `why`, or a
/// per-thread scratch string when the caller passed null (and so does not
/// want the reason). Every IsValid starts with `why = ReasonSink(why);`, so
/// that a null `why` is never written through.
inline std::string* ReasonSink(std::string* why) {
  thread_local std::string scratch;
  return why != nullptr ? why : &scratch;
}

}  // namespace relief

#endif  // RELIEF_BASE_CHECK_H_
