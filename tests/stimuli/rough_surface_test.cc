// Height fields (relief/stimuli/rough_surface.h) and the FFT behind them.
#include "relief/stimuli/rough_surface.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "stimuli/internal/fft.h"

namespace relief::stimuli {
namespace {

using internal::Complex;

std::vector<Complex> NaiveDft(const std::vector<Complex>& x, int sign) {
  const int n = int(x.size());
  std::vector<Complex> out(n);
  for (int k = 0; k < n; ++k) {
    Complex sum = 0;
    for (int j = 0; j < n; ++j) {
      const double a = sign * 2.0 * M_PI * double((int64_t(j) * k) % n) / n;
      sum += x[j] * Complex(std::cos(a), std::sin(a));
    }
    out[k] = sum;
  }
  return out;
}

TEST(FftTest, MatchesTheDefinitionForEveryLength) {
  for (int n : {1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 17, 31, 64, 100, 128}) {
    std::vector<Complex> x(n);
    for (int j = 0; j < n; ++j) x[j] = Complex(std::sin(j * 1.3 + 0.2), j % 3);
    for (int sign : {-1, +1}) {
      std::vector<Complex> y = x;
      internal::Fft(n).Transform(y.data(), sign);
      const std::vector<Complex> ref = NaiveDft(x, sign);
      for (int k = 0; k < n; ++k) {
        EXPECT_NEAR(std::abs(y[k] - ref[k]), 0.0, 1e-9 * (1 + n)) << n;
      }
    }
  }
}

TEST(FftTest, TwoDimensionalRoundTrip) {
  const int w = 12, h = 8;
  std::vector<Complex> a(w * h);
  for (int i = 0; i < w * h; ++i) a[i] = Complex(std::cos(i * 0.7), 0.5 * i);
  std::vector<Complex> b = a;
  internal::Fft2d(&b, w, h, -1);
  // A column transform of a row transform: check one coefficient.
  Complex sum = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double ang = -2.0 * M_PI * (3.0 * x / w + 2.0 * y / h);
      sum += a[y * w + x] * Complex(std::cos(ang), std::sin(ang));
    }
  }
  EXPECT_NEAR(std::abs(b[2 * w + 3] - sum), 0.0, 1e-9);
  internal::Fft2d(&b, w, h, +1);
  for (int i = 0; i < w * h; ++i) {
    EXPECT_NEAR(std::abs(b[i] / double(w * h) - a[i]), 0.0, 1e-12);
  }
}

TEST(SurfaceParamsTest, Validation) {
  std::string why;
  SurfaceParams p;
  EXPECT_TRUE(p.IsValid(&why)) << why;
  p.size = 4;
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("size"), std::string::npos);
  p = SurfaceParams();
  p.correlation_length = 0.5;
  EXPECT_FALSE(p.IsValid(&why));
  p.correlation_length = 300;  // above size / 2
  EXPECT_FALSE(p.IsValid(&why));
  p = SurfaceParams();
  p.rms_height = 1.0;  // both given
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("exactly one"), std::string::npos);
  p.alpha = 0;  // RMS height only
  EXPECT_TRUE(p.IsValid(&why)) << why;
  p.rms_height = 0;  // neither
  EXPECT_FALSE(p.IsValid(&why));
  p.alpha = 6;
  EXPECT_FALSE(p.IsValid(&why));
  p.alpha = std::nan("");
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_EQ(HeightField::Generate(p, &why), nullptr);
}

TEST(SurfacePresetTest, DocumentedNumbers) {
  EXPECT_EQ(ParsePreset("low"), SurfacePreset::kLow);
  EXPECT_EQ(ParsePreset("high"), SurfacePreset::kHigh);
  EXPECT_FALSE(ParsePreset("medium"));
  EXPECT_EQ(PresetName(SurfacePreset::kHigh), "high");
  const SurfaceParams low = PresetSurface(SurfacePreset::kLow);
  const SurfaceParams high = PresetSurface(SurfacePreset::kHigh);
  EXPECT_EQ(low.size, 512);
  EXPECT_EQ(low.correlation_length, 12.0);
  EXPECT_EQ(low.alpha, 0.15);
  EXPECT_EQ(high.alpha, 0.40);
  EXPECT_NE(low.seed, high.seed);
}

TEST(HeightFieldTest, MeasuredAlphaIsTheRequestedOne) {
  for (double alpha : {0.15, 0.4, 1.0}) {
    SurfaceParams p;
    p.size = 64;
    p.correlation_length = 6;
    p.alpha = alpha;
    std::string error;
    const auto f = HeightField::Generate(p, &error);
    ASSERT_TRUE(f) << error;
    EXPECT_NEAR(f->statistics().alpha, alpha, 1e-12);
    // The means over the samples equal the spectral ones at any
    // supersampling (a trigonometric polynomial below Nyquist).
    for (int ss : {1, 2, 3}) {
      const SampledField s = f->Sample(ss);
      ASSERT_EQ(s.n, 64 * ss);
      double slope2 = 0, h2 = 0, h1 = 0;
      for (size_t i = 0; i < s.h.size(); ++i) {
        slope2 += s.gx[i] * s.gx[i] + s.gy[i] * s.gy[i];
        h2 += s.h[i] * s.h[i];
        h1 += s.h[i];
      }
      const double count = double(s.h.size());
      EXPECT_NEAR(std::sqrt(slope2 / count), alpha, 1e-9 * alpha) << ss;
      EXPECT_NEAR(std::sqrt(h2 / count), f->statistics().rms_height, 1e-9)
          << ss;
      EXPECT_NEAR(h1 / count, 0.0, 1e-9);
    }
  }
  SurfaceParams p;
  p.size = 64;
  p.correlation_length = 6;
  p.alpha = 0;
  p.rms_height = 2.5;
  std::string error;
  const auto f = HeightField::Generate(p, &error);
  ASSERT_TRUE(f) << error;
  EXPECT_NEAR(f->statistics().rms_height, 2.5, 1e-12);
}

TEST(HeightFieldTest, GaussianCorrelationAndTheoreticalRoughness) {
  // C(l) / C(0) = exp(-1) and alpha = 2 sigma / l for the process; one
  // realisation of 512^2 texels (about 1800 correlation areas) is within a
  // few percent.
  SurfaceParams p = PresetSurface(SurfacePreset::kHigh);
  std::string error;
  const auto f = HeightField::Generate(p, &error);
  ASSERT_TRUE(f) << error;
  const SampledField s = f->Sample(1);
  const int n = s.n, lag = 12;
  double c0 = 0, cx = 0, cy = 0;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const double h = s.h[size_t(y) * n + x];
      c0 += h * h;
      cx += h * s.h[size_t(y) * n + (x + lag) % n];
      cy += h * s.h[size_t((y + lag) % n) * n + x];
    }
  }
  EXPECT_NEAR(cx / c0, std::exp(-1.0), 0.06);
  EXPECT_NEAR(cy / c0, std::exp(-1.0), 0.06);
  const SurfaceStatistics& st = f->statistics();
  EXPECT_NEAR(st.rms_height, 0.4 * 12 / 2, 0.15 * 2.4);
  EXPECT_NEAR(st.rms_slope_x, 0.4 / std::sqrt(2.0), 0.02);
  EXPECT_NEAR(st.rms_slope_y, 0.4 / std::sqrt(2.0), 0.02);
  EXPECT_NEAR(f->RmsSlopeAlong(0), st.rms_slope_x, 1e-12);
  EXPECT_NEAR(f->RmsSlopeAlong(90), st.rms_slope_y, 1e-12);
  EXPECT_NEAR(f->RmsSlopeAlong(180), st.rms_slope_x, 1e-12);
  const double diag = f->RmsSlopeAlong(45);
  EXPECT_NEAR(diag * diag,
              0.5 * (st.rms_slope_x * st.rms_slope_x +
                     st.rms_slope_y * st.rms_slope_y) +
                  st.mean_slope_xy,
              1e-12);
  EXPECT_LE(st.min_height, -2.0 * st.rms_height);
  EXPECT_GE(st.max_height, 2.0 * st.rms_height);
}

TEST(HeightFieldTest, DeterministicInTheSeed) {
  SurfaceParams p;
  p.size = 32;
  p.correlation_length = 4;
  std::string error;
  const auto a = HeightField::Generate(p, &error);
  const auto b = HeightField::Generate(p, &error);
  EXPECT_EQ(a->Sample(2).h, b->Sample(2).h);
  p.seed = 99;
  const auto c = HeightField::Generate(p, &error);
  EXPECT_NE(a->Sample(1).h, c->Sample(1).h);
}

TEST(HeightFieldTest, SupersamplesLieOnTheSameSurface) {
  SurfaceParams p;
  p.size = 40;  // not a power of two: Bluestein
  p.correlation_length = 5;
  p.alpha = 0.4;
  std::string error;
  const auto f = HeightField::Generate(p, &error);
  ASSERT_TRUE(f) << error;
  const SampledField s1 = f->Sample(1);
  // Sample i of supersample 3 lies at i/3 - 1/3: every third one (i = 3k +
  // 1) is texel k.
  const SampledField s3 = f->Sample(3);
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 40; ++x) {
      const size_t i1 = size_t(y) * 40 + x;
      const size_t i3 = size_t(3 * y + 1) * 120 + (3 * x + 1);
      ASSERT_NEAR(s3.h[i3], s1.h[i1], 1e-9);
      ASSERT_NEAR(s3.gx[i3], s1.gx[i1], 1e-9);
      ASSERT_NEAR(s3.gy[i3], s1.gy[i1], 1e-9);
    }
  }
  // The gradients are those of the heights: central differences on a fine
  // sampling, x to the right, y up (against the rows).
  const SampledField s4 = f->Sample(4);
  const int n = s4.n;
  double err_x = 0, err_y = 0, norm = 0;
  for (int y = 1; y < n - 1; ++y) {
    for (int x = 1; x < n - 1; ++x) {
      const size_t i = size_t(y) * n + x;
      const double dx = (s4.h[i + 1] - s4.h[i - 1]) / (2 * s4.spacing);
      const double dy = -(s4.h[i + n] - s4.h[i - n]) / (2 * s4.spacing);
      err_x = std::max(err_x, std::abs(dx - s4.gx[i]));
      err_y = std::max(err_y, std::abs(dy - s4.gy[i]));
      norm = std::max(norm, std::abs(s4.gx[i]));
    }
  }
  EXPECT_LT(err_x, 0.02 * norm);
  EXPECT_LT(err_y, 0.02 * norm);
  EXPECT_NEAR(s1.min_height, f->statistics().min_height, 0);
}

TEST(CosSinDegreesTest, ExactAtQuarterTurns) {
  double c, s;
  CosSinDegrees(90, &c, &s);
  EXPECT_EQ(c, 0.0);
  EXPECT_EQ(s, 1.0);
  CosSinDegrees(-90, &c, &s);
  EXPECT_EQ(c, 0.0);
  EXPECT_EQ(s, -1.0);
  CosSinDegrees(540, &c, &s);
  EXPECT_EQ(c, -1.0);
  EXPECT_EQ(s, 0.0);
  CosSinDegrees(30, &c, &s);
  EXPECT_NEAR(s, 0.5, 1e-15);
}

}  // namespace
}  // namespace relief::stimuli
