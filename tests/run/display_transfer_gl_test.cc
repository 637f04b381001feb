// The display transfer on the GPU against the CPU: every 8-bit level
// through the runner's display program (app/display_program.h, the shared
// source stimuli/include/relief/stimuli/display_transfer.inc in float GLSL) and
// through DisplayTransfer (the same source in double C++), for gamma,
// calibration tables and each dither depth, at every 4 x 4 dither phase; plus
// the raw marker levels and the stripe pattern. Offscreen (EGL, llvmpipe here).
#include <epoxy/gl.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "app/display_program.h"
#include "app/presentation.h"
#include "relief/stimuli_gl/context.h"
#include "relief/stimuli_gl/gl_objects.h"

namespace relief::app {
namespace {

namespace gl = stimuli::gl;

// Each level gets a 4 x 4 block: every dither phase.
constexpr int kW = 256 * 4, kH = 4;

class DisplayTransferGlTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string why;
    context_ = gl::OffscreenContext::Create({}, &why).release();
    ASSERT_NE(context_, nullptr) << "no OpenGL 3.3 context: " << why;
  }
  static void TearDownTestSuite() {
    delete context_;
    context_ = nullptr;
  }

  void SetUp() override {
    ASSERT_NE(context_, nullptr);
    fbo_ = gl::MakeFramebuffer();
    color_ = gl::MakeRenderbuffer();
    glBindRenderbuffer(GL_RENDERBUFFER, color_.get());
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, kW, kH);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_.get());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0,
                              GL_RENDERBUFFER, color_.get());
    ASSERT_EQ(glCheckFramebufferStatus(GL_FRAMEBUFFER),
              GLenum(GL_FRAMEBUFFER_COMPLETE));
    // Level x / 4 / 255 at column x, every row.
    std::vector<float> levels(size_t(kW) * kH);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        levels[size_t(y) * kW + x] = float((x / 4) / 255.0);
      }
    }
    texture_ = gl::MakeTexture();
    glBindTexture(GL_TEXTURE_2D, texture_.get());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R32F, kW, kH, 0, GL_RED, GL_FLOAT,
                 levels.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glBindTexture(GL_TEXTURE_2D, 0);
  }

  // The red channel of every pixel, rows from the top (as the program's
  // pixel coordinates).
  std::vector<int> Read() const {
    std::vector<unsigned char> rgba(size_t(kW) * kH * 4);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_.get());
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, kW, kH, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    std::vector<int> red(size_t(kW) * kH);
    for (int row = 0; row < kH; ++row) {
      for (int x = 0; x < kW; ++x) {
        red[size_t(kH - 1 - row) * kW + x] = rgba[(size_t(row) * kW + x) * 4];
      }
    }
    return red;
  }

  struct Sweep {
    int max_diff = 0;
    int mismatches = 0;
  };

  // Every level through the program (as an image and as constant fills)
  // against DisplayTransfer::Quantize(Map(level / 255), x, y).
  Sweep Run(const DisplayTransfer& t, const std::string& name) {
    Result<DisplayProgram> program = DisplayProgram::Create(t);
    EXPECT_TRUE(program.ok()) << program.status().message();
    if (!program.ok()) return {};
    Sweep sweep;
    for (int pass = 0; pass < 2; ++pass) {
      glBindFramebuffer(GL_FRAMEBUFFER, fbo_.get());
      program->Begin(kW, kH);
      if (pass == 0) {
        program->Image({0, 0, float(kW), float(kH)}, texture_.get(), true);
      } else {
        for (int level = 0; level < 256; ++level) {
          program->Fill({float(level * 4), 0, 4, float(kH)}, level / 255.0);
        }
      }
      program->End();
      const std::vector<int> got = Read();
      for (int y = 0; y < kH; ++y) {
        for (int x = 0; x < kW; ++x) {
          const int want = t.Quantize(t.Map((x / 4) / 255.0), x, y);
          const int diff = std::abs(got[size_t(y) * kW + x] - want);
          if (diff > 0) ++sweep.mismatches;
          if (diff > sweep.max_diff) {
            sweep.max_diff = diff;
            ADD_FAILURE_AT(__FILE__, __LINE__)
                << name << (pass == 0 ? " image" : " fill") << ": level "
                << x / 4 << " at (" << x << ", " << y << "): GL "
                << got[size_t(y) * kW + x] << ", CPU " << want;
          }
        }
      }
    }
    std::printf("%-44s max |GL - CPU| = %d/255, %d of %d pixels differ\n",
                name.c_str(), sweep.max_diff, sweep.mismatches, 2 * kW * kH);
    EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
    return sweep;
  }

  static gl::OffscreenContext* context_;
  gl::GlFramebuffer fbo_;
  gl::GlRenderbuffer color_;
  gl::GlTexture texture_;
};

gl::OffscreenContext* DisplayTransferGlTest::context_ = nullptr;

// A CRT-like table with 9 points, and one of 256 (every level, as a
// photometer sweep gives), whose black is not 0.
std::vector<std::pair<int, double>> NinePoints() {
  return {{0, 0.4},    {32, 1.1},   {64, 4.2},   {96, 10.3},  {128, 20.1},
          {160, 34.6}, {192, 54.0}, {224, 79.5}, {255, 110.0}};
}
std::vector<std::pair<int, double>> EveryLevel() {
  std::vector<std::pair<int, double>> t;
  for (int d = 0; d < 256; ++d) {
    t.emplace_back(d, 0.3 + 150.0 * std::pow(d / 255.0, 2.4));
  }
  return t;
}

// The GPU's float may round a level whose exact value sits on a rounding
// edge the other way than the CPU's double: at most one 8-bit step, on
// few pixels. Anything more is a difference in the formulas.
TEST_F(DisplayTransferGlTest, GammaEveryLevel) {
  for (double gamma : {1.0, 1.8, 2.2, 2.6}) {
    const Sweep s =
        Run(DisplayTransfer::Gamma(gamma), "gamma " + std::to_string(gamma));
    EXPECT_LE(s.max_diff, 1);
    EXPECT_LE(s.mismatches, 2 * kW * kH / 100);
  }
  const Sweep identity = Run(DisplayTransfer::Identity(), "identity");
  EXPECT_EQ(identity.max_diff, 0);
}

TEST_F(DisplayTransferGlTest, CalibrationTablesEveryLevel) {
  for (const auto& [name, table] :
       {std::make_pair(std::string("calibration, 9 points"), NinePoints()),
        std::make_pair(std::string("calibration, 256 points"), EveryLevel())}) {
    const DisplayTransfer t = DisplayTransfer::Calibration(table);
    ASSERT_EQ(t.kind(), DisplayTransfer::Kind::kCalibration);
    const Sweep s = Run(t, name);
    EXPECT_LE(s.max_diff, 1);
    EXPECT_LE(s.mismatches, 2 * kW * kH / 100);
  }
}

TEST_F(DisplayTransferGlTest, EveryDitherDepthEveryLevel) {
  for (int bits = 9; bits <= 16; ++bits) {
    DisplayTransfer g = DisplayTransfer::Gamma(2.2);
    g.WithDither(bits);
    Sweep s = Run(g, "gamma 2.2, dithering to " + std::to_string(bits));
    EXPECT_LE(s.max_diff, 1);
    EXPECT_LE(s.mismatches, 2 * kW * kH / 100);
    DisplayTransfer c = DisplayTransfer::Calibration(NinePoints());
    c.WithDither(bits);
    s = Run(c, "calibration, dithering to " + std::to_string(bits));
    EXPECT_LE(s.max_diff, 1);
    EXPECT_LE(s.mismatches, 2 * kW * kH / 100);
  }
}

TEST_F(DisplayTransferGlTest, MarkerLevelsAndStripesAreExact) {
  DisplayTransfer t = DisplayTransfer::Gamma(2.2);
  t.WithDither(12);
  Result<DisplayProgram> program = DisplayProgram::Create(t);
  ASSERT_TRUE(program.ok()) << program.status().message();
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_.get());
  program->Begin(kW, kH);
  for (int level = 0; level < 256; ++level) {
    program->FillLevel({float(level * 4), 0, 4, float(kH)}, level);
  }
  program->End();
  std::vector<int> got = Read();
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      ASSERT_EQ(got[size_t(y) * kW + x], x / 4) << x << "," << y;
    }
  }
  // Stripes: 1 row of 4 white from the rectangle's top, through the
  // transfer (white 255, black 0 at every dither phase).
  program->Begin(kW, kH);
  program->Stripes({0, 0, float(kW), float(kH)}, 4, 1);
  program->End();
  got = Read();
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      ASSERT_EQ(got[size_t(y) * kW + x], y == 0 ? 255 : 0) << x << "," << y;
    }
  }
}

TEST(DisplayProgramSourceTest, TheSharedSourceIsEmbeddedVerbatim) {
  const std::string source = DisplayProgram::FragmentSource();
  EXPECT_EQ(source.rfind("#version 330 core\n", 0), 0u);
  EXPECT_NE(source.find("RELIEF_FLOAT ReliefDisplayMap(RELIEF_FLOAT linear)"),
            std::string::npos);
  EXPECT_NE(source.find("RELIEF_STORAGE ReliefTransferParams relief_transfer;"),
            std::string::npos);
}

}  // namespace
}  // namespace relief::app
