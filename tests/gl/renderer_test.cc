// The GL renderer against the CPU renderer (docs/GL.md "Parity with the
// CPU renderer"): the plane contract in
// every mode over a theta sweep (at most 1/255), the analytic objects and a
// mesh away from silhouettes (at most 2/255 on at least 99.5% of the
// pixels), colour, 16-bit and float textures, supersampling, tiles,
// mip-mapped A/B against supersampling, uploads done once, programs
// compiled on demand, and errors as values.
#include "relief/stimuli_gl/renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "relief/stimuli/builtin_meshes.h"
#include "relief/stimuli/caches.h"
#include "relief/stimuli/mesh.h"
#include "relief/stimuli/shading.h"
#include "relief/stimuli/tables.h"
#include "stimuli/gl/internal/gl_objects.h"
#include "stimuli/gl/internal/shaders.h"
#include "tests/gl/gl_test_util.h"
#include "tests/stimuli/test_util.h"

namespace relief::stimuli::gl {
namespace {

using relief::testing::CompareRenders;
using relief::testing::Parity;

constexpr Mode kModes[] = {Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot,
                           Mode::k25D};

GlRenderer* Gl() {
  std::string error;
  GlRenderer* r = relief::testing::SharedGlRenderer(&error);
  // No context is a failure, not a skip: CI must have one.
  EXPECT_NE(r, nullptr) << "no OpenGL 3.3 context: " << error;
  return r;
}

TexturePtr Plaster() {
  std::string error;
  auto t = LoadTexture("builtin:plaster", {}, &error);
  EXPECT_TRUE(t) << error;
  return t;
}

// i.i.d. 8-bit noise (neighbouring texels unrelated: the hardest case for
// texel parity), odd sizes, with a low median so that many texels exceed
// 2m, and texels exactly at the median.
TexturePtr Noise(int w, int h, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<double> v(size_t(w) * h);
  for (double& x : v) x = double(rng() % 256) / 255.0;
  for (size_t i = 0; i < v.size(); i += 3) v[i] = 40 / 255.0;
  std::string error;
  auto t = Texture::FromGray("noise" + std::to_string(seed), w, h, v,
                             SampleFormat::kUInt8, &error);
  EXPECT_TRUE(t) << error;
  return t;
}

TexturePtr ColorNoise(int w, int h) {
  std::mt19937 rng(5);
  std::vector<double> v(size_t(w) * h * 3);
  for (double& x : v) x = double(rng() % 256) / 255.0;
  std::string error;
  auto t = Texture::FromRgb("color", w, h, v, SampleFormat::kUInt8, &error);
  EXPECT_TRUE(t) << error;
  return t;
}

TexturePtr FloatNoise(int w, int h, SampleFormat format) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> v(size_t(w) * h);
  for (double& x : v) {
    x = u(rng) * u(rng);  // skewed low: t > 2m is common
    if (format == SampleFormat::kUInt16) x = std::round(x * 65535) / 65535;
  }
  std::string error;
  auto t = Texture::FromGray("float", w, h, v, format, &error);
  EXPECT_TRUE(t) << error;
  return t;
}

RenderResult Cpu(const TexturePtr& texture, const RenderOptions& o) {
  Renderer renderer;
  RenderResult r;
  std::string error;
  EXPECT_TRUE(renderer.Render(texture, o, &r, &error)) << error;
  return r;
}

RenderResult OnGl(const TexturePtr& texture, const RenderOptions& o,
                  const GlRenderOptions& g = {}) {
  RenderResult r;
  std::string error;
  GlRenderer* gl = Gl();
  if (gl) {
    EXPECT_TRUE(gl->Render(texture, o, g, &r, &error)) << error;
  }
  return r;
}

std::string Where(const RenderOptions& o) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "%s %s theta %g phi %g rotate %g,%g s %g",
                std::string(ObjectName(o.scene.object)).c_str(),
                std::string(ModeName(o.shading.mode)).c_str(),
                o.scene.theta_deg, o.scene.phi_deg, o.scene.rotate_x_deg,
                o.scene.rotate_y_deg, o.shading.s);
  return buf;
}

TEST(ContextTest, OffscreenCore33) {
  ASSERT_NE(Gl(), nullptr);
  OffscreenContext* c = relief::testing::SharedGlContext();
  EXPECT_FALSE(c->renderer().empty());
  EXPECT_FALSE(c->version().empty());
  EXPECT_FALSE(c->description().empty());
  EXPECT_EQ(CurrentGlRenderer(), c->renderer());
  std::string error;
  EXPECT_TRUE(c->MakeCurrent(&error)) << error;
  EXPECT_EQ(ParseContextBackend("egl"), ContextBackend::kEgl);
  EXPECT_EQ(ParseContextBackend("glfw"), ContextBackend::kGlfw);
  EXPECT_EQ(ParseContextBackend("auto"), ContextBackend::kAuto);
  EXPECT_FALSE(ParseContextBackend("x11"));
}

TEST(ShaderTest, TheFormulaFileIsPrependedVerbatim) {
  std::ifstream in(std::string(RELIEF_SOURCE_DIR) +
                   "/stimuli/internal/shading_formula.inc");
  std::stringstream text;
  text << in.rdbuf();
  ASSERT_FALSE(text.str().empty());
  const std::string src = internal::FragmentSource({});
  EXPECT_EQ(src.rfind("#version 330 core\n", 0), 0u);
  EXPECT_NE(src.find("#define RELIEF_FN\n#define RELIEF_FLOAT float\n"),
            std::string::npos);
  EXPECT_NE(src.find(text.str()), std::string::npos);
}

TEST(ShaderTest, EveryProgramCompiles) {
  ASSERT_NE(Gl(), nullptr);
  using internal::Surface;
  for (Mode mode : kModes) {
    for (Surface s :
         {Surface::kPlaneContract, Surface::kPlane, Surface::kCylinder,
          Surface::kSphere, Surface::kTorus, Surface::kMesh}) {
      for (bool mipmap : {false, true}) {
        for (bool color : {false, true}) {
          const internal::ProgramKey key{mode, s, mipmap, color};
          internal::GlProgram program;
          std::string error;
          EXPECT_TRUE(internal::BuildProgram(
              internal::ProgramName(key), internal::VertexSource(key),
              internal::FragmentSource(key), &program, &error))
              << error;
        }
      }
    }
  }
}

TEST(ShaderTest, CompileErrorsComeBackAsValues) {
  ASSERT_NE(Gl(), nullptr);
  internal::GlProgram program;
  std::string error;
  EXPECT_FALSE(internal::BuildProgram(
      "broken", internal::VertexSource({}),
      "#version 330 core\nout vec4 c;\nvoid main() { c = undefined_thing; }\n",
      &program, &error));
  EXPECT_EQ(error.rfind("broken: fragment shader: ", 0), 0u) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  EXPECT_FALSE(program);
  EXPECT_TRUE(internal::CheckGlError("after a failed compile", &error))
      << error;
}

TEST(PlaneContractTest, EveryModeOverAThetaSweepWithin1Of255) {
  ASSERT_NE(Gl(), nullptr);
  const double thetas[] = {0,   10,  20,     30,  40,  50,     60,  70,
                           80,  89,  89.999, 90,  90,  90.001, 100, 110,
                           120, 135, 150,    165, 179, 180};
  for (const TexturePtr& texture : {Noise(67, 45, 1), ColorNoise(33, 20),
                                    FloatNoise(31, 17, SampleFormat::kUInt16),
                                    FloatNoise(29, 23, SampleFormat::kFloat)}) {
    for (Mode mode : kModes) {
      for (double theta : thetas) {
        for (double s : {0.09, 1.0}) {
          if (mode != Mode::k25D && s != 0.09) continue;
          RenderOptions o;
          o.scene.theta_deg = theta;
          o.scene.phi_deg = 33;
          o.scene.offset_x = -7;  // integer offsets keep the contract
          o.scene.offset_y = 130;
          o.shading.mode = mode;
          o.shading.s = s;
          ASSERT_TRUE(o.scene.IsPlaneContract());
          const RenderResult cpu = Cpu(texture, o);
          const RenderResult gl = OnGl(texture, o);
          ASSERT_EQ(gl.width, texture->width());
          ASSERT_EQ(gl.height, texture->height());
          ASSERT_EQ(gl.channels, cpu.channels);
          EXPECT_EQ(gl.format, texture->format());
          const Parity p = CompareRenders(gl, cpu, 0);
          EXPECT_EQ(p.compared, texture->texel_count());
          EXPECT_LE(p.max_8bit, 1) << Where(o) << " " << p.Describe();
          // In practice the two agree to float rounding.
          EXPECT_LE(p.max_float, 1e-3) << Where(o) << " " << p.Describe();
          EXPECT_EQ(gl.warnings, cpu.warnings);
        }
      }
    }
  }
}

TEST(PlaneContractTest, RealTextureIsExact) {
  ASSERT_NE(Gl(), nullptr);
  const TexturePtr plaster = Plaster();
  for (Mode mode : kModes) {
    for (double theta : {0.0, 40.0, 80.0, 100.0}) {
      RenderOptions o;
      o.scene.theta_deg = theta;
      o.scene.phi_deg = 200;
      o.shading.mode = mode;
      const Parity p = CompareRenders(OnGl(plaster, o), Cpu(plaster, o), 0);
      EXPECT_EQ(p.max_8bit, 0) << Where(o) << " " << p.Describe();
    }
  }
}

// Saturated colours stay at most 1, as on the CPU
// (ColorTest.SaturatedColoursStayAtMostOne): the float gain c/t times a t'
// that binary16 A rounds above t exceeds 1 by a few ulps unless clamped
// (found by tests/stress/gl_stress_test.cc: 1.0002 for pure red in 2.5d).
TEST(ColorTest, SaturatedColoursStayAtMostOne) {
  ASSERT_NE(Gl(), nullptr);
  std::string error;
  const std::vector<double> rgb = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1,     0,
                                   0, 1, 1, 1, 0, 1, 1, 1, 1, 1, 0.999, 1};
  auto texture =
      Texture::FromRgb("saturated", 8, 1, rgb, SampleFormat::kFloat, &error);
  ASSERT_TRUE(texture) << error;
  for (Mode mode : kModes) {
    for (double s : {0.0, 0.09, 1.0}) {
      for (double theta : {0.0, 30.0, 89.0}) {
        for (Filter filter : {Filter::kNearest, Filter::kMipmap}) {
          RenderOptions o;
          o.shading.mode = mode;
          o.shading.s = s;
          o.scene.theta_deg = theta;
          GlRenderOptions g;
          g.filter = filter;
          const RenderResult r = OnGl(texture, o, g);
          ASSERT_EQ(r.pixels.size(), rgb.size());
          for (size_t i = 0; i < r.pixels.size(); ++i) {
            ASSERT_LE(r.pixels[i], 1.0f) << Where(o) << " " << i;
            ASSERT_GE(r.pixels[i], 0.0f) << Where(o) << " " << i;
          }
        }
      }
    }
  }
}

// The target on curved objects: at most 2/255 on at least 99.5% of
// the object pixels away from silhouettes, every mode, lights and
// rotations, both texture mappings and both cameras.
TEST(ObjectParityTest, AnalyticObjectsWithin2Of255AwayFromSilhouettes) {
  ASSERT_NE(Gl(), nullptr);
  const TexturePtr plaster = Plaster();
  const TexturePtr noise = Noise(251, 199, 2);
  struct View {
    double rx, ry, theta, phi;
    Mapping mapping;
    CameraKind camera;
  };
  const View views[] = {
      {0, 0, 0, 0, Mapping::kOrthographic, CameraKind::kOrthographic},
      {25, -35, 45, 30, Mapping::kOrthographic, CameraKind::kOrthographic},
      {-50, 70, 85, 200, Mapping::kUv, CameraKind::kOrthographic},
      {10, 20, 120, 300, Mapping::kOrthographic, CameraKind::kPerspective},
      {80, 5, 60, 90, Mapping::kUv, CameraKind::kPerspective},
  };
  for (ObjectKind object :
       {ObjectKind::kCylinder, ObjectKind::kSphere, ObjectKind::kTorus}) {
    for (Mode mode : kModes) {
      for (const View& v : views) {
        RenderOptions o;
        o.scene.object = object;
        o.scene.width = 160;
        o.scene.height = 144;
        o.scene.rotate_x_deg = v.rx;
        o.scene.rotate_y_deg = v.ry;
        o.scene.theta_deg = v.theta;
        o.scene.phi_deg = v.phi;
        o.scene.mapping = v.mapping;
        o.scene.camera = v.camera;
        o.scene.offset_x = 3.25;
        o.shading.mode = mode;
        for (const TexturePtr& texture : {plaster, noise}) {
          const RenderResult cpu = Cpu(texture, o);
          const RenderResult gl = OnGl(texture, o);
          const Parity p = CompareRenders(gl, cpu, 2);
          EXPECT_GT(p.compared, 2000) << Where(o);
          EXPECT_GE(p.within_2, 0.995) << Where(o) << " " << p.Describe();
          // Masks differ on silhouette pixels only: a small fraction.
          EXPECT_LE(p.mask_mismatch, 0.01 * cpu.coverage->object_pixels)
              << Where(o) << " " << p.Describe();
        }
      }
    }
  }
}

// An OBJ file written from a tessellated torus: rasterized by both.
TEST(ObjectParityTest, MeshWithin2Of255) {
  ASSERT_NE(Gl(), nullptr);
  relief::testing::TempDir dir;
  const Mesh torus = TessellateObject(ObjectKind::kTorus, 40);
  {
    std::ofstream obj(dir.File("torus.obj"));
    obj.precision(9);
    for (const auto& p : torus.positions) {
      obj << "v " << p.x << " " << p.y << " " << p.z << "\n";
    }
    for (const auto& n : torus.normals) {
      obj << "vn " << n.x << " " << n.y << " " << n.z << "\n";
    }
    for (const auto& t : torus.uvs) obj << "vt " << t.x << " " << t.y << "\n";
    for (size_t i = 0; i < torus.indices.size(); i += 3) {
      obj << "f";
      for (int k = 0; k < 3; ++k) {
        const uint32_t j = torus.indices[i + k] + 1;
        obj << " " << j << "/" << j << "/" << j;
      }
      obj << "\n";
    }
  }
  const TexturePtr plaster = Plaster();
  for (Mode mode : kModes) {
    for (Mapping mapping : {Mapping::kOrthographic, Mapping::kUv}) {
      for (CameraKind camera :
           {CameraKind::kOrthographic, CameraKind::kPerspective}) {
        RenderOptions o;
        o.scene.object = ObjectKind::kMesh;
        o.scene.mesh_path = dir.File("torus.obj");
        o.scene.width = 150;
        o.scene.height = 150;
        o.scene.rotate_x_deg = 35;
        o.scene.rotate_y_deg = -20;
        o.scene.theta_deg = 50;
        o.scene.phi_deg = 120;
        o.scene.mapping = mapping;
        o.scene.camera = camera;
        o.shading.mode = mode;
        const RenderResult cpu = Cpu(plaster, o);
        const RenderResult gl = OnGl(plaster, o);
        const Parity p = CompareRenders(gl, cpu, 2);
        EXPECT_GT(p.compared, 2000) << Where(o);
        EXPECT_GE(p.within_2, 0.995) << Where(o) << " " << p.Describe();
      }
    }
  }
}

TEST(RenderTest, SupersamplingAndTilesMatchTheCpu) {
  ASSERT_NE(Gl(), nullptr);
  const TexturePtr plaster = Plaster();
  RenderOptions o;
  o.scene.object = ObjectKind::kSphere;
  o.scene.width = 90;
  o.scene.height = 70;
  o.scene.supersample = 3;
  o.scene.theta_deg = 60;
  o.shading.mode = Mode::k25D;
  Parity p = CompareRenders(OnGl(plaster, o), Cpu(plaster, o), 2);
  EXPECT_GE(p.within_2, 0.995) << p.Describe();
  EXPECT_LE(p.max_8bit, 3) << p.Describe();
  // Wider than one 2048-sample tile: the tiles join seamlessly.
  o.scene.object = ObjectKind::kCylinder;
  o.scene.width = 2100;
  o.scene.height = 40;
  o.scene.supersample = 1;
  p = CompareRenders(OnGl(plaster, o), Cpu(plaster, o), 2);
  EXPECT_GE(p.within_2, 0.995) << p.Describe();
  // The plane contract of a texture wider than a tile.
  const TexturePtr wide = Noise(2300, 9, 4);
  o = RenderOptions{};
  o.scene.theta_deg = 30;
  p = CompareRenders(OnGl(wide, o), Cpu(wide, o), 0);
  EXPECT_EQ(p.max_8bit, 0) << p.Describe();
}

TEST(RenderTest, MaskAndBackground) {
  ASSERT_NE(Gl(), nullptr);
  const TexturePtr plaster = Plaster();
  RenderOptions o;
  o.scene.object = ObjectKind::kTorus;
  o.scene.width = 64;
  o.scene.height = 64;
  o.scene.background = 0.25;
  const RenderResult gl = OnGl(plaster, o);
  const RenderResult cpu = Cpu(plaster, o);
  EXPECT_FLOAT_EQ(gl.pixels[0], 0.25f);
  EXPECT_EQ(gl.mask()[0], 0);
  EXPECT_EQ(gl.mask()[32 * 64 + 32], 0);  // the hole
  EXPECT_NEAR(double(gl.coverage->object_pixels),
              double(cpu.coverage->object_pixels),
              0.01 * cpu.coverage->object_pixels);
}

// Mip-mapped A and B filter the 2.5d result exactly where theta is constant
// over the footprint: a plane minified 4 times equals the CPU's 4 x 4
// supersampling (which averages the same 16 texels) except where the clamp
// acts; remapping a filtered t does not.
TEST(MipmapTest, FilteredABEqualsSupersamplingOnAMinifiedPlane) {
  ASSERT_NE(Gl(), nullptr);
  const TexturePtr plaster = Plaster();  // 512 x 512
  for (Mode mode : {Mode::kDiffuse, Mode::k25D, Mode::kWarp}) {
    RenderOptions o;
    o.scene.width = 128;   // the view's height spans the texture: 4 texels
    o.scene.height = 128;  // per pixel
    o.scene.theta_deg = 40;
    o.shading.mode = mode;
    o.shading.s = 0.3;
    RenderOptions reference = o;
    reference.scene.supersample = 4;
    const RenderResult ss = Cpu(plaster, reference);
    GlRenderOptions mip;
    mip.filter = Filter::kMipmap;
    const RenderResult gl = OnGl(plaster, o, mip);
    const Parity p = CompareRenders(gl, ss, 0);
    EXPECT_LE(p.max_float, 0.01) << ModeName(mode) << " " << p.Describe();
    if (mode != Mode::k25D) continue;
    // Remapping the 4 x 4 mean of t instead: visibly different.
    const double m = plaster->Median();
    const double theta = 40 * M_PI / 180;
    double worst = 0;
    for (int y = 0; y < 128; ++y) {
      for (int x = 0; x < 128; ++x) {
        double mean_t = 0;
        for (int j = 0; j < 4; ++j) {
          for (int i = 0; i < 4; ++i) {
            mean_t += plaster->gray()[size_t(4 * y + j) * 512 + 4 * x + i];
          }
        }
        mean_t /= 16;
        const double remapped =
            Shade25D(mean_t, theta, m, 0.3, Profile::kPaper);
        worst = std::max(worst, std::abs(remapped - ss.pixels[y * 128 + x]));
      }
    }
    EXPECT_GT(worst * 255, 5.0);
  }
}

TEST(MipmapTest, UnminifiedPixelsAreExactlyNearest) {
  ASSERT_NE(Gl(), nullptr);
  const TexturePtr plaster = Plaster();
  RenderOptions o;
  o.scene.object = ObjectKind::kSphere;  // unrotated, orthographic mapping:
  o.scene.width = 600;                   // < 1 texel per pixel everywhere
  o.scene.height = 600;
  o.shading.mode = Mode::k25D;
  GlRenderOptions mip;
  mip.filter = Filter::kMipmap;
  const Parity p = CompareRenders(OnGl(plaster, o, mip), OnGl(plaster, o), 0);
  EXPECT_EQ(p.max_float, 0.0) << p.Describe();
  // Colour textures: per-channel tables, the same rule.
  const TexturePtr color = ColorNoise(64, 64);
  o.scene.width = 200;
  o.scene.height = 200;
  o.scene.rotate_x_deg = 60;
  for (Mode mode : {Mode::kWarp, Mode::kDiffuse, Mode::k25D}) {
    o.shading.mode = mode;
    const RenderResult filtered = OnGl(color, o, mip);
    const RenderResult nearest = OnGl(color, o);
    EXPECT_EQ(filtered.channels, 3);
    // Foreshortened at the rim: filtered there, and still close on average.
    double sum = 0;
    for (size_t i = 0; i < filtered.pixels.size(); ++i) {
      sum += std::abs(filtered.pixels[i] - nearest.pixels[i]);
    }
    EXPECT_GT(sum, 0.0) << ModeName(mode);
    EXPECT_LT(sum / filtered.pixels.size(), 0.1) << ModeName(mode);
  }
}

TEST(CacheTest, ARendererKeepsItsTablesInTheCallersCaches) {
  ASSERT_NE(Gl(), nullptr);  // the shared context, current
  Caches caches;
  std::string error;
  std::unique_ptr<GlRenderer> gl = GlRenderer::Create(&error, &caches);
  ASSERT_TRUE(gl) << error;
  RenderOptions o;
  o.scene.object = ObjectKind::kSphere;
  o.scene.width = 16;
  o.scene.height = 16;
  o.shading.mode = Mode::k25D;
  RenderResult r;
  ASSERT_TRUE(gl->Render(Noise(16, 16, 5), o, {}, &r, &error)) << error;
  // The texture's base (t) tables and its 2.5d tables.
  EXPECT_EQ(caches.tables().size(), 2u);
  caches.Clear();
  EXPECT_EQ(caches.tables().size(), 0u);
}

TEST(CacheTest, TexturesUploadedOnceTablesOnlyWhenTheirParametersChange) {
  GlRenderer* gl = Gl();
  ASSERT_NE(gl, nullptr);
  const TexturePtr texture = Noise(40, 30, 77);
  const GlCounters before = gl->counters();
  RenderOptions o;
  o.scene.object = ObjectKind::kSphere;
  o.scene.width = 32;
  o.scene.height = 32;
  o.shading.mode = Mode::k25D;
  RenderResult r;
  std::string error;
  auto render = [&] {
    ASSERT_TRUE(gl->Render(texture, o, {}, &r, &error)) << error;
  };
  render();
  for (double theta : {10.0, 50.0, 130.0}) {  // the light: nothing uploaded
    o.scene.theta_deg = theta;
    o.scene.rotate_y_deg = theta;
    render();
  }
  o.shading.mode = Mode::kDiffuse;
  render();
  o.shading.mode = Mode::k25D;
  render();
  EXPECT_EQ(gl->counters().texture_uploads - before.texture_uploads, 1);
  EXPECT_EQ(gl->counters().table_uploads - before.table_uploads, 1);
  o.shading.s = 0.5;  // s: the A/B table again
  render();
  EXPECT_EQ(gl->counters().table_uploads - before.table_uploads, 2);
  o.shading.fiducial.kind = Fiducial::Kind::kMean;  // the fiducial: again
  render();
  EXPECT_EQ(gl->counters().table_uploads - before.table_uploads, 3);
  o.shading.roughness = 0.5;  // 2.5d does not depend on it
  render();
  EXPECT_EQ(gl->counters().table_uploads - before.table_uploads, 3);
  o.shading.mode = Mode::kBlackshot;
  render();
  o.shading.roughness = 0.7;
  render();
  EXPECT_EQ(gl->counters().table_uploads - before.table_uploads, 5);
  EXPECT_EQ(gl->counters().texture_uploads - before.texture_uploads, 1);
  // Programs: one per (mode, object, filter, colour) used, compiled once.
  const int programs = gl->counters().programs_compiled;
  o.shading.mode = Mode::kDiffuse;
  render();
  render();
  EXPECT_EQ(gl->counters().programs_compiled, programs);
}

TEST(DrawTest, DrawIntoATargetEqualsRender) {
  GlRenderer* gl = Gl();
  ASSERT_NE(gl, nullptr);
  const TexturePtr plaster = Plaster();
  RenderOptions o;
  o.scene.object = ObjectKind::kCylinder;
  o.scene.width = 80;
  o.scene.height = 60;
  o.scene.rotate_x_deg = 20;
  std::string error;
  auto target = GlTarget::Create(80, 60, TargetFormat::kFloat32, &error);
  ASSERT_TRUE(target) << error;
  ASSERT_TRUE(gl->Draw(plaster, o, {}, target.get(), &error)) << error;
  std::vector<float> rgba;
  ASSERT_TRUE(target->ReadRgba(&rgba, &error)) << error;
  const RenderResult r = OnGl(plaster, o);
  for (size_t i = 0; i < r.pixels.size(); ++i) {
    ASSERT_EQ(rgba[4 * i], r.pixels[i]) << i;
    ASSERT_EQ(rgba[4 * i + 3] > 0.5f, r.mask()[i] != 0) << i;
  }
  // An 8-bit target holds round(255 v).
  auto target8 = GlTarget::Create(80, 60, TargetFormat::kUnorm8, &error);
  ASSERT_TRUE(target8) << error;
  ASSERT_TRUE(gl->Draw(plaster, o, {}, target8.get(), &error)) << error;
  ASSERT_TRUE(target8->ReadRgba(&rgba, &error)) << error;
  int worst = 0;
  for (size_t i = 0; i < r.pixels.size(); ++i) {
    worst = std::max(worst, int(std::abs(std::lround(255 * rgba[4 * i]) -
                                         std::lround(255 * r.pixels[i]))));
  }
  EXPECT_LE(worst, 1);
}

TEST(ErrorTest, BadInputComesBackAsValues) {
  GlRenderer* gl = Gl();
  ASSERT_NE(gl, nullptr);
  const TexturePtr plaster = Plaster();
  RenderOptions o;
  RenderResult r;
  std::string error;
  o.shading.s = 2;
  EXPECT_FALSE(gl->Render(plaster, o, {}, &r, &error));
  EXPECT_NE(error.find("s ="), std::string::npos) << error;
  EXPECT_FALSE(gl->CheckInput(plaster, o, {}, &error));
  o.shading.s = 0.09;
  o.scene.object = ObjectKind::kMesh;
  o.scene.mesh_path = "/nonexistent/none.obj";
  EXPECT_FALSE(gl->CheckInput(plaster, o, {}, &error));
  EXPECT_NE(error.find("none.obj"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  EXPECT_FALSE(gl->Render(plaster, o, {}, &r, &error));
  o.scene.object = ObjectKind::kPlane;
  GlRenderOptions bad;
  bad.tessellation_segments = 2;
  EXPECT_FALSE(gl->Render(plaster, o, bad, &r, &error));
  EXPECT_FALSE(GlTarget::Create(0, 10, TargetFormat::kFloat32, &error));
  EXPECT_FALSE(GlTarget::Create(1 << 20, 10, TargetFormat::kFloat32, &error));
  EXPECT_NE(error.find("GL's limit"), std::string::npos) << error;
  // A mesh with indices out of range.
  auto broken = std::make_shared<Mesh>();
  broken->positions = {{0, 0, 0}};
  broken->normals = {{0, 0, 1}};
  broken->uvs = {{0, 0}};
  broken->indices = {0, 1, 2};
  GlRenderOptions with_mesh;
  with_mesh.mesh = broken;
  o.scene.object = ObjectKind::kMesh;
  o.scene.mesh_path = "generated";
  EXPECT_FALSE(gl->Render(plaster, o, with_mesh, &r, &error));
  EXPECT_NE(error.find("out of range"), std::string::npos) << error;
  EXPECT_TRUE(internal::CheckGlError("after the errors", &error)) << error;
  // And the renderer still works.
  o = RenderOptions{};
  EXPECT_TRUE(gl->Render(plaster, o, {}, &r, &error)) << error;
}

TEST(FilterTest, Names) {
  EXPECT_EQ(ParseFilter("nearest"), Filter::kNearest);
  EXPECT_EQ(ParseFilter("mipmap"), Filter::kMipmap);
  EXPECT_FALSE(ParseFilter("linear"));
  EXPECT_EQ(FilterName(Filter::kMipmap), "mipmap");
}

// The parity study behind the numbers of docs/GL.md: every object and mode
// at 512 x 512 over theta = 0, 20, ..., 180 in three views (orthographic,
// rotated 30,40; UV mapping, rotated -50,70; perspective, rotated 10,20),
// ray cast and tessellated (512 segments). Slow; run with
//   gl_renderer_test --gtest_also_run_disabled_tests
//     --gtest_filter='*ParityStudy*'
TEST(ParityStudy, DISABLED_ObjectsModesThetaSweep512) {
  ASSERT_NE(Gl(), nullptr);
  const TexturePtr plaster = Plaster();
  struct View {
    double rx, ry;
    Mapping mapping;
    CameraKind camera;
  };
  const View views[] = {
      {30, 40, Mapping::kOrthographic, CameraKind::kOrthographic},
      {-50, 70, Mapping::kUv, CameraKind::kOrthographic},
      {10, 20, Mapping::kOrthographic, CameraKind::kPerspective}};
  std::printf("%-9s %-10s %-9s %7s %9s %9s %11s %11s\n", "object", "mode",
              "geometry", "renders", "pixels", "max/255", "worst<=2", "all<=2");
  // The built-in knot as an OBJ file: a mesh, rasterized by both.
  relief::testing::TempDir dir;
  std::string error;
  ASSERT_TRUE(
      WriteObjMesh(*BuiltinMesh("knot", &error), dir.File("knot.obj"), &error))
      << error;
  for (ObjectKind object : {ObjectKind::kCylinder, ObjectKind::kSphere,
                            ObjectKind::kTorus, ObjectKind::kMesh}) {
    for (Mode mode : kModes) {
      for (Geometry geometry : {Geometry::kRayCast, Geometry::kTessellated}) {
        if (object == ObjectKind::kMesh && geometry == Geometry::kTessellated) {
          continue;
        }
        GlRenderOptions g;
        g.geometry = geometry;
        g.tessellation_segments = 512;
        int renders = 0;
        int64_t pixels = 0, ok = 0;
        double worst = 0, min_within = 1;
        for (const View& v : views) {
          for (double theta = 0; theta <= 180; theta += 20) {
            RenderOptions o;
            o.scene.object = object;
            o.scene.mesh_path = dir.File("knot.obj");
            o.scene.width = 512;
            o.scene.height = 512;
            o.scene.rotate_x_deg = v.rx;
            o.scene.rotate_y_deg = v.ry;
            o.scene.mapping = v.mapping;
            o.scene.camera = v.camera;
            o.scene.theta_deg = theta;
            o.scene.phi_deg = 30;
            o.shading.mode = mode;
            const Parity p =
                CompareRenders(OnGl(plaster, o, g), Cpu(plaster, o), 2);
            ++renders;
            pixels += p.compared;
            ok += int64_t(std::llround(p.within_2 * p.compared));
            worst = std::max(worst, p.max_float);
            min_within = std::min(min_within, p.within_2);
          }
        }
        std::printf("%-9s %-10s %-9s %7d %9lld %9.3f %11.6f %11.6f\n",
                    std::string(ObjectName(object)).c_str(),
                    std::string(ModeName(mode)).c_str(),
                    object == ObjectKind::kMesh      ? "obj-knot"
                    : geometry == Geometry::kRayCast ? "ray-cast"
                                                     : "tess-512",
                    renders, static_cast<long long>(pixels), worst, min_within,
                    double(ok) / pixels);
      }
    }
  }
}

}  // namespace
}  // namespace relief::stimuli::gl
