// PlaneStatistics (relief/stimuli/calibration.h): the same numbers as the
// statistics of the per-texel values, and as the renderer's plane images.
#include "relief/stimuli/calibration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "relief/stimuli/random_field.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/statistics.h"

namespace relief::stimuli {
namespace {

TexturePtr RandomTexture(bool eight_bit) {
  std::vector<double> v(40 * 30);
  SplitMix64 rng(11);
  for (double& x : v) {
    x = std::clamp(0.5 + 0.15 * rng.Normal(), 0.0, 1.0);
    if (eight_bit) x = std::round(x * 255) / 255;
  }
  std::string error;
  return Texture::FromGray(
      "t", 40, 30, v, eight_bit ? SampleFormat::kUInt8 : SampleFormat::kFloat,
      &error);
}

TEST(PlaneStatisticsTest, EqualsTheStatisticsOfTheTexelValues) {
  for (bool eight_bit : {true, false}) {
    const TexturePtr t = RandomTexture(eight_bit);
    const PlaneStatistics ps(t);
    if (eight_bit) {
      EXPECT_LE(ps.groups(), 256u);
    }
    for (Mode mode : {Mode::kDiffuse, Mode::k25D, Mode::kBlackshot}) {
      for (Profile profile : {Profile::kPaper, Profile::kSmooth}) {
        for (double theta : {0.0, 10.0, 45.0, 80.0, 89.0}) {
          ShadingParams params;
          params.mode = mode;
          params.profile = profile;
          params.s = 0.2;
          std::vector<double> values;
          for (double x : t->gray()) {
            values.push_back(ShadeDirect(*t, params, x, theta * M_PI / 180));
          }
          const ImageStatistics ref = ComputeStatistics(values, {}, {});
          const PlanePoint p = ps.At(params, theta);
          EXPECT_EQ(p.p5, ref.p5);
          EXPECT_EQ(p.p50, ref.p50);
          EXPECT_EQ(p.p95, ref.p95);
          EXPECT_EQ(p.contrast, ref.contrast);
        }
      }
    }
  }
}

TEST(PlaneStatisticsTest, AgreesWithThePlaneRender) {
  const TexturePtr t = RandomTexture(true);
  const PlaneStatistics ps(t);
  Renderer renderer;
  for (double theta : {20.0, 60.0, 80.0}) {
    RenderOptions o;
    o.scene.theta_deg = theta;
    o.shading.mode = Mode::k25D;
    o.shading.s = 0.09;
    RenderResult r;
    std::string error;
    ASSERT_TRUE(renderer.Render(t, o, &r, &error)) << error;
    const ImageStatistics st = ComputeStatistics(r.Gray(), r.mask(), {});
    const PlanePoint p = ps.At(o.shading, theta);
    // The renderer reads A and B as binary16 (within 0.1/255 of the double
    // values, docs/STIMULI.md); the plane statistics are exact.
    EXPECT_NEAR(*p.p50, *st.p50, 0.1 / 255);
    EXPECT_NEAR(*p.contrast, *st.contrast, 1e-3 * *st.contrast);
  }
}

TEST(PlaneStatisticsTest, UndefinedContrastAtTheTerminator) {
  const PlaneStatistics ps(RandomTexture(true));
  ShadingParams params;
  params.mode = Mode::kDiffuse;
  const PlanePoint p = ps.At(params, 95.0);  // beyond the terminator
  EXPECT_EQ(*p.p50, 0.0);
  EXPECT_FALSE(p.contrast);
}

}  // namespace
}  // namespace relief::stimuli
