#include "relief/protocols/stimulus_render.h"

#include <gtest/gtest.h>

#include <thread>

#include "relief/stimuli/image_io.h"
#include "relief/stimuli/rough_surface.h"
#include "relief/stimuli/texture.h"
#include "tests/protocols/test_util.h"

namespace relief::protocols {
namespace {

using stimuli::Fiducial;
using stimuli::Mode;
using stimuli::Profile;

using testing::TempDir;
using testing::WriteFile;

StimulusSpec Spec(Mode mode) {
  StimulusSpec s;
  s.mode = mode;
  s.texture = "builtin:plaster";
  s.object = "plane";
  s.width_px = 48;
  s.height_px = 32;
  s.theta_deg = 40;
  return s;
}

TEST(StimulusRenderTest, MapsEveryField) {
  StimulusSpec s = Spec(Mode::k25D);
  s.texture = "textures/t.png";
  s.texture_file = "/abs/textures/t.png";
  s.object = "meshes/bunny.obj";
  s.object_file = "/abs/meshes/bunny.obj";
  s.s = 0.07;
  s.theta_deg = 63.5;
  s.phi_deg = -30;
  s.width_px = 300;
  s.height_px = 200;
  s.offset_x = 17;
  s.offset_y = 1023;
  s.texture_scale = 2.5;
  s.fiducial = {Fiducial::Kind::kValue, 0.4};
  s.profile = Profile::kSmooth;
  s.roughness = 0.7;
  s.background = 0.25;
  Result<MappedStimulus> mapped = MapStimulus(s);
  ASSERT_TRUE(mapped.ok()) << mapped.status().message();
  MappedStimulus m = *mapped;
  EXPECT_EQ(m.texture_source, "/abs/textures/t.png");
  const stimuli::SceneOptions& sc = m.options.scene;
  EXPECT_EQ(sc.object, stimuli::ObjectKind::kMesh);
  EXPECT_EQ(sc.mesh_path, "/abs/meshes/bunny.obj");
  EXPECT_EQ(sc.width, 300);
  EXPECT_EQ(sc.height, 200);
  EXPECT_EQ(sc.theta_deg, 63.5);
  EXPECT_EQ(sc.phi_deg, -30);
  EXPECT_EQ(sc.offset_x, 17);
  EXPECT_EQ(sc.offset_y, 1023);
  EXPECT_EQ(sc.texture_scale, 2.5);
  EXPECT_EQ(sc.background, 0.25);
  // What a spec does not say keeps the renderer's defaults.
  EXPECT_EQ(sc.camera, stimuli::CameraKind::kOrthographic);
  EXPECT_EQ(sc.mapping, stimuli::Mapping::kOrthographic);
  EXPECT_EQ(sc.rotate_x_deg, 0);
  EXPECT_EQ(sc.rotate_y_deg, 0);
  EXPECT_EQ(sc.supersample, 1);
  const stimuli::ShadingParams& sh = m.options.shading;
  EXPECT_EQ(sh.mode, stimuli::Mode::k25D);
  EXPECT_EQ(sh.s, 0.07);
  EXPECT_EQ(sh.profile, stimuli::Profile::kSmooth);
  EXPECT_EQ(sh.fiducial.kind, stimuli::Fiducial::Kind::kValue);
  EXPECT_EQ(sh.fiducial.value, 0.4);
  EXPECT_EQ(sh.roughness, 0.7);
  EXPECT_EQ(m.options.threads, 0);

  // Built-ins: the texture name itself; built-in objects.
  StimulusSpec b = Spec(Mode::kBlackshot);
  b.object = "torus";
  mapped = MapStimulus(b);
  ASSERT_TRUE(mapped.ok()) << mapped.status().message();
  m = *mapped;
  EXPECT_EQ(m.texture_source, "builtin:plaster");
  EXPECT_EQ(m.options.scene.object, stimuli::ObjectKind::kTorus);
  EXPECT_EQ(m.options.scene.mesh_path, "");
  EXPECT_EQ(m.options.shading.mode, stimuli::Mode::kBlackshot);
}

TEST(StimulusRenderTest, SpecsUseTheRenderersVocabulary) {
  // One vocabulary: a spec's mode, profile and fiducial are the renderer's
  // own values, passed through unchanged; `physical` is no shading model.
  for (Mode mode : stimuli::kShadingModes) {
    StimulusSpec s = Spec(mode);
    s.profile = Profile::kSmooth;
    s.fiducial = Fiducial{Fiducial::Kind::kValue, 0.3};
    const Result<MappedStimulus> m = MapStimulus(s);
    ASSERT_TRUE(m.ok()) << m.status().message();
    EXPECT_EQ(m->options.shading.mode, mode);
    EXPECT_EQ(m->options.shading.profile, Profile::kSmooth);
    EXPECT_EQ(m->options.shading.fiducial, s.fiducial);
  }
  const Result<MappedStimulus> m = MapStimulus(Spec(Mode::kPhysical));
  EXPECT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kInvalidInput);
  EXPECT_EQ(m.status().message(), kPhysicalNotTextured);
}

TEST(StimulusRenderTest, PhysicalIsAPatchOfThePresetReference) {
  // The low preset with its own seed at 40 degrees is builtin:gaussian-low
  // (8-bit): the physical stimulus is its patch at the offset, unquantised.
  StimulusSpec p = Spec(Mode::kPhysical);
  p.surface_preset = "low";
  p.surface_seed = stimuli::PresetSurface(stimuli::SurfacePreset::kLow).seed;
  p.theta_deg = 40;
  p.offset_x = 500;  // wraps around the 512-texel field
  p.offset_y = 7;
  const Status renderable = CheckRenderable(p);
  ASSERT_TRUE(renderable.ok()) << renderable.message();
  const Result<MappedStimulus> m = MapStimulus(p);  // not a texture mapping
  EXPECT_FALSE(m.ok());
  EXPECT_EQ(m.status().message(), kPhysicalNotTextured);
  StimulusRenderer renderer;
  const Result<RenderedStimulus> rendered = renderer.Render(p);
  ASSERT_TRUE(rendered.ok()) << rendered.status().message();
  const RenderedStimulus& out = *rendered;
  ASSERT_EQ(out.image.width, 48);
  ASSERT_EQ(out.image.height, 32);
  EXPECT_EQ(out.image.coverage->object_pixels, 48 * 32);
  std::string error;
  const stimuli::TexturePtr low =
      stimuli::LoadTexture("builtin:gaussian-low", {}, &error);
  ASSERT_TRUE(low) << error;
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 48; ++x) {
      const double texel =
          low->gray()[size_t(y + 7) * 512 + size_t((x + 500) % 512)];
      ASSERT_NEAR(out.image.pixels[size_t(y) * 48 + x], texel, 0.5 / 255 + 1e-7)
          << x << "," << y;
    }
  }
  EXPECT_TRUE(out.statistics.contrast.has_value());
  // Another angle is another image; the same spec again comes from the
  // cache and is identical.
  const Result<RenderedStimulus> again = renderer.Render(p);
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_EQ(again->image.pixels, out.image.pixels);
  p.theta_deg = 70;
  const Result<RenderedStimulus> grazing = renderer.Render(p);
  ASSERT_TRUE(grazing.ok()) << grazing.status().message();
  EXPECT_NE(grazing->image.pixels, out.image.pixels);
  EXPECT_GT(*grazing->statistics.contrast, *out.statistics.contrast);
}

TEST(StimulusRenderTest, BadPhysicalAndBadValuesAreErrorsNotImages) {
  StimulusSpec p = Spec(Mode::kPhysical);
  p.surface_preset = "high";
  p.object = "cylinder";
  Status check = CheckRenderable(p);
  EXPECT_FALSE(check.ok());
  EXPECT_NE(check.message().find("planes only"), std::string::npos)
      << check.message();
  p.object = "plane";
  p.surface_preset = "medium";
  check = CheckRenderable(p);
  EXPECT_FALSE(check.ok());
  EXPECT_NE(check.message().find("'medium'"), std::string::npos)
      << check.message();
  p.surface_preset = "high";
  p.theta_deg = 89.9;
  check = CheckRenderable(p);
  EXPECT_FALSE(check.ok());
  EXPECT_NE(check.message().find("89.9"), std::string::npos) << check.message();
  StimulusRenderer renderer;
  Result<RenderedStimulus> out = renderer.Render(p);
  EXPECT_FALSE(out.ok());
  EXPECT_EQ(out.status().code(), StatusCode::kInvalidInput);
  EXPECT_EQ(out.status().message(), check.message());
  EXPECT_TRUE(CheckRenderable(Spec(Mode::kWarp)).ok());

  StimulusSpec bad = Spec(Mode::k25D);
  bad.s = 1.5;
  Result<MappedStimulus> m = MapStimulus(bad);
  EXPECT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(m.status().message().find("s = 1.5"), std::string::npos)
      << m.status().message();
  EXPECT_FALSE(CheckRenderable(bad).ok());
  bad = Spec(Mode::kDiffuse);
  bad.object = "cube";
  m = MapStimulus(bad);
  EXPECT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(m.status().message().find("cube"), std::string::npos)
      << m.status().message();
  bad = Spec(Mode::kDiffuse);
  bad.texture = "builtin:nothing";
  out = renderer.Render(bad);
  EXPECT_FALSE(out.ok());
  EXPECT_EQ(out.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(out.status().message().find("builtin:nothing"), std::string::npos)
      << out.status().message();
}

TEST(StimulusRenderTest, RendersWhatTheRendererRendersWithStatistics) {
  StimulusSpec s = Spec(Mode::k25D);
  s.object = "cylinder";
  s.offset_x = 5;
  s.offset_y = 700;  // beyond the texture: it repeats
  const Result<MappedStimulus> m = MapStimulus(s);
  ASSERT_TRUE(m.ok()) << m.status().message();
  stimuli::Renderer direct;
  stimuli::RenderResult expected;
  std::string error;
  ASSERT_TRUE(direct.Render(stimuli::LoadTexture("builtin:plaster", {}, &error),
                            m->options, &expected, &error))
      << error;
  StimulusRenderer renderer;
  const Result<RenderedStimulus> rendered = renderer.Render(s);
  ASSERT_TRUE(rendered.ok()) << rendered.status().message();
  const RenderedStimulus& out = *rendered;
  EXPECT_EQ(out.image.pixels, expected.pixels);
  const stimuli::ImageStatistics st =
      stimuli::ComputeStatistics(expected.Gray(), expected.mask(), {});
  EXPECT_EQ(out.statistics.pixels, st.pixels);
  EXPECT_GT(out.statistics.pixels, 0);
  EXPECT_LT(out.statistics.pixels, 48 * 32);  // the cylinder's mask
  EXPECT_EQ(out.statistics.contrast, st.contrast);
  EXPECT_EQ(out.statistics.p50, st.p50);
}

TEST(StimulusRenderTest, ConcurrentRendersEqualSerialOnes) {
  std::vector<StimulusSpec> specs;
  for (Mode mode :
       {Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot, Mode::k25D}) {
    for (double theta : {20.0, 70.0}) {
      StimulusSpec s = Spec(mode);
      s.object = theta > 30 ? "sphere" : "plane";
      s.theta_deg = theta;
      specs.push_back(s);
    }
  }
  StimulusRenderer serial;
  std::vector<std::vector<float>> expected;
  for (const StimulusSpec& s : specs) {
    const Result<RenderedStimulus> out = serial.Render(s);
    ASSERT_TRUE(out.ok()) << out.status().message();
    expected.push_back(out->image.pixels);
  }
  StimulusRenderer shared;
  std::vector<std::thread> threads;
  std::vector<int> mismatches(4, 0);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < 3; ++round) {
        for (size_t i = 0; i < specs.size(); ++i) {
          const size_t k = (i + static_cast<size_t>(t)) % specs.size();
          const Result<RenderedStimulus> out = shared.Render(specs[k]);
          if (!out.ok() || out->image.pixels != expected[k]) {
            ++mismatches[static_cast<size_t>(t)];
          }
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(mismatches, std::vector<int>(4, 0));
}

// RenderInto reuses what `out` holds (relief stimuli keeps one per
// worker): each render equals a fresh one, whatever came before it.
TEST(StimulusRenderTest, RenderIntoAReusedStimulusEqualsAFreshRender) {
  StimulusSpec sphere = Spec(Mode::k25D);
  sphere.object = "sphere";
  sphere.width_px = 40;
  sphere.height_px = 36;
  StimulusSpec plane = Spec(Mode::kDiffuse);
  StimulusSpec physical = Spec(Mode::kPhysical);
  physical.surface_preset = "low";
  physical.surface_seed =
      stimuli::PresetSurface(stimuli::SurfacePreset::kLow).seed;
  StimulusRenderer renderer;
  RenderedStimulus reused;
  for (const StimulusSpec* spec :
       {&sphere, &plane, &physical, &sphere, &plane}) {
    const Status status = renderer.RenderInto(*spec, &reused);
    ASSERT_TRUE(status.ok()) << status.message();
    const Result<RenderedStimulus> fresh = renderer.Render(*spec);
    ASSERT_TRUE(fresh.ok()) << fresh.status().message();
    EXPECT_EQ(reused.image.width, fresh->image.width);
    EXPECT_EQ(reused.image.pixels, fresh->image.pixels);
    EXPECT_EQ(reused.image.mask(), fresh->image.mask());
    EXPECT_EQ(reused.statistics.mean, fresh->statistics.mean);
    EXPECT_EQ(reused.statistics.p50, fresh->statistics.p50);
  }
}

TEST(StimulusRenderTest, ContrastIsMeasuredOncePerDistinctStimulus) {
  StimulusRenderer renderer;
  RenderedContrast measure(&renderer);
  StimulusSpec a = Spec(Mode::k25D);
  StimulusSpec b = Spec(Mode::kDiffuse);
  const Result<RenderedStimulus> out = renderer.Render(a);
  ASSERT_TRUE(out.ok()) << out.status().message();
  const std::optional<double> ca = measure.Contrast(a);
  ASSERT_TRUE(ca.has_value());
  EXPECT_EQ(*ca, *out->statistics.contrast);
  EXPECT_EQ(measure.Contrast(a), ca);
  StimulusSpec a_again = a;
  a_again.texture_file = "";  // not part of the hash
  EXPECT_EQ(measure.Contrast(a_again), ca);
  EXPECT_TRUE(measure.Contrast(b).has_value());
  EXPECT_NE(measure.Contrast(b), ca);
  EXPECT_EQ(measure.renders(), 2);
  EXPECT_EQ(measure.first_error(), "");
  StimulusSpec physical = Spec(Mode::kPhysical);
  physical.object = "cylinder";  // physical stimuli are planes only
  EXPECT_EQ(measure.Contrast(physical), std::nullopt);
  EXPECT_NE(measure.first_error().find("planes only"), std::string::npos);
  EXPECT_EQ(measure.renders(), 2);
}

TEST(StimulusRenderTest, InputHashCoversFileBytesVersionsAndContext) {
  TempDir dir;
  const std::string texture = dir / "t.png";
  std::vector<float> pixels(16 * 16, 0.25f);
  std::string error;
  ASSERT_TRUE(stimuli::WriteImage(texture, 16, 16, 1, pixels.data(),
                                  stimuli::SampleFormat::kUInt8, &error));
  StimulusSpec s = Spec(Mode::kDiffuse);
  s.texture = "t.png";
  s.texture_file = texture;
  Result<std::string> h1 = Status::Internal("unset"), h2 = h1, h3 = h1, h4 = h1;
  {
    StimulusInputHasher hasher("backend=cpu");
    h1 = hasher.Hash(s);
    ASSERT_TRUE(h1.ok()) << h1.status().message();
    EXPECT_EQ(h1->size(), 16u);
    // Computed once per file: a change is seen by a new hasher only.
    pixels[3] = 0.5f;
    ASSERT_TRUE(stimuli::WriteImage(texture, 16, 16, 1, pixels.data(),
                                    stimuli::SampleFormat::kUInt8, &error));
    h2 = hasher.Hash(s);
    ASSERT_TRUE(h2.ok());
    EXPECT_EQ(*h1, *h2);
  }
  StimulusInputHasher hasher("backend=cpu");
  h3 = hasher.Hash(s);
  ASSERT_TRUE(h3.ok());
  EXPECT_NE(*h1, *h3);
  StimulusInputHasher gl("backend=gl");
  h4 = gl.Hash(s);
  ASSERT_TRUE(h4.ok());
  EXPECT_NE(*h3, *h4);
  // The spec's own fields count; the resolved path does not.
  StimulusSpec other = s;
  other.theta_deg = 41;
  h4 = hasher.Hash(other);
  ASSERT_TRUE(h4.ok());
  EXPECT_NE(*h3, *h4);
  const Result<std::string> fingerprint = FileFingerprint(texture);
  ASSERT_TRUE(fingerprint.ok());
  EXPECT_EQ(fingerprint->rfind("bytes=", 0), 0u);
  EXPECT_NE(fingerprint->find(" sha256="), std::string::npos);
  // A missing file is an error naming it.
  s.texture_file = dir / "none.png";
  h4 = hasher.Hash(s);
  EXPECT_FALSE(h4.ok());
  EXPECT_NE(h4.status().message().find("none.png"), std::string::npos);
  EXPECT_FALSE(FileFingerprint(dir.path()).ok());
}

}  // namespace
}  // namespace relief::protocols
