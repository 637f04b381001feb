// Helpers for the stimuli tests: temporary folders, writing test images,
// running the relief binary.
#ifndef RELIEF_TESTS_STIMULI_TEST_UTIL_H_
#define RELIEF_TESTS_STIMULI_TEST_UTIL_H_

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace relief::testing {

/// A fresh folder under the system temp folder, removed on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string File(const std::string& name) const {
    return (path_ / name).string();
  }

 private:
  std::filesystem::path path_;
};

/// Writes interleaved samples with OpenImageIO; `type` is "uint8",
/// "uint16", "half" or "float". Values are in [0, 1] (scaled to the type).
void WriteTestImage(const std::string& path, int width, int height,
                    int channels, const std::vector<double>& values,
                    const std::string& type);

/// Writes raw bytes to a file.
void WriteBytes(const std::string& path, const std::string& bytes);
std::string ReadBytes(const std::string& path);

/// The start of a PNG file (signature, an IHDR chunk declaring the given
/// size, a short IDAT chunk of zeros, all with valid CRCs) and no more.
std::string PngHeader(uint32_t width, uint32_t height);

struct CommandResult {
  int status = -1;  // exit status, or 128 + signal
  std::string out;  // stdout
  std::string err;  // stderr
};
/// Runs the relief binary with `args` (shell-quoted by the caller);
/// `asan_options` is appended to ASAN_OPTIONS for that process (no effect
/// outside sanitizer builds); `shell_prefix` runs first in the same shell
/// (e.g. "VAR=1 " or limits: see FileSizeLimit).
CommandResult RunRelief(const std::string& args,
                        const std::string& asan_options = "",
                        const std::string& shell_prefix = "");

/// A shell prefix for RunRelief that makes every write past `bytes` (in
/// each file) fail with EFBIG, as a full disk would: `ulimit -f` with
/// SIGXFSZ ignored, so the process sees the error instead of a signal.
/// Needs no privileges.
std::string FileSizeLimit(int64_t bytes);

}  // namespace relief::testing

#endif  // RELIEF_TESTS_STIMULI_TEST_UTIL_H_
