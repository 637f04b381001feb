// Helpers of the libFuzzer targets (tests/fuzz, docs/PERFORMANCE.md
// "Fuzzing"): readers that take a path get the input through a file of
// this process, rewritten for every input.
#ifndef RELIEF_TESTS_FUZZ_FUZZ_UTIL_H_
#define RELIEF_TESTS_FUZZ_FUZZ_UTIL_H_

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace relief::fuzz {

/// Writes the input to $TMPDIR/relief-fuzz-<pid>-<name> and returns the
/// path (the same for every input of a run, so files do not pile up).
inline std::string WriteInput(const uint8_t* data, size_t size,
                              const std::string& name) {
  const char* dir = std::getenv("TMPDIR");
  const std::string path = std::string(dir && *dir ? dir : "/tmp") +
                           "/relief-fuzz-" + std::to_string(::getpid()) + "-" +
                           name;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

/// A finding that is not a crash (an invariant broken): report and abort,
/// so that libFuzzer saves the input.
[[noreturn]] inline void Fail(const std::string& what) {
  std::fprintf(stderr, "relief fuzz: %s\n", what.c_str());
  std::abort();
}

}  // namespace relief::fuzz

#endif  // RELIEF_TESTS_FUZZ_FUZZ_UTIL_H_
