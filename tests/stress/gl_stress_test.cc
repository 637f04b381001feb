// The GL side of the numerical stress tests (docs/PERFORMANCE.md
// "Targets", numerical stability): the OpenGL renderer (relief::stimuli_gl)
// against the CPU renderer on the plane contract (pixel = texel, theta exact),
// over the cases of stress_cases.h: the special float texels and the special
// colours with every StressParams() (every mode; 2.5d with every fiducial,
// s and profile) at every EdgeThetasDeg() angle; every 8-bit level with
// every StressParams() over the whole sweep of StressThetasDeg(); every
// 16-bit level with the parameters and angles of the CPU's 16-bit case
// (Stress16BitParams(), Stress16BitThetasDeg()). Every pixel and channel:
// the GL value finite and in [0, 1], and within 1/255 of the CPU's
// (unquantised, hence also in 8-bit files); both renderers cover every
// pixel and give the same warnings.
//
// The context is the GL tests' (tests/gl/gl_test_util.h): EGL surfaceless
// or a hidden GLFW window, Mesa's llvmpipe without a GPU. No context is a
// failure, not a skip.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "relief/stimuli/renderer.h"
#include "relief/stimuli_gl/renderer.h"
#include "tests/gl/gl_test_util.h"
#include "tests/stress/stress_cases.h"

namespace relief::stress {
namespace {

constexpr double kTolerance = 1.0 / 255;

// The worst GL-against-CPU difference of one test and its first failures.
struct Comparison {
  int64_t compared = 0;
  int64_t failures = 0;
  double worst = 0;  // max |gl - cpu|, gray value
  std::string worst_where;

  void Report(const std::string& name) const {
    std::printf("%s: %lld values, worst |GL - CPU| %.3g/255 at %s\n",
                name.c_str(), static_cast<long long>(compared), 255 * worst,
                worst_where.empty() ? "-" : worst_where.c_str());
    EXPECT_GT(compared, 0);
    EXPECT_EQ(failures, 0) << name << ": " << failures << " of " << compared
                           << " values outside [0, 1] or 1/255 from the CPU";
  }
};

std::string Where(const TexturePtr& texture, const ShadingParams& params,
                  double theta_deg, size_t texel, int channel) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "texel %zu channel %d, theta %.17g", texel,
                channel, theta_deg);
  return texture->name() + " " + buf + ", " + Describe(params);
}

// Renders the plane contract of `texture` with both renderers for every
// parameter set and angle and compares every pixel.
void CompareWithCpu(const TexturePtr& texture,
                    const std::vector<ShadingParams>& all_params,
                    const std::vector<double>& thetas, Comparison* out) {
  ASSERT_TRUE(texture);
  std::string error;
  stimuli::gl::GlRenderer* gl = relief::testing::SharedGlRenderer(&error);
  ASSERT_NE(gl, nullptr) << "no OpenGL 3.3 context: " << error;
  stimuli::Renderer cpu;
  stimuli::RenderResult c, g;
  for (const ShadingParams& params : all_params) {
    for (double theta_deg : thetas) {
      stimuli::RenderOptions o;
      o.scene.theta_deg = theta_deg;
      o.shading = params;
      o.threads = 1;
      ASSERT_TRUE(o.scene.IsPlaneContract());
      ASSERT_TRUE(cpu.Render(texture, o, &c, &error)) << error;
      ASSERT_TRUE(gl->Render(texture, o, {}, &g, &error)) << error;
      ASSERT_EQ(g.width, c.width);
      ASSERT_EQ(g.height, c.height);
      ASSERT_EQ(g.channels, c.channels);
      ASSERT_EQ(g.pixels.size(), c.pixels.size());
      ASSERT_EQ(c.width, texture->width());
      ASSERT_EQ(c.height, texture->height());
      EXPECT_EQ(g.warnings, c.warnings) << Describe(params);
      const int nch = c.channels;
      for (size_t i = 0; i < g.mask().size(); ++i) {
        if (!g.mask()[i] || !c.mask()[i]) {
          ++out->failures;
          ADD_FAILURE() << "not covered: "
                        << Where(texture, params, theta_deg, i, 0);
          continue;
        }
        for (int ch = 0; ch < nch; ++ch) {
          const float got = g.pixels[i * nch + ch];
          const float want = c.pixels[i * nch + ch];
          ++out->compared;
          const bool ok = std::isfinite(got) && got >= 0.0f && got <= 1.0f &&
                          std::abs(double(got) - double(want)) <= kTolerance;
          const double diff = std::isfinite(got)
                                  ? std::abs(double(got) - double(want))
                                  : HUGE_VAL;
          if (diff > out->worst || out->worst_where.empty()) {
            out->worst = diff;
            out->worst_where = Where(texture, params, theta_deg, i, ch);
          }
          if (!ok && ++out->failures <= 10) {
            ADD_FAILURE() << "GL " << got << ", CPU " << want << " at "
                          << Where(texture, params, theta_deg, i, ch);
          }
        }
      }
    }
  }
}

TEST(GlStressTest, Every8BitLevelOverTheSweep) {
  Comparison cmp;
  CompareWithCpu(AllLevels(8), StressParams(), StressThetasDeg(), &cmp);
  cmp.Report("every 8-bit level");
}

// Every 16-bit level: the parameters and angles of the CPU's 16-bit case
// (the whole product would take 16 s on llvmpipe).
TEST(GlStressTest, Every16BitLevel) {
  Comparison cmp;
  CompareWithCpu(AllLevels(16), Stress16BitParams(), Stress16BitThetasDeg(),
                 &cmp);
  cmp.Report("every 16-bit level");
}

TEST(GlStressTest, FloatSpecials) {
  Comparison cmp;
  CompareWithCpu(FloatSpecials(), StressParams(), EdgeThetasDeg(), &cmp);
  cmp.Report("float specials");
}

TEST(GlStressTest, ColourSpecials) {
  Comparison cmp;
  CompareWithCpu(ColorSpecials(), StressParams(), EdgeThetasDeg(), &cmp);
  cmp.Report("colour specials");
}

// The test above must be able to fail: a GL render of another angle is
// more than 1/255 from the CPU's somewhere.
TEST(GlStressTest, TheComparisonSeesADifferentAngle) {
  std::string error;
  stimuli::gl::GlRenderer* gl = relief::testing::SharedGlRenderer(&error);
  ASSERT_NE(gl, nullptr) << "no OpenGL 3.3 context: " << error;
  const TexturePtr texture = AllLevels(8);
  stimuli::RenderOptions o;
  o.scene.theta_deg = 40;
  o.shading.mode = Mode::kDiffuse;
  stimuli::Renderer cpu;
  stimuli::RenderResult c, g;
  ASSERT_TRUE(cpu.Render(texture, o, &c, &error)) << error;
  o.scene.theta_deg = 42.5;
  ASSERT_TRUE(gl->Render(texture, o, {}, &g, &error)) << error;
  double worst = 0;
  for (size_t i = 0; i < c.pixels.size(); ++i) {
    worst = std::max(worst, std::abs(double(g.pixels[i]) - c.pixels[i]));
  }
  EXPECT_GT(worst, kTolerance);
}

}  // namespace
}  // namespace relief::stress
