// Helpers shared by the protocols tests: temporary folders and files.
#ifndef RELIEF_TESTS_PROTOCOLS_TEST_UTIL_H_
#define RELIEF_TESTS_PROTOCOLS_TEST_UTIL_H_

#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace relief::protocols::testing {

/// A fresh folder, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "relief-test-XXXXXX")
            .string();
    char* made = mkdtemp(pattern.data());
    EXPECT_NE(made, nullptr);
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const {
    return path_ + "/" + name;
  }

 private:
  std::string path_;
};

inline void WriteFile(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(
      std::filesystem::path(path).parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The examples folder of the source tree.
inline std::string ExamplesDir() {
  return std::string(RELIEF_SOURCE_DIR) + "/protocols";
}

/// A small valid constant-stimuli protocol (26 trials: 2 practice, 2 blocks).
inline std::string SmallConstantProtocol() {
  return R"(schema = 1
[experiment]
task = "small"
seed = 5
[design]
type = "constant"
repetitions = 4
blocks = 2
[factors]
s = [0.0, 0.05, 0.1]
theta_deg = [30, 60]
object = "plane"
texture = "builtin:plaster"
[practice]
trials = 2
[breaks]
every_trials = 5
)";
}

/// A small staircase protocol: 2 conditions x 2 starts, reversal stop.
inline std::string SmallStaircaseProtocol() {
  return R"(schema = 1
[experiment]
task = "stairs"
seed = 9
[design]
type = "staircase"
blocks = 2
[staircase]
method = "updown"
start = [0.2, 0.05]
max_trials = 12
min_trials = 4
[staircase.updown]
up = 1
down = 2
step_sizes = [0.04, 0.02]
max_reversals = 3
[factors]
theta_deg = [30, 60]
object = "plane"
texture = "builtin:gaussian"
[presentation]
layout = "sequential"
[timing]
stimulus_frames = 30
[practice]
trials = 2
)";
}

}  // namespace relief::protocols::testing

#endif  // RELIEF_TESTS_PROTOCOLS_TEST_UTIL_H_
