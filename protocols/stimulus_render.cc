#include "relief/protocols/stimulus_render.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <cmath>
#include <map>
#include <mutex>
#include <tuple>

#include "internal/sha256.h"
#include "relief/stimuli/reference.h"
#include "relief/stimuli/rough_surface.h"
#include "relief/stimuli/scene.h"
#include "relief/stimuli/texture.h"

namespace relief::protocols {

using stimuli::Mode;

namespace {

class CpuBackend : public ImageBackend {
 public:
  explicit CpuBackend(stimuli::Caches* caches) : renderer_(caches) {}
  bool Render(const stimuli::TexturePtr& texture,
              const stimuli::RenderOptions& options,
              stimuli::RenderResult* result, std::string* error) override {
    return renderer_.Render(texture, options, result, error);
  }

 private:
  stimuli::Renderer renderer_;
};

// `physical` stimuli (the rough surfaces of
// docs/REFERENCE.md at the trial's theta) are
// checked and rendered here, and only here: the preset's height field
// (seeded by spec.surface_seed) rendered by stimuli::ReferenceRenderer with
// the built-in textures' options (stimuli::BuiltinReferenceOptions) at the
// spec's theta and phi, one pixel per texel, and the spec's patch cut from
// it at its offset (the field is periodic). Fields and renders are kept in
// the renderer's stimuli::Caches (surfaces() per (preset, seed),
// references() per (preset, seed, theta, phi)): a protocol's physical
// references are few and reused across trials.
constexpr double kMaxPhysicalTheta = 89.5;

Status CheckPhysical(const StimulusSpec& spec) {
  if (spec.object != "plane") {
    return Status::InvalidInput("physical stimuli are planes only (object '" +
                                spec.object + "')");
  }
  if (!stimuli::ParsePreset(spec.surface_preset)) {
    return Status::InvalidInput("physical stimulus: surface preset '" +
                                spec.surface_preset + "' is not low or high");
  }
  if (!(spec.theta_deg >= 0 && spec.theta_deg <= kMaxPhysicalTheta) ||
      !std::isfinite(spec.phi_deg)) {
    std::ostringstream os;
    os << "physical stimulus: theta " << spec.theta_deg
       << " degrees is outside [0, " << kMaxPhysicalTheta
       << "] (the reference's march grows as cot theta shrinks)";
    return Status::InvalidInput(os.str());
  }
  if (spec.width_px < 1 || spec.height_px < 1 || spec.width_px > 16384 ||
      spec.height_px > 16384) {
    return Status::InvalidInput(
        "physical stimulus: size " + std::to_string(spec.width_px) + "x" +
        std::to_string(spec.height_px) + " is outside [1, 16384]");
  }
  return Status::Ok();
}

std::shared_ptr<const stimuli::ReferenceResult> PhysicalRender(
    stimuli::Caches& caches, stimuli::SurfacePreset preset, uint64_t seed,
    double theta, double phi, std::string* error) {
  // One render at a time: each is multi-threaded, and a render computed by
  // another caller meanwhile is then found in the cache.
  static std::mutex render_mutex;
  std::lock_guard<std::mutex> lock(render_mutex);
  const auto key = std::make_tuple(int(preset), seed, theta, phi);
  if (auto hit = caches.references().Find(key)) return *hit;
  const std::pair<int, uint64_t> field_key{int(preset), seed};
  std::shared_ptr<const stimuli::HeightField> field;
  if (auto hit = caches.surfaces().Find(field_key)) {
    field = *hit;
  } else {
    stimuli::SurfaceParams params = stimuli::PresetSurface(preset);
    params.seed = seed;
    field = stimuli::HeightField::Generate(params, error);
    if (!field) return nullptr;
    field = caches.surfaces().Insert(field_key, field);
  }
  stimuli::ReferenceRenderer renderer(field);
  stimuli::ReferenceOptions options = stimuli::BuiltinReferenceOptions();
  options.theta_deg = theta;
  options.phi_deg = phi;
  auto result = std::make_shared<stimuli::ReferenceResult>();
  if (!renderer.Render(options, result.get(), error)) return nullptr;
  return caches.references().Insert(key, std::move(result));
}

// The spec's checks fail as kInvalidInput; the preset's field or its
// render (which should not fail once the spec is checked) as kInternal.
Result<RenderedStimulus> RenderPhysical(stimuli::Caches& caches,
                                        const StimulusSpec& spec) {
  RELIEF_RETURN_IF_ERROR(CheckPhysical(spec));
  const stimuli::SurfacePreset preset =
      *stimuli::ParsePreset(spec.surface_preset);
  std::string error;
  const std::shared_ptr<const stimuli::ReferenceResult> ref = PhysicalRender(
      caches, preset, spec.surface_seed, spec.theta_deg, spec.phi_deg, &error);
  if (!ref) return Status::Internal(error);
  RenderedStimulus out;
  const int w = spec.width_px, h = spec.height_px, n = ref->width;
  stimuli::RenderResult& image = out.image;
  image.width = w;
  image.height = h;
  image.channels = 1;
  image.format = stimuli::SampleFormat::kUInt8;
  image.warnings.clear();
  image.pixels.resize(size_t(w) * h);
  auto wrap = [](int64_t v, int m) { return int((v % m + m) % m); };
  for (int y = 0; y < h; ++y) {
    const int sy = wrap(int64_t(y) + spec.offset_y, ref->height);
    for (int x = 0; x < w; ++x) {
      const int sx = wrap(int64_t(x) + spec.offset_x, n);
      image.pixels[size_t(y) * w + x] = ref->pixels[size_t(sy) * n + sx];
    }
  }
  // The surface fills the image.
  image.coverage = stimuli::PixelCoverage::AllObject(image.pixels.size());
  return out;
}

}  // namespace

Result<MappedStimulus> MapStimulus(const StimulusSpec& spec) {
  if (!stimuli::IsShadingModel(spec.mode)) {
    return Status::InvalidInput(std::string(kPhysicalNotTextured));
  }
  MappedStimulus m;
  m.texture_source =
      spec.texture_file.empty() ? spec.texture : spec.texture_file;
  stimuli::SceneOptions& sc = m.options.scene;
  const std::optional<stimuli::ObjectKind> object =
      stimuli::ParseObject(spec.object);
  if (!object) {
    return Status::InvalidInput(
        "object '" + spec.object +
        "' is not plane, cylinder, sphere, torus or an .obj file");
  }
  sc.object = *object;
  if (sc.object == stimuli::ObjectKind::kMesh) {
    sc.mesh_path = spec.object_file.empty() ? spec.object : spec.object_file;
  }
  sc.width = spec.width_px;
  sc.height = spec.height_px;
  sc.texture_scale = spec.texture_scale;
  sc.offset_x = spec.offset_x;
  sc.offset_y = spec.offset_y;
  sc.background = spec.background;
  sc.theta_deg = spec.theta_deg;
  sc.phi_deg = spec.phi_deg;
  stimuli::ShadingParams& sh = m.options.shading;
  sh.mode = spec.mode;
  sh.s = spec.s;
  sh.profile = spec.profile;
  sh.fiducial = spec.fiducial;
  sh.roughness = spec.roughness;
  m.options.threads = 0;
  if (std::string why; !m.options.IsValid(&why)) {
    return Status::InvalidInput(why);
  }
  return m;
}

Status CheckRenderable(const StimulusSpec& spec) {
  if (spec.mode == Mode::kPhysical) return CheckPhysical(spec);
  return MapStimulus(spec).status();
}

std::unique_ptr<ImageBackend> MakeCpuBackend() {
  return std::make_unique<CpuBackend>(nullptr);
}

BackendFactory CpuBackendFactory(stimuli::Caches* caches) {
  return [caches]() -> std::unique_ptr<ImageBackend> {
    return std::make_unique<CpuBackend>(caches);
  };
}

StimulusRenderer::StimulusRenderer(StimulusRendererOptions options)
    : options_(std::move(options)) {
  if (!options_.backend) options_.backend = CpuBackendFactory(options_.caches);
}

StimulusRenderer::~StimulusRenderer() = default;

std::unique_ptr<ImageBackend> StimulusRenderer::Acquire() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!idle_.empty()) {
      std::unique_ptr<ImageBackend> backend = std::move(idle_.back());
      idle_.pop_back();
      return backend;
    }
  }
  return options_.backend();
}

void StimulusRenderer::Release(std::unique_ptr<ImageBackend> backend) {
  std::lock_guard<std::mutex> lock(mutex_);
  idle_.push_back(std::move(backend));
}

Result<RenderedStimulus> StimulusRenderer::Render(const StimulusSpec& spec) {
  RenderedStimulus out;
  RELIEF_RETURN_IF_ERROR(RenderInto(spec, &out));
  return out;
}

Status StimulusRenderer::RenderInto(const StimulusSpec& spec,
                                    RenderedStimulus* out) {
  if (spec.mode == Mode::kPhysical) {
    RELIEF_ASSIGN_OR_RETURN(
        *out, RenderPhysical(stimuli::Caches::Or(options_.caches), spec));
  } else {
    RELIEF_ASSIGN_OR_RETURN(MappedStimulus mapped, MapStimulus(spec));
    mapped.options.threads = options_.threads_per_render;
    stimuli::TextureLoadOptions load;
    load.caches = options_.caches;
    std::string error;
    const stimuli::TexturePtr texture =
        stimuli::LoadTexture(mapped.texture_source, load, &error);
    if (!texture) return Status::InvalidInput(error);
    std::unique_ptr<ImageBackend> backend = Acquire();
    if (!backend) {
      return Status::Internal("the renderer backend could not be created");
    }
    const bool ok =
        backend->Render(texture, mapped.options, &out->image, &error);
    Release(std::move(backend));
    if (!ok) return Status::InvalidInput(error);
  }
  out->statistics =
      stimuli::GrayStatistics(out->image, stimuli::StatisticsOptions{});
  return Status::Ok();
}

RenderedContrast::RenderedContrast(StimulusRenderer* renderer)
    : renderer_(renderer) {}

std::optional<double> RenderedContrast::Contrast(const StimulusSpec& spec) {
  const std::string hash = spec.ContentHash();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = cache_.find(hash);
    if (it != cache_.end()) return it->second;
  }
  const Result<RenderedStimulus> rendered = renderer_->Render(spec);
  std::optional<double> contrast;
  if (rendered.ok()) contrast = rendered->statistics.contrast;
  std::lock_guard<std::mutex> lock(mutex_);
  if (cache_.emplace(hash, contrast).second && rendered.ok()) ++renders_;
  if (!rendered.ok() && first_error_.empty()) {
    first_error_ = rendered.status().message();
  }
  return contrast;
}

int RenderedContrast::renders() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return renders_;
}

std::string RenderedContrast::first_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return first_error_;
}

Result<std::string> FileFingerprint(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return Status::InvalidInput(path + ": cannot read: not a file");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  if (in) bytes << in.rdbuf();
  if (!in || in.bad()) return Status::InvalidInput(path + ": cannot read");
  const std::string content = bytes.str();
  return "bytes=" + std::to_string(content.size()) +
         " sha256=" + internal::Sha256Hex(content);
}

StimulusInputHasher::StimulusInputHasher(std::string context)
    : context_(std::move(context)) {}

Result<std::string> StimulusInputHasher::Fingerprint(const std::string& path) {
  const auto it = fingerprints_.find(path);
  if (it != fingerprints_.end()) return it->second;
  Result<std::string> fingerprint = FileFingerprint(path);
  if (fingerprint.ok()) fingerprints_.emplace(path, *fingerprint);
  return fingerprint;
}

Result<std::string> StimulusInputHasher::Hash(const StimulusSpec& spec) {
  std::string text = spec.CanonicalText();
  text += "renderer_version=" + std::to_string(stimuli::kRendererVersion) +
          "\nmapping_version=" + std::to_string(kStimulusMappingVersion) +
          "\n" + context_ + "\n";
  if (spec.mode != Mode::kPhysical && !spec.texture_file.empty()) {
    RELIEF_ASSIGN_OR_RETURN(const std::string fingerprint,
                            Fingerprint(spec.texture_file));
    text += "texture_file=" + fingerprint + "\n";
  }
  const std::string mesh =
      spec.object_file.empty()
          ? (stimuli::ParseObject(spec.object) == stimuli::ObjectKind::kMesh
                 ? spec.object
                 : std::string())
          : spec.object_file;
  if (!mesh.empty()) {
    RELIEF_ASSIGN_OR_RETURN(const std::string fingerprint, Fingerprint(mesh));
    text += "object_file=" + fingerprint + "\n";
  }
  return internal::Sha256Hex(text).substr(0, 16);
}

}  // namespace relief::protocols
