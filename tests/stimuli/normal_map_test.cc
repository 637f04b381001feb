// Normal mapping of a height field (relief/stimuli/normal_map.h): without
// shadows it is the reference's Lambertian term exactly; its horizon-mapped
// shadows follow the reference's brute-force march.
#include "relief/stimuli/normal_map.h"

#include <gtest/gtest.h>

#include <cmath>

#include "relief/stimuli/reference.h"

namespace relief::stimuli {
namespace {

std::shared_ptr<const HeightField> Field(SurfacePreset preset, int size) {
  SurfaceParams p = PresetSurface(preset);
  p.size = size;
  std::string error;
  auto f = HeightField::Generate(p, &error);
  EXPECT_TRUE(f) << error;
  return f;
}

ReferenceResult Brute(const std::shared_ptr<const HeightField>& field,
                      double theta, double phi) {
  ReferenceRenderer r(field);
  ReferenceOptions o = BuiltinReferenceOptions();
  o.supersample = 1;
  o.shadows = ShadowMethod::kBrute;
  o.theta_deg = theta;
  o.phi_deg = phi;
  ReferenceResult result;
  std::string error;
  EXPECT_TRUE(r.Render(o, &result, &error)) << error;
  return result;
}

NormalMapResult Render(const NormalMapRenderer& r, double theta, double phi,
                       bool shadows) {
  NormalMapOptions o;
  o.theta_deg = theta;
  o.phi_deg = phi;
  o.horizon_shadows = shadows;
  NormalMapResult result;
  std::string error;
  EXPECT_TRUE(r.Render(o, &result, &error)) << error;
  return result;
}

TEST(NormalMapTest, WithoutShadowsItIsTheReferenceLambertTerm) {
  const auto field = Field(SurfacePreset::kHigh, 96);
  const NormalMapRenderer nm(field, std::nullopt);
  EXPECT_FALSE(nm.has_horizon_map());
  for (double theta : {0.0, 30.0, 60.0, 80.0}) {
    for (double phi : {0.0, 30.0, 200.0}) {
      const ReferenceResult ref = Brute(field, theta, phi);
      const NormalMapResult got = Render(nm, theta, phi, false);
      ASSERT_EQ(got.pixels.size(), ref.pixels.size());
      EXPECT_EQ(got.cast, 0);
      int64_t attached = 0;
      for (size_t i = 0; i < got.pixels.size(); ++i) {
        if (ref.shadow[i] == 2) {  // cast: the normal map does not see it
          EXPECT_GT(got.pixels[i], 0.0f);
          continue;
        }
        attached += ref.shadow[i] == 1;
        ASSERT_NEAR(got.pixels[i], ref.pixels[i], 1e-6)
            << "theta " << theta << " phi " << phi << " pixel " << i;
      }
      // The float normals may flip a sample at the terminator.
      EXPECT_NEAR(double(got.attached), double(attached), 2.0);
    }
  }
}

TEST(NormalMapTest, StraightAboveNothingIsDark) {
  const auto field = Field(SurfacePreset::kHigh, 64);
  const NormalMapRenderer nm(field, HorizonMapOptions{});
  const NormalMapResult got = Render(nm, 0.0, 0.0, true);
  EXPECT_EQ(got.attached, 0);
  EXPECT_EQ(got.cast, 0);
  for (float v : got.pixels) EXPECT_GT(v, 0.0f);
}

// Agreement of the shadow decisions of lit samples with the brute-force
// march at one sample per pixel.
double Agreement(const std::shared_ptr<const HeightField>& field,
                 const NormalMapRenderer& nm, double theta, double phi) {
  const ReferenceResult ref = Brute(field, theta, phi);
  const NormalMapResult got = Render(nm, theta, phi, true);
  int64_t lit = 0, agree = 0, ref_cast = 0;
  for (size_t i = 0; i < got.pixels.size(); ++i) {
    if (ref.shadow[i] == 1) continue;  // attached: both dark
    ++lit;
    const bool ref_shadowed = ref.shadow[i] == 2;
    ref_cast += ref_shadowed;
    agree += ref_shadowed == (got.pixels[i] == 0.0f);
  }
  EXPECT_GT(ref_cast, 0) << "theta " << theta;
  return double(agree) / double(lit);
}

// On an azimuth of the map the horizon is the march's (the same samples
// for axis-aligned light); between azimuths the interpolation is an
// approximation that improves with more azimuths.
TEST(NormalMapTest, HorizonShadowsFollowTheMarch) {
  const auto field = Field(SurfacePreset::kHigh, 128);
  HorizonMapOptions h;
  h.max_distance = 256;
  h.azimuths = 8;
  const NormalMapRenderer nm8(field, h);
  h.azimuths = 32;
  const NormalMapRenderer nm32(field, h);
  for (double theta : {60.0, 75.0, 85.0}) {
    for (double phi : {0.0, 90.0, 180.0}) {
      EXPECT_GE(Agreement(field, nm8, theta, phi), 0.999)
          << "theta " << theta << " phi " << phi;
    }
  }
  struct Case {
    double theta, phi, min8, min32;
  };
  for (const Case& c :
       {Case{75, 22.5, 0.94, 0.995}, Case{75, 200, 0.94, 0.99},
        Case{85, 22.5, 0.80, 0.995}, Case{85, 200, 0.80, 0.97}}) {
    const double a8 = Agreement(field, nm8, c.theta, c.phi);
    const double a32 = Agreement(field, nm32, c.theta, c.phi);
    EXPECT_GE(a8, c.min8) << "theta " << c.theta << " phi " << c.phi;
    EXPECT_GE(a32, c.min32) << "theta " << c.theta << " phi " << c.phi;
    EXPECT_GE(a32, a8) << "theta " << c.theta << " phi " << c.phi;
  }
}

TEST(NormalMapTest, ShadowsGrowWithTheta) {
  const auto field = Field(SurfacePreset::kLow, 64);
  const NormalMapRenderer nm(field, HorizonMapOptions{});
  for (double phi : {0.0, 10.0, 135.0}) {
    std::vector<float> previous;
    for (double theta = 50; theta <= 89; theta += 3) {
      const NormalMapResult got = Render(nm, theta, phi, true);
      if (!previous.empty()) {
        for (size_t i = 0; i < previous.size(); ++i) {
          if (previous[i] == 0.0f) {
            ASSERT_EQ(got.pixels[i], 0.0f) << theta << " " << phi << " " << i;
          }
        }
      }
      previous = got.pixels;
    }
  }
}

TEST(NormalMapTest, Validation) {
  std::string why;
  NormalMapOptions o;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  for (double bad : {-1.0, 90.5, std::nan("")}) {
    o.theta_deg = bad;
    EXPECT_FALSE(o.IsValid(&why));
    EXPECT_NE(why.find("theta"), std::string::npos);
  }
  o = NormalMapOptions();
  o.albedo = 0;
  EXPECT_FALSE(o.IsValid(&why));
  o = NormalMapOptions();
  o.phi_deg = INFINITY;
  EXPECT_FALSE(o.IsValid(&why));
  HorizonMapOptions h;
  EXPECT_TRUE(h.IsValid(&why));
  h.azimuths = 0;
  EXPECT_FALSE(h.IsValid(&why));
  h = HorizonMapOptions();
  h.step = 0;
  EXPECT_FALSE(h.IsValid(&why));
  const NormalMapRenderer nm(Field(SurfacePreset::kLow, 32), std::nullopt);
  NormalMapResult result;
  o = NormalMapOptions();
  o.horizon_shadows = true;
  EXPECT_FALSE(nm.Render(o, &result, &why));
  EXPECT_NE(why.find("horizon"), std::string::npos);
}

}  // namespace
}  // namespace relief::stimuli
