// The README's rendering examples run as written (with the built `relief`
// on the path, in an empty folder), and the texture flags name every
// built-in texture that exists.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "relief/base/text.h"
#include "relief/stimuli/texture.h"
#include "tests/protocols/test_util.h"
#include "tests/stimuli/process.h"

namespace relief::protocols {
namespace {

namespace fs = std::filesystem;
using testing::ReadFile;
using testing::TempDir;

using ::relief::testing::ProcessResult;

// Runs `script` with bash -e in `dir`, with the build's relief first on
// the path.
ProcessResult Bash(const std::string& script, const TempDir& dir) {
  const char* path = std::getenv("PATH");
  ::relief::testing::ProcessOptions options;
  options.cwd = dir.path();
  options.set_env = {{"PATH", std::string(RELIEF_BINARY_DIR) + ":" +
                                  (path ? path : "/usr/bin:/bin")}};
  return ::relief::testing::RunProcess(
      {"/bin/bash", "-e", "-o", "pipefail", "-c", script}, dir.path(), options);
}

// The README's ```sh block that begins with `first_line`.
std::string ReadmeBlock(const std::string& first_line) {
  const std::string readme =
      ReadFile(std::string(RELIEF_SOURCE_DIR) + "/README.md");
  const size_t start = readme.find("```sh\n" + first_line);
  EXPECT_NE(start, std::string::npos) << first_line;
  if (start == std::string::npos) return "";
  const size_t body = start + 6;
  const size_t end = readme.find("```", body);
  return readme.substr(body, end - body);
}

TEST(ReadmeTest, TheRenderingExamplesRunOnAFreshMachine) {
  const std::string block = ReadmeBlock("# The plane contract");
  ASSERT_NE(block.find("relief render"), std::string::npos) << block;
  TempDir dir;
  const ProcessResult e = Bash(block, dir);
  ASSERT_EQ(e.status, 0) << block << "\n" << e.err;
  for (const char* file : {"plaster-70.png", "cyl-warp.png", "cyl-diffuse.png",
                           "cyl-blackshot.png", "cyl-2.5d.png"}) {
    EXPECT_TRUE(fs::exists(dir / file)) << file;
  }
  // relief stats: a header and one row per cylinder.
  const std::vector<std::string> lines = Split(e.out, '\n');
  ASSERT_EQ(lines.size(), 6u) << e.out;
  EXPECT_EQ(lines[0].rfind("file\tpixels\tmean", 0), 0u) << lines[0];
}

TEST(ReadmeTest, TextureFlagsNameEveryBuiltInTexture) {
  TempDir dir;
  const std::vector<std::string> names = stimuli::BuiltinTextureNames();
  ASSERT_GE(names.size(), 4u);
  for (const char* command : {"view", "render", "stimuli"}) {
    const ProcessResult help =
        Bash(std::string("relief ") + command + " --help", dir);
    ASSERT_EQ(help.status, 0) << command << ": " << help.err;
    for (const std::string& name : names) {
      EXPECT_NE(help.out.find("builtin:" + name), std::string::npos)
          << "relief " << command << " --help lacks builtin:" << name;
    }
  }
  // A texture file that is not there: the error offers the built-in ones.
  for (const char* command :
       {"relief render --texture photo.png --out o.png",
        "relief stimuli --grid s=0 --texture photo.png --out o"}) {
    const ProcessResult e = Bash(command, dir);
    EXPECT_EQ(e.status, 2) << command;
    EXPECT_EQ(std::count(e.err.begin(), e.err.end(), '\n'), 1) << e.err;
    EXPECT_NE(e.err.find("photo.png: no such file"), std::string::npos)
        << e.err;
    for (const std::string& name : names) {
      EXPECT_NE(e.err.find("builtin:" + name), std::string::npos) << e.err;
    }
    EXPECT_FALSE(fs::exists(dir / "o.png"));
  }
}

}  // namespace
}  // namespace relief::protocols
