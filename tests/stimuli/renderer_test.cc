// The CPU renderer: the plane contract against the direct formula, golden
// images, every object, skipping, supersampling, colour, threads, meshes,
// and the scalar kernels against the vectorized ones.
#include "relief/stimuli/renderer.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "relief/stimuli/image_io.h"
#include "relief/stimuli/mesh.h"
#include "relief/stimuli/tables.h"
#include "stimuli/internal/kernels.h"
#include "stimuli/internal/kernels_simd.h"
#include "tests/stimuli/test_util.h"

namespace relief::stimuli {
namespace {

TexturePtr Plaster() {
  std::string error;
  auto t = LoadTexture("builtin:plaster", {}, &error);
  EXPECT_TRUE(t) << error;
  return t;
}

RenderResult RenderOk(const TexturePtr& texture, const RenderOptions& o) {
  Renderer renderer;
  RenderResult r;
  std::string error;
  EXPECT_TRUE(renderer.Render(texture, o, &r, &error)) << error;
  return r;
}

// A texture with values above 2m and near m, the hard cases of the paper's
// equation: every 8-bit level, repeated in a 64 x 64 image.
TexturePtr AllLevels() {
  std::vector<double> v(64 * 64);
  for (size_t i = 0; i < v.size(); ++i) v[i] = ((i * 7) % 256) / 255.0;
  // Skew the median low so that many texels exceed 2m.
  for (size_t i = 0; i < v.size(); i += 3) v[i] = 0.1;
  std::string error;
  return Texture::FromGray("levels", 64, 64, v, SampleFormat::kUInt8, &error);
}

TEST(PlaneContractTest, EveryModeMatchesTheDirectFormula) {
  for (const TexturePtr& texture : {Plaster(), AllLevels()}) {
    for (Mode mode :
         {Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot, Mode::k25D}) {
      for (double theta :
           {0.0, 10.0, 40.0, 80.0, 89.0, 90.0, 95.0, 120.0, 179.0, 180.0}) {
        for (double s : {0.0, 0.09, 0.5}) {
          RenderOptions o;
          o.scene.theta_deg = theta;
          o.scene.phi_deg = 33;
          o.shading.mode = mode;
          o.shading.s = s;
          const RenderResult r = RenderOk(texture, o);
          ASSERT_EQ(r.width, texture->width());
          ASSERT_EQ(r.height, texture->height());
          ASSERT_EQ(r.coverage->object_pixels, texture->texel_count());
          const double th = theta * M_PI / 180;
          const double f = SmithShadowFraction(th, o.shading.roughness);
          for (int64_t i = 0; i < texture->texel_count(); ++i) {
            const double t = texture->gray()[i];
            const double ref = ShadeDirect(*texture, o.shading, t, th);
            if (mode == Mode::kBlackshot &&
                std::abs(f - texture->RankAtOrBelow(t)) < 1e-6) {
              continue;  // a clipping tie within float rounding
            }
            ASSERT_NEAR(r.pixels[i], ref, 0.5 / 255)
                << ModeName(mode) << " theta=" << theta << " texel " << i;
            // Quantised: at most one gray level from the exact value.
            ASSERT_LE(std::abs(std::lround(255 * double(r.pixels[i])) -
                               std::lround(255 * ref)),
                      1);
          }
        }
      }
    }
  }
}

TEST(PlaneContractTest, WarpIsTheTextureExactly) {
  auto texture = Plaster();
  RenderOptions o;
  o.shading.mode = Mode::kWarp;
  const RenderResult r = RenderOk(texture, o);
  for (int64_t i = 0; i < texture->texel_count(); ++i) {
    ASSERT_EQ(r.pixels[i], float(texture->gray()[i])) << i;
  }
  // An integer offset shifts texels and keeps the contract.
  o.scene.offset_x = 3;
  o.scene.offset_y = 1;
  ASSERT_TRUE(o.scene.IsPlaneContract());
  const RenderResult shifted = RenderOk(texture, o);
  const int w = texture->width();
  EXPECT_EQ(shifted.pixels[0], float(texture->gray()[1 * w + 3]));
}

TEST(PlaneContractTest, SupersamplingKeepsItExact) {
  auto texture = Plaster();
  RenderOptions o;
  o.shading.mode = Mode::k25D;
  o.scene.theta_deg = 70;
  const RenderResult one = RenderOk(texture, o);
  o.scene.supersample = 3;
  const RenderResult three = RenderOk(texture, o);
  ASSERT_EQ(one.pixels.size(), three.pixels.size());
  for (size_t i = 0; i < one.pixels.size(); ++i) {
    ASSERT_NEAR(one.pixels[i], three.pixels[i], 1e-6) << i;
  }
}

// Golden images: 8-bit PNGs of the plane contract on the 64 x 64 corner of
// the plaster texture, committed under tests/stimuli/golden and verified
// here against the renderer; they were produced by this renderer and each
// is also checked against the direct formula above.
TEST(GoldenTest, PlaneContractImages) {
  auto plaster = Plaster();
  std::vector<double> corner(64 * 64);
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      corner[y * 64 + x] = plaster->gray()[y * 512 + x];
    }
  }
  std::string error;
  auto texture =
      Texture::FromGray("corner", 64, 64, corner, SampleFormat::kUInt8, &error);
  ASSERT_TRUE(texture) << error;
  const std::string dir =
      std::string(RELIEF_SOURCE_DIR) + "/tests/stimuli/golden";
  for (Mode mode :
       {Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot, Mode::k25D}) {
    for (int theta : {40, 80}) {
      RenderOptions o;
      o.shading.mode = mode;
      o.scene.theta_deg = theta;
      const RenderResult r = RenderOk(texture, o);
      const std::string name = dir + "/plane_" + std::string(ModeName(mode)) +
                               "_" + std::to_string(theta) + ".png";
      if (std::getenv("RELIEF_UPDATE_GOLDEN")) {
        ASSERT_TRUE(WriteImage(name, 64, 64, 1, r.pixels.data(),
                               SampleFormat::kUInt8, &error))
            << error;
      }
      ImageData golden;
      ASSERT_TRUE(ReadImage(name, {}, &golden, &error)) << error;
      ASSERT_EQ(golden.width, 64);
      for (size_t i = 0; i < r.pixels.size(); ++i) {
        ASSERT_EQ(std::lround(255 * r.pixels[i]),
                  std::lround(255 * golden.values[i]))
            << name << " pixel " << i;
      }
    }
  }
}

TEST(ObjectTest, EveryObjectRenders) {
  auto texture = Plaster();
  for (ObjectKind kind : {ObjectKind::kPlane, ObjectKind::kCylinder,
                          ObjectKind::kSphere, ObjectKind::kTorus}) {
    for (CameraKind cam :
         {CameraKind::kOrthographic, CameraKind::kPerspective}) {
      for (Mapping mapping : {Mapping::kOrthographic, Mapping::kUv}) {
        RenderOptions o;
        o.scene.object = kind;
        o.scene.camera = cam;
        o.scene.mapping = mapping;
        o.scene.width = 96;
        o.scene.height = 64;
        o.scene.rotate_x_deg = 20;
        o.scene.theta_deg = 50;
        const RenderResult r = RenderOk(texture, o);
        ASSERT_EQ(r.pixels.size(), 96u * 64u);
        EXPECT_GT(r.coverage->object_pixels, 500) << ObjectName(kind);
        for (float v : r.pixels) {
          ASSERT_TRUE(std::isfinite(v));
          ASSERT_GE(v, 0.0f);
          ASSERT_LE(v, 1.0f);
        }
      }
    }
  }
}

TEST(ObjectTest, SphereGeometry) {
  // Light from the viewer: the centre pixel's normal is the view axis, so
  // diffuse equals t there; the corner is background.
  std::vector<double> v(16 * 16, 0.6);
  std::string error;
  auto flat =
      Texture::FromGray("flat", 16, 16, v, SampleFormat::kUInt8, &error);
  RenderOptions o;
  o.scene.object = ObjectKind::kSphere;
  o.scene.width = 101;
  o.scene.height = 101;
  o.scene.theta_deg = 0;
  o.scene.background = 0.25;
  o.shading.mode = Mode::kDiffuse;
  const RenderResult r = RenderOk(flat, o);
  EXPECT_NEAR(r.pixels[50 * 101 + 50], 0.6, 1e-6);
  EXPECT_EQ(r.pixels[0], 0.25f);
  EXPECT_EQ(r.mask()[0], 0);
  // Sphere radius 0.9 of the half-height 1: the object covers pi 0.9^2 / 4
  // of the view.
  EXPECT_NEAR(double(r.coverage->object_pixels) / (101 * 101), M_PI * 0.81 / 4,
              0.01);
  // A pixel at x = 0.5 (world) has n.z = sqrt(1 - (0.5/0.9)^2).
  const int px = int(std::lround((0.5 + 1) / 2 * 101 - 0.5));
  const double x = ((px + 0.5) / 101 * 2 - 1);
  EXPECT_NEAR(r.pixels[50 * 101 + px],
              0.6 * std::sqrt(1 - (x / 0.9) * (x / 0.9)), 2e-3);
}

TEST(SkipTest, CertainlyDarkPixelsAreZero) {
  // Cylinder lit from +x at 90 degrees: the left half faces away.
  auto texture = Plaster();
  for (Mode mode : {Mode::kDiffuse, Mode::kBlackshot, Mode::k25D}) {
    RenderOptions o;
    o.scene.object = ObjectKind::kCylinder;
    o.scene.width = 200;
    o.scene.height = 100;
    o.scene.theta_deg = 90;
    o.shading.mode = mode;
    o.shading.s = 0.2;
    const RenderResult r = RenderOk(texture, o);
    for (int y = 0; y < 100; ++y) {
      for (int x = 0; x < 200; ++x) {
        const size_t i = size_t(y) * 200 + x;
        if (!r.mask()[i]) continue;
        const double wx = ((x + 0.5) / 200 * 2 - 1) * 2;  // aspect 2
        const double nx = wx / 0.8;
        // cos(theta) = nx; certainly dark below -sin(max Delta) for 2.5d.
        const double limit =
            mode == Mode::k25D ? -std::sin(MaxDelta(0.2)) : 0.0;
        if (nx < limit - 1e-3) {
          ASSERT_EQ(r.pixels[i], 0.0f) << ModeName(mode) << " x=" << x;
        }
      }
    }
  }
}

TEST(ColorTest, ChannelsScaleByTheGrayRatio) {
  std::string error;
  std::vector<double> rgb = {0.8, 0.4, 0.2, 0.1, 0.5, 0.9};
  auto texture =
      Texture::FromRgb("rgb", 2, 1, rgb, SampleFormat::kUInt8, &error);
  ASSERT_TRUE(texture) << error;
  RenderOptions o;
  o.shading.mode = Mode::k25D;
  o.scene.theta_deg = 60;
  const RenderResult r = RenderOk(texture, o);
  ASSERT_EQ(r.channels, 3);
  for (int i = 0; i < 2; ++i) {
    const double t = texture->gray()[i];
    const double tp = ShadeDirect(*texture, o.shading, t, M_PI / 3);
    // Within the binary16 precision of the 2.5D tables (0.1/255).
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(r.pixels[3 * i + c], rgb[3 * i + c] * tp / t, 0.1 / 255);
    }
  }
  const std::vector<float> gray = r.Gray();
  EXPECT_NEAR(gray[0],
              ShadeDirect(*texture, o.shading, texture->gray()[0], M_PI / 3),
              0.1 / 255);
}

// Saturated colours: a channel of 1 with a small luma has a large gain
// c/t, and 2.5D's binary16 A rounds t up by up to 2^-11 relative; the
// product stayed above 1 (1.0002 for pure red) until ColorizeRun clamped
// it (found by tests/stress).
TEST(ColorTest, SaturatedColoursStayAtMostOne) {
  std::string error;
  const std::vector<double> rgb = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1,     0,
                                   0, 1, 1, 1, 0, 1, 1, 1, 1, 1, 0.999, 1};
  auto texture =
      Texture::FromRgb("saturated", 8, 1, rgb, SampleFormat::kFloat, &error);
  ASSERT_TRUE(texture) << error;
  for (Mode mode :
       {Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot, Mode::k25D}) {
    for (double s : {0.0, 0.09, 1.0}) {
      for (double theta : {0.0, 30.0, 89.0}) {
        RenderOptions o;
        o.shading.mode = mode;
        o.shading.s = s;
        o.scene.theta_deg = theta;
        const RenderResult r = RenderOk(texture, o);
        for (size_t i = 0; i < r.pixels.size(); ++i) {
          ASSERT_LE(r.pixels[i], 1.0f)
              << ModeName(mode) << " s " << s << " theta " << theta << " " << i;
          ASSERT_GE(r.pixels[i], 0.0f);
        }
      }
    }
  }
}

// A texture read from an 8- or 16-bit file keeps its levels, and its
// tables are per level (the kernels get levels in place of texel indices):
// in every mode, every pixel must be the one per-texel tables give, for the
// plane contract, planes off it (the spans), curved objects and
// supersampling.
TEST(LevelTablesTest, PerLevelTablesGiveThePixelsOfPerTexelOnes) {
  for (int bits : {8, 16}) {
    const int w = 97, h = 61;
    const double scale = bits == 8 ? 255.0 : 65535.0;
    std::vector<uint8_t> l8(size_t(w) * h);
    std::vector<uint16_t> l16(size_t(w) * h);
    std::vector<double> gray(size_t(w) * h);
    uint32_t x = 12345;
    for (size_t i = 0; i < gray.size(); ++i) {
      x = x * 1664525u + 1013904223u;
      const uint32_t k = bits == 8 ? (x >> 24) : (x >> 16);
      l8[i] = uint8_t(k);
      l16[i] = uint16_t(k);
      gray[i] = double(k) / scale;
    }
    std::string error;
    const TexturePtr levels =
        bits == 8 ? Texture::FromLevels("levels", w, h, l8, &error)
                  : Texture::FromLevels("levels", w, h, l16, &error);
    ASSERT_TRUE(levels) << error;
    ASSERT_TRUE(levels->has_levels());
    const TexturePtr values = Texture::FromGray(
        "values", w, h, gray,
        bits == 8 ? SampleFormat::kUInt8 : SampleFormat::kUInt16, &error);
    ASSERT_TRUE(values) << error;
    ASSERT_FALSE(values->has_levels());

    for (Mode mode :
         {Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot, Mode::k25D}) {
      ShadingParams p;
      p.mode = mode;
      p.s = 0.3;
      p.roughness = 0.4;
      const auto by_level = BuildShadingTables(*levels, p);
      const auto by_texel = BuildShadingTables(*values, p);
      EXPECT_TRUE(by_level->by_level);
      EXPECT_FALSE(by_texel->by_level);
      EXPECT_TRUE(by_level->t.empty() && by_level->ab_half.empty() &&
                  by_level->black_cos.empty());
      std::vector<float> t, black_cos;
      std::vector<uint32_t> ab_half;
      EXPECT_EQ(by_level->PerTexelT(*levels, &t), by_texel->t);
      EXPECT_EQ(by_level->PerTexelBlackCos(*levels, &black_cos),
                by_texel->black_cos);
      EXPECT_EQ(by_level->PerTexelAbHalf(*levels, &ab_half), by_texel->ab_half);
      EXPECT_EQ(by_level->AbFloat(*levels), by_texel->AbFloat(*values));
      for (ObjectKind object :
           {ObjectKind::kPlane, ObjectKind::kSphere, ObjectKind::kCylinder}) {
        for (double offset : {0.0, 0.5}) {
          for (int ss : {1, 2}) {
            for (double theta : {20.0, 70.0, 100.0}) {
              RenderOptions o;
              o.scene.object = object;
              o.scene.offset_x = offset;
              o.scene.supersample = ss;
              o.scene.theta_deg = theta;
              o.shading = p;
              if (object != ObjectKind::kPlane) {
                o.scene.width = 75;
                o.scene.height = 53;
              }
              const RenderResult a = RenderOk(levels, o);
              const RenderResult b = RenderOk(values, o);
              ASSERT_EQ(a.pixels.size(), b.pixels.size());
              EXPECT_EQ(0, std::memcmp(a.pixels.data(), b.pixels.data(),
                                       a.pixels.size() * sizeof(float)))
                  << bits << " bits, " << ModeName(mode) << ", object "
                  << int(object) << ", offset " << offset << ", ss " << ss
                  << ", theta " << theta;
            }
          }
        }
      }
    }
  }
}

// A Renderer reusing a result's buffers (relief stimuli keeps one per
// worker) gives the pixels a fresh result gets, whatever it held before.
TEST(LevelTablesTest, ReusedResultEqualsFreshOne) {
  const TexturePtr texture = Plaster();
  RenderOptions sphere;
  sphere.scene.object = ObjectKind::kSphere;
  sphere.scene.width = 64;
  sphere.scene.height = 48;
  sphere.shading.mode = Mode::k25D;
  RenderOptions plane;
  plane.shading.mode = Mode::kDiffuse;
  plane.scene.theta_deg = 60;
  Renderer renderer;
  RenderResult reused;
  std::string error;
  for (const RenderOptions* o : {&sphere, &plane, &sphere, &plane}) {
    ASSERT_TRUE(renderer.Render(texture, *o, &reused, &error)) << error;
    const RenderResult fresh = RenderOk(texture, *o);
    EXPECT_EQ(reused.pixels, fresh.pixels);
    EXPECT_EQ(reused.mask(), fresh.mask());
  }
}

// The plane contract's coverage is every pixel: it keeps no arrays until
// asked for, then gives the arrays a built coverage would hold.
TEST(CoverageTest, PlaneContractMakesItsArraysOnlyWhenAsked) {
  const TexturePtr texture = Plaster();
  RenderOptions plane;
  const RenderResult p = RenderOk(texture, plane);
  ASSERT_TRUE(p.coverage->all_object());
  EXPECT_EQ(p.StoredMask(), nullptr);
  const size_t n = size_t(p.width) * p.height;
  EXPECT_EQ(p.coverage->pixels(), n);
  EXPECT_EQ(p.coverage->object_pixels, int64_t(n));
  EXPECT_EQ(p.mask(), std::vector<uint8_t>(n, 1));
  EXPECT_EQ(p.coverage->fraction(), std::vector<float>(n, 1.0f));
  // A plane off the contract covers every pixel too, through the general
  // code: the same arrays.
  RenderOptions off = plane;
  off.scene.offset_x = 0.5;
  const RenderResult q = RenderOk(texture, off);
  EXPECT_TRUE(q.coverage->all_object());
  EXPECT_EQ(q.mask(), p.mask());
  EXPECT_EQ(q.coverage->fraction(), p.coverage->fraction());
  RenderOptions sphere;
  sphere.scene.object = ObjectKind::kSphere;
  sphere.scene.width = 40;
  sphere.scene.height = 30;
  const RenderResult s = RenderOk(texture, sphere);
  EXPECT_FALSE(s.coverage->all_object());
  ASSERT_NE(s.StoredMask(), nullptr);
  EXPECT_EQ(s.StoredMask()->size(), size_t(40 * 30));
}

TEST(ThreadsTest, OneThreadEqualsAll) {
  auto texture = Plaster();
  RenderOptions o;
  o.scene.object = ObjectKind::kTorus;
  o.scene.width = 300;
  o.scene.height = 200;
  o.shading.mode = Mode::k25D;
  o.threads = 1;
  const RenderResult a = RenderOk(texture, o);
  o.threads = 0;
  const RenderResult b = RenderOk(texture, o);
  EXPECT_EQ(a.pixels, b.pixels);
}

TEST(KernelTest, EveryInstructionSetAgrees) {
  auto texture = Plaster();
  const size_t n = 1003;  // not a multiple of 8 or 16: tails run scalar
  std::vector<float> nx(n), ny(n), nz(n);
  std::vector<uint32_t> texel(n);
  for (size_t i = 0; i < n; ++i) {
    const double a = i * 0.013, b = i * 0.0071;
    nx[i] = float(std::sin(a) * std::cos(b));
    ny[i] = float(std::sin(a) * std::sin(b));
    nz[i] = float(std::cos(a));
    texel[i] = uint32_t((i * 7919) % texture->texel_count());
  }
  const glm::dvec3 l = LightDirection(70, 20);
  internal::KernelInput in{nx.data(), ny.data(),  nz.data(),  texel.data(),
                           n,         float(l.x), float(l.y), float(l.z)};
  const internal::Isa best = internal::BestIsa();
  for (Mode mode :
       {Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot, Mode::k25D}) {
    ShadingParams p;
    p.mode = mode;
    auto tables = GetShadingTables(texture, p);
    // Per texel: the kernels get texel indices here.
    std::vector<uint32_t> expanded;
    const std::vector<uint32_t>& ab =
        tables->PerTexelAbHalf(*texture, &expanded);
    internal::KernelTables kt{tables->t.data(), ab.data(),
                              tables->black_cos.data(), tables->skip_cos};
    std::vector<float> scalar(n);
    internal::ShadeRunIsa(internal::Isa::kScalar, mode, kt, in, scalar.data());
    for (internal::Isa isa : {internal::Isa::kAvx2, internal::Isa::kAvx512}) {
      if (int(isa) > int(best)) continue;
      std::vector<float> simd(n);
      internal::ShadeRunIsa(isa, mode, kt, in, simd.data());
      for (size_t i = 0; i < n; ++i) {
        ASSERT_NEAR(simd[i], scalar[i], 2e-7)
            << ModeName(mode) << " isa " << int(isa) << " sample " << i;
      }
    }
  }
}

// Degenerate, denormal and non-finite normals (which the geometry pass
// never produces, but kernels must survive): finite, in [0, 1], on every
// instruction set.
TEST(KernelTest, DegenerateNormalsStayInRange) {
  auto texture = Plaster();
  const float denorm = std::numeric_limits<float>::denorm_min();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<std::array<float, 3>> normals = {
      {0, 0, 0},          {denorm, denorm, denorm},
      {0, 0, -denorm},    {nan, 0, 1},
      {inf, 0, 0},        {-inf, 0, 0},
      {1e30f, 1e30f, 0},  {0, 0, 1},
      {0, 0, -1},         {1, 0, 0},
      {0.6f, 0.0f, 0.8f}, {-0.0f, -0.0f, -0.0f}};
  const size_t n = normals.size() * 4;  // > 16 so the vector kernels run
  std::vector<float> nx(n), ny(n), nz(n);
  std::vector<uint32_t> texel(n);
  for (size_t i = 0; i < n; ++i) {
    nx[i] = normals[i % normals.size()][0];
    ny[i] = normals[i % normals.size()][1];
    nz[i] = normals[i % normals.size()][2];
    texel[i] = uint32_t(i * 31);
  }
  const internal::Isa best = internal::BestIsa();
  for (double theta : {0.0, 90.0, 180.0}) {
    const glm::dvec3 l = LightDirection(theta, 0);
    internal::KernelInput in{nx.data(), ny.data(),  nz.data(),  texel.data(),
                             n,         float(l.x), float(l.y), float(l.z)};
    for (Mode mode :
         {Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot, Mode::k25D}) {
      ShadingParams p;
      p.mode = mode;
      p.s = 1.0;
      auto tables = GetShadingTables(texture, p);
      std::vector<uint32_t> expanded;
      const std::vector<uint32_t>& ab =
          tables->PerTexelAbHalf(*texture, &expanded);
      internal::KernelTables kt{tables->t.data(), ab.data(),
                                tables->black_cos.data(), tables->skip_cos};
      for (int isa = 0; isa <= int(best); ++isa) {
        std::vector<float> out(n, -1.0f);
        internal::ShadeRunIsa(internal::Isa(isa), mode, kt, in, out.data());
        for (size_t i = 0; i < n; ++i) {
          ASSERT_TRUE(std::isfinite(out[i])) << ModeName(mode) << " " << i;
          ASSERT_GE(out[i], 0.0f);
          ASSERT_LE(out[i], 1.0f);
        }
      }
    }
  }
}

TEST(MeshTest, ObjCubeAndTessellatedSphere) {
  relief::testing::TempDir dir;
  {
    std::ofstream obj(dir.File("cube.obj"));
    obj << "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\n"
           "v -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
           "f 1 2 3 4\nf 5 8 7 6\nf 1 5 6 2\nf 2 6 7 3\nf 3 7 8 4\nf 4 8 5 1\n";
  }
  auto texture = Plaster();
  RenderOptions o;
  o.scene.object = ObjectKind::kMesh;
  o.scene.mesh_path = dir.File("cube.obj");
  o.scene.width = 128;
  o.scene.height = 128;
  o.scene.theta_deg = 0;
  o.shading.mode = Mode::kDiffuse;
  RenderResult r = RenderOk(texture, o);
  // Seen face-on, the cube (half-diagonal scaled to 0.9) is a square of
  // side 2 * 0.9 / sqrt(3) out of the view's 2.
  const double side = 0.9 / std::sqrt(3.0);
  EXPECT_NEAR(double(r.coverage->object_pixels) / (128 * 128), side * side,
              0.01);
  // Tessellated sphere written as OBJ against the analytic sphere.
  Mesh sphere = TessellateObject(ObjectKind::kSphere, 96);
  {
    std::ofstream obj(dir.File("sphere.obj"));
    for (const auto& p : sphere.positions) {
      obj << "v " << p.x << " " << p.y << " " << p.z << "\n";
    }
    for (size_t i = 0; i < sphere.indices.size(); i += 3) {
      obj << "f " << sphere.indices[i] + 1 << " " << sphere.indices[i + 1] + 1
          << " " << sphere.indices[i + 2] + 1 << "\n";
    }
  }
  o.scene.mesh_path = dir.File("sphere.obj");
  r = RenderOk(texture, o);
  o.scene.object = ObjectKind::kSphere;
  const RenderResult analytic = RenderOk(texture, o);
  EXPECT_NEAR(double(r.coverage->object_pixels),
              double(analytic.coverage->object_pixels),
              0.01 * analytic.coverage->object_pixels);
  // Unreadable mesh: an error naming it.
  o.scene.object = ObjectKind::kMesh;
  o.scene.mesh_path = dir.File("none.obj");
  Renderer renderer;
  std::string error;
  EXPECT_FALSE(renderer.Render(texture, o, &r, &error));
  EXPECT_NE(error.find("none.obj"), std::string::npos);
}

TEST(ValidationTest, BadSceneValues) {
  auto texture = Plaster();
  Renderer renderer;
  RenderResult r;
  std::string error;
  RenderOptions o;
  o.scene.theta_deg = std::nan("");
  EXPECT_FALSE(renderer.Render(texture, o, &r, &error));
  EXPECT_NE(error.find("theta"), std::string::npos);
  o.scene.theta_deg = 181;
  EXPECT_FALSE(renderer.Render(texture, o, &r, &error));
  o.scene.theta_deg = 40;
  o.shading.s = 1.5;
  EXPECT_FALSE(renderer.Render(texture, o, &r, &error));
  EXPECT_NE(error.find("1.5"), std::string::npos);
}

}  // namespace
}  // namespace relief::stimuli
