// Numerical stress of the shading models (docs/PERFORMANCE.md "Targets",
// numerical stability):
// every mode, through the whole CPU renderer on every instruction set this
// CPU has and through the kernels directly, over every 8-bit and 16-bit
// level, special float and colour texels, fiducials from 0 to 1, s in {0,
// 1e-6, 0.09, 1}, both profiles, angles at 0, 90 and 180 degrees and one ulp
// around them, cosines at and around every threshold, and degenerate,
// denormal and non-finite normals. Everywhere: finite, in [0, 1], and
// within 0.5/255 of the double-precision formula (relief/stimuli/shading.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "relief/stimuli/renderer.h"
#include "relief/stimuli/tables.h"
#include "stimuli/internal/kernels.h"
#include "tests/stress/stress_cases.h"

namespace relief::stress {
namespace {

namespace si = stimuli::internal;
using stimuli::Texture;

constexpr double kTolerance = 0.5 / 255;

// The double-precision value of `params` for texel value t at theta
// (radians). Blackshot clips where t < Q(f(theta)); since Q is the
// texture's nondecreasing quantile function this is f(theta) >
// RankAtOrBelow(t) (docs/STIMULI.md), which is used here because it is
// exact, while Q(p) evaluated in double rounds to one of its two order
// statistics when they differ by an ulp (the float specials have such
// neighbours).
double Direct(const Texture& texture, const ShadingParams& params, double t,
              double theta, double m) {
  switch (params.mode) {
    case Mode::kWarp:
      return stimuli::ShadeWarp(t);
    case Mode::kDiffuse:
      return stimuli::ShadeDiffuse(t, theta);
    case Mode::kBlackshot:
      return stimuli::SmithShadowFraction(theta, params.roughness) >
                     texture.RankAtOrBelow(t)
                 ? 0.0
                 : stimuli::ShadeDiffuse(t, theta);
    case Mode::k25D:
      return stimuli::Shade25D(t, theta, m, params.s, params.profile);
    case Mode::kPhysical:  // not a shading model; never generated
      break;
  }
  return t;
}

// The renderer makes blackshot's decision by comparing the float cos(theta)
// with a float threshold cosine; within a few float ulps of the threshold
// the two decisions may differ, and only there.
bool BlackshotBorderline(const Texture& texture, const ShadingParams& params,
                         double t, double theta) {
  if (params.mode != Mode::kBlackshot) return false;
  const double rank = texture.RankAtOrBelow(t);
  const double c = std::cos(theta);
  const double lo = stimuli::ThetaFromCos(c + 4e-7);
  const double hi = stimuli::ThetaFromCos(c - 4e-7);
  return (stimuli::SmithShadowFraction(lo, params.roughness) > rank) !=
         (stimuli::SmithShadowFraction(hi, params.roughness) > rank);
}

// Collects the worst deviation and the first failures of one test.
struct Checker {
  int64_t checked = 0;
  int64_t failures = 0;
  double worst = 0;
  std::string worst_where;

  // `where` describes the value, called only when it is reported.
  template <typename Where>
  void Check(float got, double want, bool borderline, Where&& where) {
    ++checked;
    const bool finite = std::isfinite(got);
    const bool in_range = got >= 0.0f && got <= 1.0f;
    const double err = finite ? std::abs(double(got) - want) : INFINITY;
    if (finite && in_range && (err <= kTolerance || borderline)) {
      if (!borderline && err > worst) {
        worst = err;
        worst_where = where();
      }
      return;
    }
    if (++failures <= 10) {
      ADD_FAILURE() << where() << ": got " << got << ", double formula " << want
                    << (finite && in_range ? ""
                                           : " (not finite or outside [0, 1])");
    }
  }
  void Report() const {
    EXPECT_EQ(failures, 0) << "of " << checked;
    std::printf("  %lld values, worst |float - double| = %.3g/255 at %s\n",
                (long long)checked, worst * 255, worst_where.c_str());
  }
};

std::vector<si::Isa> Isas() {
  std::vector<si::Isa> out;
  for (int i = 0; i <= int(si::BestIsa()); ++i) out.push_back(si::Isa(i));
  return out;
}

// Renders the plane contract of `texture` (pixel = texel) for every
// parameter set and angle on every instruction set and checks every pixel.
void StressRenderer(const TexturePtr& texture,
                    const std::vector<ShadingParams>& all_params,
                    const std::vector<double>& thetas, Checker* checker) {
  stimuli::Renderer renderer;
  stimuli::RenderResult result;
  const std::vector<double>& gray = texture->gray();
  const int nch = texture->is_color() ? 3 : 1;
  std::vector<double> want(gray.size());
  std::vector<char> borderline(gray.size());
  for (const ShadingParams& params : all_params) {
    const double m = stimuli::ResolveFiducial(*texture, params.fiducial);
    for (double theta_deg : thetas) {
      const double theta = theta_deg * M_PI / 180.0;
      for (size_t i = 0; i < gray.size(); ++i) {
        want[i] = Direct(*texture, params, gray[i], theta, m);
        borderline[i] = BlackshotBorderline(*texture, params, gray[i], theta);
      }
      for (si::Isa isa : Isas()) {
        si::SetActiveIsa(isa);
        stimuli::RenderOptions o;
        o.scene.theta_deg = theta_deg;
        o.shading = params;
        o.threads = 1;
        std::string error;
        ASSERT_TRUE(renderer.Render(texture, o, &result, &error)) << error;
        ASSERT_EQ(result.pixels.size(), gray.size() * nch);
        if (params.mode == Mode::k25D &&
            !(m > stimuli::kMinFiducial)) {  // the fiducial is unusable
          EXPECT_FALSE(result.warnings.empty()) << Describe(params);
        }
        for (size_t i = 0; i < gray.size(); ++i) {
          for (int c = 0; c < nch; ++c) {
            double w = want[i];
            if (nch == 3) {
              const double ch = texture->rgb()[3 * i + c];
              w = gray[i] > 0 ? ch * want[i] / gray[i] : 0.0;
            }
            const float got = result.pixels[i * nch + c];
            if (params.mode == Mode::kWarp && nch == 1) {
              // warp is the texture itself, exactly
              EXPECT_EQ(got, float(gray[i]));
            }
            checker->Check(got, w, borderline[i], [&] {
              char th[64];
              std::snprintf(th, sizeof th, "%.17g", theta_deg);
              return texture->name() + " texel " + std::to_string(i) +
                     " channel " + std::to_string(c) + ", " + Describe(params) +
                     ", theta " + th + ", " + si::IsaName(isa);
            });
          }
        }
      }
    }
  }
  si::SetActiveIsa(si::Isa::kAvx512);
}

TEST(ShadingStressTest, Every8BitLevel) {
  Checker checker;
  StressRenderer(AllLevels(8), StressParams(), StressThetasDeg(), &checker);
  checker.Report();
}

TEST(ShadingStressTest, FloatSpecials) {
  Checker checker;
  StressRenderer(FloatSpecials(), StressParams(), StressThetasDeg(), &checker);
  checker.Report();
}

TEST(ShadingStressTest, ColourSpecials) {
  Checker checker;
  StressRenderer(ColorSpecials(), StressParams(), StressThetasDeg(), &checker);
  checker.Report();
}

// Every 16-bit level (65,536 texels): fewer parameters and angles, the
// edges of each.
TEST(ShadingStressTest, Every16BitLevel) {
  Checker checker;
  StressRenderer(AllLevels(16), Stress16BitParams(), Stress16BitThetasDeg(),
                 &checker);
  checker.Report();
}

// The kernels straight from cosines: every threshold (0, the 2.5D skip
// cosine, each texel's blackshot cosine) and its float neighbours, the
// extremes, and denormals; all instruction sets, tails included.
TEST(ShadingStressTest, KernelsAtEveryThreshold) {
  const TexturePtr texture = AllLevels(8);
  const std::vector<double>& gray = texture->gray();
  Checker checker;
  for (const ShadingParams& params : StressParams()) {
    const auto tables = stimuli::BuildShadingTables(*texture, params);
    std::vector<uint32_t> expanded;
    const std::vector<uint32_t>& ab =
        tables->PerTexelAbHalf(*texture, &expanded);
    si::KernelTables kt{tables->t.data(), ab.data(), tables->black_cos.data(),
                        tables->skip_cos};
    std::vector<float> cosines = {-1.0f,
                                  std::nextafter(-1.0f, 0.0f),
                                  -0.5f,
                                  -std::numeric_limits<float>::min(),
                                  -std::numeric_limits<float>::denorm_min(),
                                  -0.0f,
                                  0.0f,
                                  std::numeric_limits<float>::denorm_min(),
                                  std::numeric_limits<float>::min(),
                                  1e-30f,
                                  1e-7f,
                                  0.5f,
                                  std::nextafter(1.0f, 0.0f),
                                  1.0f};
    for (float edge :
         {tables->skip_cos, -std::sin(float(0.09 * M_PI / 2)), -1.0f + 1e-7f}) {
      cosines.push_back(std::nextafter(edge, -2.0f));
      cosines.push_back(edge);
      cosines.push_back(std::nextafter(edge, 2.0f));
    }
    if (params.mode == Mode::kBlackshot) {
      for (size_t k = 0; k < gray.size(); k += 17) {
        const float edge = tables->black_cos[k];
        if (!(edge >= -1.0f && edge <= 1.0f)) continue;
        cosines.push_back(std::nextafter(edge, -2.0f));
        cosines.push_back(edge);
        cosines.push_back(std::nextafter(edge, 2.0f));
      }
    }
    const double m = stimuli::ResolveFiducial(*texture, params.fiducial);
    // Every texel at every cosine: n = (0, 0, c), l = (0, 0, 1).
    const size_t n = cosines.size() * gray.size();
    std::vector<float> nx(n, 0.0f), ny(n, 0.0f), nz(n);
    std::vector<uint32_t> texel(n);
    for (size_t i = 0; i < n; ++i) {
      nz[i] = cosines[i / gray.size()];
      texel[i] = uint32_t(i % gray.size());
    }
    si::KernelInput in{nx.data(), ny.data(), nz.data(), texel.data(),
                       n - 5,  // a tail for the scalar kernel
                       0.0f,      0.0f,      1.0f};
    std::vector<double> want(n);
    std::vector<char> borderline(n);
    for (size_t i = 0; i < in.count; ++i) {
      const double theta = stimuli::ThetaFromCos(nz[i]);
      const double t = gray[texel[i]];
      want[i] = Direct(*texture, params, t, theta, m);
      borderline[i] = BlackshotBorderline(*texture, params, t, theta);
    }
    for (si::Isa isa : Isas()) {
      std::vector<float> out(n, -1.0f);
      si::ShadeRunIsa(isa, params.mode, kt, in, out.data());
      for (size_t i = 0; i < in.count; ++i) {
        checker.Check(out[i], want[i], borderline[i], [&] {
          char c[64];
          std::snprintf(c, sizeof c, "%.9g", nz[i]);
          return Describe(params) + " texel " + std::to_string(texel[i]) +
                 " cos " + c + " " + si::IsaName(isa);
        });
      }
      EXPECT_EQ(out[in.count], -1.0f) << "wrote past the run";
    }
  }
  checker.Report();
}

// Normals the geometry pass never makes but kernels must survive: zero,
// denormal, huge, infinite and NaN components, with lights at 0, 90 and
// 180 degrees and one between: finite and in [0, 1] everywhere.
TEST(ShadingStressTest, DegenerateAndDenormalNormals) {
  const TexturePtr texture = AllLevels(8);
  const float d = std::numeric_limits<float>::denorm_min();
  const float fmin = std::numeric_limits<float>::min();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const float big = std::numeric_limits<float>::max();
  const std::vector<std::array<float, 3>> normals = {
      {0, 0, 0},       {d, d, d},
      {-d, -d, -d},    {0, 0, d},
      {0, 0, -d},      {fmin, 0, 0},
      {d, 0, 1},       {nan, 0, 1},
      {0, nan, 0},     {0, 0, nan},
      {inf, 0, 0},     {-inf, 0, 0},
      {0, 0, inf},     {0, 0, -inf},
      {inf, -inf, 0},  {big, big, big},
      {-big, 0, big},  {1e30f, 1e30f, 0},
      {0.6f, 0, 0.8f}, {-0.0f, -0.0f, -0.0f}};
  int64_t checked = 0;
  for (double theta : {0.0, 45.0, 90.0, 135.0, 180.0}) {
    const glm::dvec3 l = stimuli::LightDirection(theta, 30);
    for (const ShadingParams& params : StressParams()) {
      const auto tables = stimuli::BuildShadingTables(*texture, params);
      std::vector<uint32_t> expanded;
      const std::vector<uint32_t>& ab =
          tables->PerTexelAbHalf(*texture, &expanded);
      si::KernelTables kt{tables->t.data(), ab.data(), tables->black_cos.data(),
                          tables->skip_cos};
      const size_t n = normals.size() * 3 + 7;
      std::vector<float> nx(n), ny(n), nz(n);
      std::vector<uint32_t> texel(n);
      for (size_t i = 0; i < n; ++i) {
        nx[i] = normals[i % normals.size()][0];
        ny[i] = normals[i % normals.size()][1];
        nz[i] = normals[i % normals.size()][2];
        texel[i] = uint32_t((i * 37) % 256);
      }
      si::KernelInput in{nx.data(), ny.data(),  nz.data(),  texel.data(),
                         n,         float(l.x), float(l.y), float(l.z)};
      for (si::Isa isa : Isas()) {
        std::vector<float> out(n, -1.0f);
        si::ShadeRunIsa(isa, params.mode, kt, in, out.data());
        for (size_t i = 0; i < n; ++i, ++checked) {
          ASSERT_TRUE(std::isfinite(out[i]) && out[i] >= 0.0f && out[i] <= 1.0f)
              << Describe(params) << " normal " << i % normals.size()
              << " theta " << theta << " " << si::IsaName(isa) << ": "
              << out[i];
        }
      }
    }
  }
  std::printf("  %lld values\n", (long long)checked);
}

// Angles just outside [0, 180] and non-finite ones are rejected, not
// rendered.
TEST(ShadingStressTest, AnglesOutsideTheRangeAreRejected) {
  for (double theta : {std::nextafter(0.0, -1.0), std::nextafter(180.0, 181.0),
                       std::nan(""), double(INFINITY), -double(INFINITY)}) {
    stimuli::SceneOptions scene;
    scene.theta_deg = theta;
    std::string why;
    EXPECT_FALSE(scene.IsValid(&why)) << theta;
    EXPECT_NE(why.find("theta"), std::string::npos) << why;
  }
  for (double s :
       {std::nextafter(0.0, -1.0), std::nextafter(1.0, 2.0), std::nan("")}) {
    ShadingParams p;
    p.s = s;
    std::string why;
    EXPECT_FALSE(p.IsValid(&why)) << s;
  }
}

}  // namespace
}  // namespace relief::stress
