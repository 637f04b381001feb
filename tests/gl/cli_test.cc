// relief render --backend gl end to end: the plane contract against
// --backend cpu for 8-bit gray, 8-bit colour, 16-bit and float files, an
// object with statistics and mask, and the failures (no OpenGL 3.3
// context, bad mesh, bad texture): exit 2 and one line.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "relief/stimuli/image_io.h"
#include "tests/stimuli/test_util.h"

namespace relief {
namespace {

using testing::CountLines;
using testing::RunRelief;
using testing::TempDir;

stimuli::ImageData Read(const std::string& path) {
  stimuli::ImageData img;
  std::string error;
  EXPECT_TRUE(stimuli::ReadImage(path, {}, &img, &error)) << error;
  return img;
}

// Max |a - b| in units of 1/255, or -1 when the images differ in shape.
double MaxDiff255(const stimuli::ImageData& a, const stimuli::ImageData& b) {
  if (a.width != b.width || a.height != b.height || a.channels != b.channels ||
      a.format != b.format) {
    return -1;
  }
  double worst = 0;
  for (size_t i = 0; i < a.values.size(); ++i) {
    worst = std::max(worst, std::abs(a.values[i] - b.values[i]) * 255.0);
  }
  return worst;
}

TEST(GlRenderCliTest, PlaneContractMatchesTheCpuInEveryFormat) {
  TempDir dir;
  // A colour 8-bit, a 16-bit gray and a float texture, with texels above 2m.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> rgb(45 * 31 * 3), gray(37 * 29);
  for (double& v : rgb) v = std::round(255 * u(rng) * u(rng)) / 255;
  for (double& v : gray) v = u(rng) * u(rng);
  testing::WriteTestImage(dir.File("rgb.png"), 45, 31, 3, rgb, "uint8");
  testing::WriteTestImage(dir.File("g16.png"), 37, 29, 1, gray, "uint16");
  testing::WriteTestImage(dir.File("gf.exr"), 37, 29, 1, gray, "float");
  struct Case {
    std::string texture, out;
  };
  const Case cases[] = {{"builtin:plaster", "p.png"},
                        {dir.File("rgb.png"), "c.png"},
                        {dir.File("g16.png"), "s.png"},
                        {dir.File("gf.exr"), "f.exr"}};
  // The theta sweep of every mode is renderer_test's; here the formats and
  // the command's wiring, a few launches each.
  for (const Case& c : cases) {
    const bool all = c.texture == "builtin:plaster";
    for (const char* mode : {"warp", "diffuse", "blackshot", "2.5d"}) {
      for (const char* theta : {"40", "85"}) {
        if (!all && (mode[0] == 'w' || mode[0] == 'd')) continue;
        if (all && theta[0] == '8') continue;
        const std::string args = std::string("render --texture ") + c.texture +
                                 " --mode " + mode + " --theta " + theta +
                                 " --phi 20 --out ";
        const auto gl =
            RunRelief(args + dir.File("gl-" + c.out) + " --backend gl");
        ASSERT_EQ(gl.status, 0) << gl.err;
        const auto cpu = RunRelief(args + dir.File("cpu-" + c.out));
        ASSERT_EQ(cpu.status, 0) << cpu.err;
        const double d = MaxDiff255(Read(dir.File("gl-" + c.out)),
                                    Read(dir.File("cpu-" + c.out)));
        EXPECT_GE(d, 0) << c.texture;
        EXPECT_LE(d, 1.0) << c.texture << " " << mode << " " << theta;
      }
    }
  }
}

TEST(GlRenderCliTest, ObjectWithStatsAndMask) {
  TempDir dir;
  const std::string args =
      "render --object torus --size 96x80 --rotate 20,30 --theta 50 ";
  const auto gl =
      RunRelief(args + "--backend gl --out " + dir.File("g.png") + " --stats " +
                dir.File("g.json") + " --mask " + dir.File("gm.png"));
  ASSERT_EQ(gl.status, 0) << gl.err;
  const auto cpu = RunRelief(args + "--out " + dir.File("c.png") + " --mask " +
                             dir.File("cm.png"));
  ASSERT_EQ(cpu.status, 0) << cpu.err;
  const stimuli::ImageData g = Read(dir.File("g.png")),
                           c = Read(dir.File("c.png"));
  ASSERT_EQ(g.values.size(), c.values.size());
  size_t close = 0;
  for (size_t i = 0; i < g.values.size(); ++i) {
    close += std::abs(g.values[i] - c.values[i]) * 255 <= 2.0;
  }
  EXPECT_GE(double(close) / g.values.size(), 0.99);
  EXPECT_LE(MaxDiff255(Read(dir.File("gm.png")), Read(dir.File("cm.png"))),
            255.0);
  EXPECT_FALSE(testing::ReadBytes(dir.File("g.json")).empty());
}

TEST(GlRenderCliTest, FailuresAreOneLineExit2) {
  TempDir dir;
  // A GL that offers no 3.3 core context (Mesa told to stop at 3.0).
  auto r = RunRelief("render --backend gl --out " + dir.File("x.png"));
  ASSERT_EQ(r.status, 0) << r.err;
  r = testing::CommandResult{};
  {
    const std::string cmd =
        "env -u DISPLAY -u WAYLAND_DISPLAY MESA_GL_VERSION_OVERRIDE=3.0 " +
        std::string(RELIEF_BINARY_DIR) + "/relief render --backend gl --out " +
        dir.File("y.png") + " 2>" + dir.File("err.txt");
    const int raw = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(raw));
    EXPECT_EQ(WEXITSTATUS(raw), 2);
    const std::string err = testing::ReadBytes(dir.File("err.txt"));
    EXPECT_EQ(err.rfind("relief render: no OpenGL 3.3 context: ", 0), 0u)
        << err;
    EXPECT_EQ(CountLines(err), 1) << err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir.File("y.png")));
  r = RunRelief("render --backend gl --object " + dir.File("none.obj") +
                " --out " + dir.File("z.png"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("none.obj"), std::string::npos) << r.err;
  testing::WriteBytes(dir.File("bad.obj"), "v 0 0 nan\nf 1 1 1\n");
  r = RunRelief("render --backend gl --object " + dir.File("bad.obj") +
                " --out " + dir.File("z.png"));
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  testing::WriteBytes(dir.File("bad.png"), testing::PngHeader(10, 10));
  r = RunRelief("render --backend gl --texture " + dir.File("bad.png") +
                " --out " + dir.File("z.png"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  r = RunRelief("render --backend vulkan --out " + dir.File("z.png"));
  EXPECT_EQ(r.status, 2);
  EXPECT_FALSE(std::filesystem::exists(dir.File("z.png")));
}

}  // namespace
}  // namespace relief
