// The shading models (docs/STIMULI.md "The four modes") against hand values,
// the A/B identity, the float tables against the double formula, and sweeps
// over every 8-bit t and the edge cases of docs/PERFORMANCE.md "Targets"
// (numerical stability).
#include "relief/stimuli/shading.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "relief/stimuli/renderer.h"
#include "relief/stimuli/rough_surface.h"
#include "relief/stimuli/scene.h"
#include "relief/stimuli/statistics.h"
#include "relief/stimuli/tables.h"
#include "relief/stimuli/texture.h"
#include "stimuli/internal/formula.h"
#include "stimuli/internal/half.h"

namespace relief::stimuli {
namespace {

constexpr double kPi = M_PI;

std::vector<double> EdgeThetas() {
  std::vector<double> thetas;
  for (double edge : {0.0, kPi / 2, kPi}) {
    thetas.push_back(edge);
    double up = edge, down = edge;
    for (int i = 0; i < 3; ++i) {
      up = std::nextafter(up, 10.0);
      down = std::nextafter(down, -10.0);
      thetas.push_back(up);
      thetas.push_back(down);
    }
  }
  for (int deg = 0; deg <= 180; deg += 5) thetas.push_back(deg * kPi / 180);
  for (double deg : {89.0, 89.9, 89.99, 90.01, 98.1, 179.9}) {
    thetas.push_back(deg * kPi / 180);
  }
  return thetas;
}

TEST(DeltaTest, PaperProfileHandValues) {
  const double m = 0.5, s = 0.09;
  EXPECT_EQ(Delta(m, m, s, Profile::kPaper), 0.0);                // sign(0) = 0
  EXPECT_DOUBLE_EQ(Delta(0.0, m, s, Profile::kPaper), -s * kPi);  // acos(-1)
  EXPECT_DOUBLE_EQ(Delta(1.0, m, s, Profile::kPaper), 0.0);  // t = 2m: acos(1)
  EXPECT_DOUBLE_EQ(Delta(0.25, m, s, Profile::kPaper), -s * std::acos(-0.5));
  EXPECT_DOUBLE_EQ(Delta(0.75, m, s, Profile::kPaper), s * std::acos(0.5));
  // Just below and above m: the jump of the paper's equation.
  EXPECT_NEAR(Delta(m - 1e-9, m, s, Profile::kPaper), -s * kPi / 2, 1e-8);
  EXPECT_NEAR(Delta(m + 1e-9, m, s, Profile::kPaper), s * kPi / 2, 1e-8);
}

TEST(DeltaTest, ClampAboveTwiceTheFiducial) {
  // t > 2m would make the unclamped acos NaN.
  for (double t : {0.61, 0.8, 1.0}) {
    const double d = Delta(t, 0.3, 0.5, Profile::kPaper);
    EXPECT_TRUE(std::isfinite(d));
    EXPECT_EQ(d, 0.0);
  }
}

TEST(DeltaTest, SmoothProfile) {
  const double m = 0.4, s = 0.2;
  EXPECT_EQ(Delta(m, m, s, Profile::kSmooth), 0.0);
  EXPECT_DOUBLE_EQ(Delta(0.0, m, s, Profile::kSmooth), -s * kPi / 2);
  EXPECT_DOUBLE_EQ(Delta(0.8, m, s, Profile::kSmooth), s * kPi / 2);
  EXPECT_DOUBLE_EQ(Delta(0.6, m, s, Profile::kSmooth), s * std::asin(0.5));
  double last = -10;
  for (int v = 0; v < 256; ++v) {  // monotonic
    const double d = Delta(v / 255.0, m, s, Profile::kSmooth);
    EXPECT_GE(d, last);
    last = d;
  }
}

TEST(DeltaTest, NoUsableFiducial) {
  for (double m : {0.0, 1e-7, 1e-6}) {
    for (int v = 0; v < 256; ++v) {
      EXPECT_EQ(Delta(v / 255.0, m, 1.0, Profile::kPaper), 0.0);
    }
  }
  EXPECT_NE(Delta(0.0, 1.1e-6, 1.0, Profile::kPaper), 0.0);
}

TEST(ShadeTest, HandValues) {
  EXPECT_DOUBLE_EQ(ShadeDiffuse(0.8, kPi / 3), 0.8 * std::cos(kPi / 3));
  EXPECT_EQ(ShadeDiffuse(0.8, 2.0), 0.0);
  EXPECT_EQ(ShadeBlackshot(0.2, 0.5, 0.3), 0.0);
  EXPECT_DOUBLE_EQ(ShadeBlackshot(0.4, 0.5, 0.3), 0.4 * std::cos(0.5));
  // 2.5d: t cos(theta - Delta).
  const double t = 0.3, m = 0.5, s = 0.09, theta = 70 * kPi / 180;
  const double d = -s * std::acos((t - m) / m);
  EXPECT_DOUBLE_EQ(Shade25D(t, theta, m, s, Profile::kPaper),
                   t * std::cos(theta - d));
  // Clamped to [0, 1] and 0 at 180 degrees.
  EXPECT_EQ(Shade25D(0.9, kPi, m, 1.0, Profile::kPaper), 0.0);
  EXPECT_EQ(Shade25D(0.0, 0.0, m, 1.0, Profile::kPaper), 0.0);
}

// The identity t cos(theta - Delta) = A cos(theta) + B sin(theta) for
// theta in [0, pi], in double precision, for every 8-bit t.
TEST(IdentityTest, DirectEqualsAB) {
  for (Profile profile : {Profile::kPaper, Profile::kSmooth}) {
    for (double m : {0.2, 0.5, 0.73}) {
      for (double s : {0.0, 0.09, 0.5, 1.0}) {
        for (int v = 0; v < 256; ++v) {
          const double t = v / 255.0;
          const double d = Delta(t, m, s, profile);
          const double a = t * std::cos(d), b = t * std::sin(d);
          for (double theta : EdgeThetas()) {
            const double direct = t * std::cos(theta - d);
            const double ab = a * std::cos(theta) + b * std::sin(theta);
            ASSERT_NEAR(direct, ab, 1e-12)
                << "t=" << t << " m=" << m << " s=" << s << " theta=" << theta;
          }
        }
      }
    }
  }
}

// The float tables and the shared formula (what the renderer evaluates)
// against the double-precision direct formula, all modes, every 8-bit t,
// the edge angles of docs/PERFORMANCE.md "Targets": finite, in [0, 1], within
// 0.5/255.
TEST(SweepTest, FloatTablesAgainstDouble) {
  std::vector<double> gray(256);
  for (int v = 0; v < 256; ++v) gray[v] = v / 255.0;
  std::string error;
  auto texture =
      Texture::FromGray("ramp", 256, 1, gray, SampleFormat::kUInt8, &error);
  ASSERT_TRUE(texture) << error;
  for (Mode mode :
       {Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot, Mode::k25D}) {
    for (double s : {0.0, 1e-6, 0.09, 1.0}) {
      for (Profile profile : {Profile::kPaper, Profile::kSmooth}) {
        for (double roughness : {0.05, 0.3, 1.0}) {
          ShadingParams params;
          params.mode = mode;
          params.s = s;
          params.profile = profile;
          params.roughness = roughness;
          auto tables = BuildShadingTables(*texture, params);
          const std::vector<float> ab = tables->AbFloat(*texture);
          std::vector<uint32_t> expanded;
          const std::vector<uint32_t>& ab_half =
              tables->PerTexelAbHalf(*texture, &expanded);
          for (double theta : EdgeThetas()) {
            const float c = static_cast<float>(std::cos(theta));
            for (int v = 0; v < 256; ++v) {
              const double t = v / 255.0;
              const double ref = ShadeDirect(*texture, params, t, theta);
              float got = 0;
              switch (mode) {
                case Mode::kWarp:
                  got = tables->t[v];
                  break;
                case Mode::kDiffuse:
                  got = formula::ReliefDiffuse(tables->t[v], c);
                  break;
                case Mode::kBlackshot:
                  got = formula::ReliefBlackshot(tables->t[v],
                                                 tables->black_cos[v], c);
                  break;
                case Mode::k25D:
                  got = formula::Relief25D(ab[2 * v], ab[2 * v + 1], c);
                  // The binary16 copy the CPU kernels read.
                  ASSERT_NEAR(formula::Relief25D(
                                  internal::HalfToFloat(ab_half[v] & 0xffff),
                                  internal::HalfToFloat(ab_half[v] >> 16), c),
                              ref, 0.1 / 255);
                  break;
                case Mode::kPhysical:  // not a shading model
                  FAIL();
              }
              ASSERT_TRUE(std::isfinite(ref) && std::isfinite(got));
              ASSERT_GE(got, 0.0f);
              ASSERT_LE(got, 1.0f);
              ASSERT_GE(ref, 0.0);
              ASSERT_LE(ref, 1.0);
              if (mode == Mode::kBlackshot) {
                // The clipping decision may differ only where f(theta) is
                // within float rounding of the texel's rank.
                const double f = SmithShadowFraction(theta, roughness);
                const double rank = texture->RankAtOrBelow(t);
                if (std::abs(f - rank) < 1e-5) continue;
              }
              ASSERT_NEAR(got, ref, 0.5 / 255)
                  << ModeName(mode) << " t=" << t << " theta=" << theta
                  << " s=" << s;
            }
          }
        }
      }
    }
  }
}

// m from 0 to 1, including 0 and 1e-7: every mode stays finite and in
// range, and 2.5d degrades to diffuse without a usable fiducial.
TEST(SweepTest, FiducialRange) {
  for (double m : {0.0, 1e-7, 1e-6, 1e-3, 0.25, 0.5, 0.999, 1.0}) {
    for (int v = 0; v < 256; ++v) {
      const double t = v / 255.0;
      for (double theta : EdgeThetas()) {
        for (double s : {0.0, 1e-6, 0.09, 1.0}) {
          const double r = Shade25D(t, theta, m, s, Profile::kPaper);
          ASSERT_TRUE(std::isfinite(r));
          ASSERT_GE(r, 0.0);
          ASSERT_LE(r, 1.0);
          if (m <= kMinFiducial) {
            ASSERT_EQ(r, ShadeDiffuse(t, theta));
          }
        }
      }
    }
  }
}

TEST(HalfTest, RoundTripAndRounding) {
  // Every finite half converts to float and back exactly.
  for (uint32_t h = 0; h < 0x10000; ++h) {
    if (((h >> 10) & 0x1f) == 0x1f) continue;  // inf, NaN
    const float f = internal::HalfToFloat(uint16_t(h));
    ASSERT_EQ(internal::DoubleToHalf(f), h == 0x8000 ? 0x8000 : h) << h;
    // The scalar kernels' branchless conversion: the same bits.
    const float g = internal::HalfToFloatFinite(h);
    ASSERT_EQ(std::memcmp(&f, &g, sizeof f), 0) << h;
  }
  EXPECT_EQ(internal::DoubleToHalf(1.0), 0x3c00);
  EXPECT_EQ(internal::DoubleToHalf(-2.0), 0xc000);
  EXPECT_EQ(internal::DoubleToHalf(65504.0), 0x7bff);
  EXPECT_EQ(internal::HalfToFloat(0x0001), std::ldexp(1.0f, -24));
  // Ties go to even: 1 + 2^-11 is halfway between 1 and 1 + 2^-10.
  EXPECT_EQ(internal::DoubleToHalf(1.0 + std::ldexp(1.0, -11)), 0x3c00);
  EXPECT_EQ(internal::DoubleToHalf(1.0 + 3 * std::ldexp(1.0, -11)), 0x3c02);
  // Nearest: the error is at most half a unit in the last place.
  for (int i = 0; i <= 10000; ++i) {
    const double x = -1.0 + 2.0 * i / 10000;
    const float back = internal::HalfToFloat(internal::DoubleToHalf(x));
    ASSERT_LE(std::abs(back - x),
              std::ldexp(std::max(std::abs(x), 6.1e-5), -11))
        << x;
  }
}

TEST(SmithTest, Limits) {
  EXPECT_EQ(SmithShadowFraction(0.0, 0.3), 0.0);
  EXPECT_EQ(SmithShadowFraction(kPi / 2, 0.3), 1.0);
  EXPECT_EQ(SmithShadowFraction(2.0, 0.3), 1.0);
  EXPECT_EQ(SmithShadowFraction(std::nextafter(kPi / 2, 0.0), 0.3) <= 1.0,
            true);
  double last = 0;
  for (int i = 1; i < 900; ++i) {
    const double f = SmithShadowFraction(i * kPi / 1800, 0.3);
    ASSERT_TRUE(std::isfinite(f));
    ASSERT_GE(f, last);
    last = f;
  }
  // Rougher surfaces shadow more at the same angle.
  EXPECT_GT(SmithShadowFraction(1.2, 0.6), SmithShadowFraction(1.2, 0.3));
}

TEST(SmithTest, HandValue) {
  // alpha = 0.3, theta = 70 deg: a = 1 / (0.3 tan 70).
  const double a = 1 / (0.3 * std::tan(70 * kPi / 180));
  const double lambda =
      (std::erf(a) - 1) / 2 + std::exp(-a * a) / (2 * a * std::sqrt(kPi));
  const double f = 1 - (1 - std::erfc(a) / 2) / (1 + lambda);
  EXPECT_NEAR(SmithShadowFraction(70 * kPi / 180, 0.3), f, 1e-15);
}

TEST(SmithTest, InverseBracketsTheFraction) {
  for (double alpha : {0.05, 0.3, 2.0}) {
    for (double p : {0.0, 1e-12, 0.01, 0.3, 0.5, 0.9, 0.999999}) {
      const double theta = SmithInverse(p, alpha);
      EXPECT_LE(SmithShadowFraction(theta, alpha), p);
      EXPECT_GT(SmithShadowFraction(std::nextafter(theta, 10.0), alpha), p);
    }
  }
  EXPECT_EQ(SmithInverse(1.0, 0.3), kPi / 2);
  EXPECT_EQ(SmithInverse(-0.5, 0.3), 0.0);
}

TEST(ParseTest, ModesProfilesFiducials) {
  for (Mode m : {Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot, Mode::k25D}) {
    EXPECT_EQ(ParseMode(ModeName(m)), m);
  }
  EXPECT_FALSE(ParseMode("2.5D"));
  EXPECT_FALSE(ParseProfile("fancy"));
  std::string why;
  EXPECT_EQ(ParseFiducial("mean", &why)->kind, Fiducial::Kind::kMean);
  EXPECT_EQ(ParseFiducial("0.25", &why)->value, 0.25);
  EXPECT_FALSE(ParseFiducial("1.5", &why));
  EXPECT_NE(why.find("1.5"), std::string::npos);
  EXPECT_FALSE(ParseFiducial("nan", &why));
  EXPECT_FALSE(ParseFiducial("median2", &why));
}

// The one vocabulary: every mode, `physical` included, by one name; the
// fiducial's text is the data-file form that stimulus hashes use.
TEST(ParseTest, OneVocabulary) {
  std::vector<std::string> names;
  for (Mode m : kAllModes) {
    EXPECT_EQ(ParseMode(ModeName(m)), m);
    names.emplace_back(ModeName(m));
  }
  EXPECT_EQ(names, (std::vector<std::string>{"warp", "diffuse", "blackshot",
                                             "2.5d", "physical"}));
  EXPECT_EQ(ModeName(static_cast<Mode>(99)), "unknown");
  for (Mode m : kShadingModes) EXPECT_TRUE(IsShadingModel(m));
  EXPECT_FALSE(IsShadingModel(Mode::kPhysical));
  ShadingParams physical;
  physical.mode = Mode::kPhysical;
  std::string why;
  EXPECT_FALSE(physical.IsValid(&why));
  EXPECT_NE(why.find("physical"), std::string::npos) << why;
  EXPECT_EQ(FiducialName({Fiducial::Kind::kMedian, 0}), "median");
  EXPECT_EQ(FiducialName({Fiducial::Kind::kMean, 0}), "mean");
  EXPECT_EQ(FiducialName({Fiducial::Kind::kValue, 0.0001}), "0.0001");
  EXPECT_EQ(FiducialName({Fiducial::Kind::kValue, 1e-5}), "1e-05");
  EXPECT_EQ(ParseFiducial("0", &why)->value, 0.0);  // [0, 1] for flags
}

TEST(ParamsTest, Validation) {
  ShadingParams p;
  std::string why;
  EXPECT_TRUE(p.IsValid(&why));
  for (double s :
       {-0.01, 1.01, std::nan(""), std::numeric_limits<double>::infinity()}) {
    p.s = s;
    EXPECT_FALSE(p.IsValid(&why));
    EXPECT_NE(why.find("s ="), std::string::npos) << why;
  }
  p.s = 0.09;
  p.roughness = 0;
  EXPECT_FALSE(p.IsValid(&why));
}

// Every options type answers IsValid(nullptr) (no reason wanted) without
// writing through the null pointer.
TEST(ParamsTest, NullReasonIsAllowed) {
  ShadingParams shading;
  EXPECT_TRUE(shading.IsValid(nullptr));
  shading.s = 2;
  EXPECT_FALSE(shading.IsValid(nullptr));
  RenderOptions render;
  render.threads = -1;
  EXPECT_FALSE(render.IsValid(nullptr));
  SceneOptions scene;
  scene.theta_deg = 200;
  EXPECT_FALSE(scene.IsValid(nullptr));
  StatisticsOptions statistics;
  statistics.black_level = -1;
  EXPECT_FALSE(statistics.IsValid(nullptr));
  SurfaceParams surface;
  surface.size = 3;
  EXPECT_FALSE(surface.IsValid(nullptr));
}

}  // namespace
}  // namespace relief::stimuli
