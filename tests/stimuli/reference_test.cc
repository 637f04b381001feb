// The physical reference (relief/stimuli/reference.h): the fast shadow test
// against the brute-force march, bit for bit; the bound itself; the light's
// conventions; Smith's prediction; the built-in textures.
#include "relief/stimuli/reference.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "relief/stimuli/random_field.h"
#include "relief/stimuli/shading.h"
#include "stimuli/internal/shadow.h"

namespace relief::stimuli {
namespace {

std::shared_ptr<const HeightField> Field(SurfacePreset preset, int size,
                                         uint64_t seed = 0) {
  SurfaceParams p = PresetSurface(preset);
  p.size = size;
  if (seed) p.seed = seed;
  std::string error;
  auto f = HeightField::Generate(p, &error);
  EXPECT_TRUE(f) << error;
  return f;
}

TEST(ReferenceOptionsTest, Validation) {
  std::string why;
  ReferenceOptions o;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.theta_deg = 89.6;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("theta"), std::string::npos);
  o = ReferenceOptions();
  o.supersample = 9;
  EXPECT_FALSE(o.IsValid(&why));
  o = ReferenceOptions();
  o.albedo = 0;
  EXPECT_FALSE(o.IsValid(&why));
  o = ReferenceOptions();
  o.exposure = -1;
  EXPECT_FALSE(o.IsValid(&why));
  o = ReferenceOptions();
  o.ambient = std::nan("");
  EXPECT_FALSE(o.IsValid(&why));
  o = ReferenceOptions();
  o.hemisphere_rays = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(ParseShadowMethod("fast"), ShadowMethod::kFast);
  EXPECT_EQ(ParseShadowMethod("brute"), ShadowMethod::kBrute);
  EXPECT_FALSE(ParseShadowMethod("exact"));
  ReferenceRenderer r(Field(SurfacePreset::kLow, 32));
  ReferenceResult result;
  o.hemisphere_rays = 0;
  EXPECT_FALSE(r.Render(o, &result, &why));
}

// The heart of the issue: identical shadow decisions and images.
void ExpectIdentical(ReferenceRenderer& r, ReferenceOptions o,
                     int64_t* cleared) {
  ReferenceResult fast, brute;
  std::string error;
  o.shadows = ShadowMethod::kFast;
  ASSERT_TRUE(r.Render(o, &fast, &error)) << error;
  o.shadows = ShadowMethod::kBrute;
  ASSERT_TRUE(r.Render(o, &brute, &error)) << error;
  ASSERT_EQ(fast.shadow, brute.shadow) << "theta " << o.theta_deg << " phi "
                                       << o.phi_deg << " ss " << o.supersample;
  ASSERT_EQ(fast.pixels, brute.pixels);
  EXPECT_EQ(fast.cast, brute.cast);
  EXPECT_EQ(fast.attached, brute.attached);
  EXPECT_EQ(brute.bound_cleared, 0);
  EXPECT_LE(fast.march_steps, brute.march_steps);
  *cleared += fast.bound_cleared;
}

TEST(ReferenceShadowsTest, FastEqualsBruteBitForBit) {
  for (SurfacePreset preset : {SurfacePreset::kLow, SurfacePreset::kHigh}) {
    ReferenceRenderer r(Field(preset, 48));
    for (int ss : {1, 2}) {
      int64_t cleared = 0;
      for (double theta : {0.0, 5.0, 30.0, 55.0, 70.0, 80.0, 85.0, 88.0}) {
        for (double phi : {0.0, 17.0, 45.0, 90.0, 123.4, 180.0, 200.0, 270.0,
                           -33.0, 315.0}) {
          ReferenceOptions o;
          o.theta_deg = theta;
          o.phi_deg = phi;
          o.supersample = ss;
          ExpectIdentical(r, o, &cleared);
          if (HasFatalFailure()) return;
        }
      }
      EXPECT_GT(cleared, 0);  // the bound did skip work
    }
  }
}

TEST(ReferenceShadowsTest, FastEqualsBruteWithSkyAndBounce) {
  ReferenceRenderer r(Field(SurfacePreset::kHigh, 32));
  int64_t cleared = 0;
  for (double phi : {0.0, 60.0}) {
    ReferenceOptions o;
    o.theta_deg = 75;
    o.phi_deg = phi;
    o.ambient = 0.2;
    o.interreflection = true;
    o.hemisphere_rays = 8;
    ExpectIdentical(r, o, &cleared);
  }
}

TEST(ReferenceShadowsTest, LargerFieldsAndEveryPath) {
  // Off-axis azimuths use the banded bound only where the march is long;
  // the axis along the rows is fused, the axis along the columns is not.
  ReferenceRenderer r(Field(SurfacePreset::kHigh, 128, 5));
  for (double phi : {0.0, 90.0, 270.0, 10.0, 250.0}) {
    int64_t cleared = 0;
    ReferenceOptions o;
    o.theta_deg = 82;
    o.phi_deg = phi;
    o.supersample = 1;
    ExpectIdentical(r, o, &cleared);
    EXPECT_GT(cleared, 0) << phi;
  }
}

// The bound on its own: wherever it clears a level, no step of the march
// from that level's J on is blocked. White noise (the worst case for any
// bound) and a Gaussian field, many directions.
TEST(ShadowBoundTest, NeverClearsABlockedStep) {
  const int n = 40;
  std::vector<float> noise(n * n);
  SplitMix64 rng(3);
  for (float& v : noise) v = float(3.0 * rng.Normal());
  const auto field = Field(SurfacePreset::kHigh, n);
  const SampledField s = field->Sample(1);
  const std::vector<float> smooth(s.h.begin(), s.h.end());
  for (const std::vector<float>* h :
       {static_cast<const std::vector<float>*>(&noise), &smooth}) {
    std::vector<float> ht(n * n);
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < n; ++c) ht[c * n + r] = (*h)[r * n + c];
    }
    const double lo = *std::min_element(h->begin(), h->end());
    const double hi = *std::max_element(h->begin(), h->end());
    int64_t levels_checked = 0;
    for (double phi = -180; phi < 180; phi += 13.7) {
      for (double cot : {0.05, 0.3, 1.5}) {
        internal::MarchView v = internal::MakeView(
            h->data(), ht.data(), n, 1.0, std::cos(phi * M_PI / 180),
            std::sin(phi * M_PI / 180), cot);
        const double margin =
            internal::BoundMargin(lo, hi, (hi - lo) / v.rise + 2);
        internal::SweepResult sweep;
        internal::SweepBounds(v, lo, hi, margin, &sweep);
        for (int row = 0; row < n; ++row) {
          for (int col = 0; col < n; ++col) {
            const size_t i = size_t(row) * n + col;
            int c0, r0;
            internal::ToView(v, col, row, &c0, &r0);
            int64_t hit = 0, steps = 0;
            const bool blocked =
                internal::March(v, c0, r0, (*h)[i], 1, INT64_MAX, hi + margin,
                                &hit,
                                &steps) == internal::MarchOutcome::kBlocked;
            const uint8_t lv = sweep.level[i];
            if (lv != internal::kNoBound) {
              ASSERT_TRUE(!blocked || hit < internal::kBoundJ[lv])
                  << "phi " << phi << " cot " << cot << " at " << col << ","
                  << row;
              ++levels_checked;
            } else if (sweep.hint[i] >= 1) {
              EXPECT_LT(sweep.hint[i], int64_t(4) * n + 64);
            }
          }
        }
      }
    }
    EXPECT_GT(levels_checked, 1000);
  }
}

TEST(ShadowMarchTest, AWallCastsTheShadowGeometryPredicts) {
  // Flat ground (0) with a wall of height 4 on column 20; light from +x.
  const int n = 64;
  std::vector<float> h(n * n, 0.0f), ht(n * n, 0.0f);
  for (int r = 0; r < n; ++r) h[r * n + 20] = ht[20 * n + r] = 4.0f;
  for (double theta : {45.0, 70.0}) {
    const double cot = 1.0 / std::tan(theta * M_PI / 180);
    const internal::MarchView v =
        internal::MakeView(h.data(), ht.data(), n, 1.0, 1.0, 0.0, cot);
    for (int col = 0; col < 20; ++col) {
      int c0, r0;
      internal::ToView(v, col, 7, &c0, &r0);
      int64_t hit = 0, steps = 0;
      const bool blocked =
          internal::March(v, c0, r0, 0.0, 1, INT64_MAX, 4.0 + 1e-9, &hit,
                          &steps) == internal::MarchOutcome::kBlocked;
      // Blocked where the wall top is above the ray: (20 - col) cot < 4.
      EXPECT_EQ(blocked, (20 - col) * cot < 4.0) << theta << " " << col;
      if (blocked) {
        EXPECT_EQ(hit, 20 - col);
      }
    }
  }
}

TEST(ReferenceRenderTest, LightComesFromItsAzimuth) {
  // Facets tilted toward the light are brighter: at one sample per pixel
  // the pixel correlates with the slope down toward the light.
  const auto field = Field(SurfacePreset::kHigh, 64);
  const SampledField s = field->Sample(1);
  ReferenceRenderer r(field);
  for (double phi : {0.0, 90.0, 180.0, 270.0}) {
    ReferenceOptions o;
    o.theta_deg = 45;
    o.phi_deg = phi;
    o.supersample = 1;
    ReferenceResult res;
    std::string error;
    ASSERT_TRUE(r.Render(o, &res, &error)) << error;
    double c, sn;
    CosSinDegrees(phi, &c, &sn);
    double corr = 0;
    for (size_t i = 0; i < res.pixels.size(); ++i) {
      corr += res.pixels[i] * -(s.gx[i] * c + s.gy[i] * sn);
    }
    EXPECT_GT(corr, 0) << phi;
  }
}

TEST(ReferenceRenderTest, ValuesExposureAndSupersampling) {
  ReferenceRenderer r(Field(SurfacePreset::kLow, 32));
  std::string error;
  ReferenceOptions o;
  o.theta_deg = 0;
  o.supersample = 1;
  ReferenceResult res;
  ASSERT_TRUE(r.Render(o, &res, &error)) << error;
  const SampledField s = r.field().Sample(1);
  for (size_t i = 0; i < res.pixels.size(); ++i) {
    const double nz =
        1.0 / std::sqrt(1 + s.gx[i] * s.gx[i] + s.gy[i] * s.gy[i]);
    ASSERT_NEAR(res.pixels[i], 0.8 * nz, 1e-6);  // albedo * n.l, no shadow
  }
  EXPECT_EQ(res.attached + res.cast, 0);
  // Exposure scales, and clips at 1.
  o.exposure = 2.0;
  ReferenceResult bright;
  ASSERT_TRUE(r.Render(o, &bright, &error));
  EXPECT_EQ(bright.clipped, int64_t(bright.pixels.size()));
  o.exposure = 1.0;
  // A pixel of supersample 2 is the mean of its four samples' values.
  o.theta_deg = 80;
  o.supersample = 2;
  ReferenceResult ss2;
  ASSERT_TRUE(r.Render(o, &ss2, &error));
  ASSERT_EQ(ss2.shadow.size(), size_t(64 * 64));
  ASSERT_EQ(ss2.pixels.size(), size_t(32 * 32));
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 32; ++x) {
      int dark = 0;
      for (int k = 0; k < 4; ++k) {
        dark += ss2.shadow[size_t(2 * y + k / 2) * 64 + 2 * x + k % 2] != 0;
      }
      if (dark == 4) {
        EXPECT_EQ(ss2.pixels[y * 32 + x], 0.0f);
      }
      if (dark == 0) {
        EXPECT_GT(ss2.pixels[y * 32 + x], 0.0f);
      }
    }
  }
  // Threads change nothing.
  o.threads = 1;
  ReferenceResult one;
  ASSERT_TRUE(r.Render(o, &one, &error));
  EXPECT_EQ(one.pixels, ss2.pixels);
  // The shadow test alone gives the render's decisions.
  ReferenceResult only;
  ASSERT_TRUE(r.Shadows(o, &only, &error));
  EXPECT_EQ(only.shadow, ss2.shadow);
  EXPECT_TRUE(only.pixels.empty());
}

TEST(ReferenceRenderTest, SkyAndBounceAddLight) {
  ReferenceRenderer r(Field(SurfacePreset::kHigh, 32));
  std::string error;
  ReferenceOptions o;
  o.theta_deg = 70;
  ReferenceResult plain, sky, bounce;
  ASSERT_TRUE(r.Render(o, &plain, &error));
  o.ambient = 0.3;
  ASSERT_TRUE(r.Render(o, &sky, &error));
  o.ambient = 0;
  o.interreflection = true;
  ASSERT_TRUE(r.Render(o, &bounce, &error));
  double sum_plain = 0, sum_sky = 0, sum_bounce = 0;
  for (size_t i = 0; i < plain.pixels.size(); ++i) {
    ASSERT_GE(sky.pixels[i], plain.pixels[i]);
    ASSERT_GE(bounce.pixels[i], plain.pixels[i]);
    // The sky on a point is at most the unoccluded sky.
    ASSERT_LE(sky.pixels[i] - plain.pixels[i], 0.8 * 0.3 + 1e-6);
    sum_plain += plain.pixels[i];
    sum_sky += sky.pixels[i];
    sum_bounce += bounce.pixels[i];
  }
  const double n = double(plain.pixels.size());
  // Most of the sky is seen from a gently rough surface.
  EXPECT_GT((sum_sky - sum_plain) / n, 0.8 * 0.3 * 0.8);
  EXPECT_GT(sum_bounce, sum_plain);
  EXPECT_LT((sum_bounce - sum_plain) / n, 0.1);
  EXPECT_EQ(bounce.shadow, plain.shadow);
}

TEST(ReferenceSmithTest, ShadowedFractionFollowsSmith) {
  // The attached part is the slope distribution alone: Smith's
  // erfc(a) / 2 to sampling accuracy. The total is within 0.05 of f(theta)
  // (docs/REFERENCE.md reports and explains the difference).
  const auto field = Field(SurfacePreset::kHigh, 256);
  ReferenceRenderer r(field);
  for (double theta : {60.0, 70.0, 80.0}) {
    ReferenceOptions o;
    o.theta_deg = theta;
    o.supersample = 1;
    ReferenceResult res;
    std::string error;
    ASSERT_TRUE(r.Shadows(o, &res, &error)) << error;
    const double alpha = std::sqrt(2.0) * field->RmsSlopeAlong(0);
    const double a = 1.0 / (alpha * std::tan(theta * M_PI / 180));
    EXPECT_NEAR(res.AttachedFraction(), 0.5 * std::erfc(a), 0.015) << theta;
    EXPECT_NEAR(res.ShadowedFraction(), SmithForField(*field, theta, 0), 0.05)
        << theta;
    EXPECT_GT(res.cast, 0);
  }
}

TEST(ReferenceBuiltinTest, GaussianTexturesAreThe40DegreeRenders) {
  std::string error;
  const TexturePtr low = LoadTexture("builtin:gaussian-low", {}, &error);
  ASSERT_TRUE(low) << error;
  EXPECT_EQ(low->width(), 512);
  EXPECT_EQ(low->height(), 512);
  EXPECT_EQ(low->format(), SampleFormat::kUInt8);
  EXPECT_EQ(LoadTexture("builtin:gaussian", {}, &error), low);  // the alias
  // Exactly the preset rendered with the built-in options.
  ReferenceRenderer r(Field(SurfacePreset::kLow, 512));
  ReferenceResult res;
  ASSERT_TRUE(r.Render(BuiltinReferenceOptions(), &res, &error));
  const TexturePtr again = ReferenceTexture(res, "again", &error);
  ASSERT_TRUE(again) << error;
  EXPECT_EQ(again->gray(), low->gray());
  const TexturePtr high = LoadTexture("builtin:gaussian-high", {}, &error);
  ASSERT_TRUE(high) << error;
  // Pinned content: a change to the surface or the renderer must be
  // deliberate (FNV-1a of the 8-bit levels).
  auto hash = [](const Texture& t) {
    uint64_t h = 1469598103934665603ull;
    for (double v : t.gray()) {
      h = (h ^ uint64_t(std::lround(v * 255))) * 1099511628211ull;
    }
    return h;
  };
  EXPECT_EQ(hash(*low), RELIEF_GAUSSIAN_LOW_HASH) << "new hash " << hash(*low);
  EXPECT_EQ(hash(*high), RELIEF_GAUSSIAN_HIGH_HASH)
      << "new hash " << hash(*high);
  // 40 degrees, albedo 0.8: medians near 0.8 cos 40 = 0.61, the high
  // surface darker and wider.
  EXPECT_NEAR(low->Median(), 0.61, 0.02);
  EXPECT_LT(high->Quantile(0.05), low->Quantile(0.05) - 0.1);
}

}  // namespace
}  // namespace relief::stimuli
