// Mip chains built on the CPU: every level the exact area average of the
// base texels it covers, for even and odd sizes. No GL.
#include "stimuli/gl/internal/mipmap.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>

namespace relief::stimuli::gl::internal {
namespace {

// The average of `base` over the region [x0, x1) x [y0, y1) (fractional
// bounds), by brute force.
double AreaAverage(const std::vector<float>& base, int w, int c, int channel,
                   double x0, double x1, double y0, double y1) {
  double sum = 0, area = 0;
  for (int y = int(y0); y < int(std::ceil(y1)); ++y) {
    const double hy = std::min(y1, y + 1.0) - std::max(y0, double(y));
    for (int x = int(x0); x < int(std::ceil(x1)); ++x) {
      const double hx = std::min(x1, x + 1.0) - std::max(x0, double(x));
      sum += hx * hy * base[(size_t(y) * w + x) * c + channel];
      area += hx * hy;
    }
  }
  return sum / area;
}

TEST(MipChainTest, LevelsAreAreaAverages) {
  for (auto [w, h, c] : {std::tuple{8, 4, 1}, std::tuple{7, 5, 2},
                         std::tuple{13, 1, 3}, std::tuple{1, 9, 1}}) {
    std::mt19937 rng(w * 100 + h);
    std::uniform_real_distribution<float> u(-1, 1);
    std::vector<float> base(size_t(w) * h * c);
    for (float& v : base) v = u(rng);
    const std::vector<MipLevel> chain = BuildMipChain(w, h, c, base.data());
    int lw = w, lh = h;
    for (const MipLevel& level : chain) {
      lw = std::max(1, lw / 2);
      lh = std::max(1, lh / 2);
      ASSERT_EQ(level.width, lw);
      ASSERT_EQ(level.height, lh);
      ASSERT_EQ(level.data.size(), size_t(lw) * lh * c);
      for (int y = 0; y < lh; ++y) {
        for (int x = 0; x < lw; ++x) {
          for (int ch = 0; ch < c; ++ch) {
            const double expected = AreaAverage(
                base, w, c, ch, double(x) * w / lw, double(x + 1) * w / lw,
                double(y) * h / lh, double(y + 1) * h / lh);
            EXPECT_NEAR(level.data[(size_t(y) * lw + x) * c + ch], expected,
                        1e-6)
                << w << "x" << h << " level " << lw << "x" << lh;
          }
        }
      }
    }
    EXPECT_EQ(chain.back().width, 1);
    EXPECT_EQ(chain.back().height, 1);
  }
  EXPECT_TRUE(BuildMipChain(1, 1, 1, std::vector<float>{0.5f}.data()).empty());
}

}  // namespace
}  // namespace relief::stimuli::gl::internal
