// Helpers shared by the tests (relief_test_util): temporary folders,
// writing test images, and (tests/stimuli/process.h) running the relief
// binary.
#ifndef RELIEF_TESTS_STIMULI_TEST_UTIL_H_
#define RELIEF_TESTS_STIMULI_TEST_UTIL_H_

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/stimuli/process.h"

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

/// The lines of `text`, each split at tabs as std::getline splits them (a
/// final tab adds no empty field; an empty line is an empty row).
std::vector<std::vector<std::string>> TsvRows(const std::string& text);
/// TsvRows of the file at `path`.
std::vector<std::vector<std::string>> ReadTsv(const std::string& path);

/// How many '\n' `s` holds (a one-line message has 1).
int CountLines(const std::string& s);

/// The start of a PNG file (signature, an IHDR chunk declaring the given
/// size, a short IDAT chunk of zeros, all with valid CRCs) and no more.
std::string PngHeader(uint32_t width, uint32_t height);

}  // namespace relief::testing

#endif  // RELIEF_TESTS_STIMULI_TEST_UTIL_H_
