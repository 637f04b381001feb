// From a protocol's StimulusSpec to pixels: the one mapping onto the
// renderer (relief::stimuli) that every command drawing a protocol's stimuli
// uses (`relief stimuli`, the contrast observer of `relief simulate`, the
// full-screen runner), a thread-safe renderer of specs, and the
// image-computable StimulusMeasure.
//
// The mapping, field by field (StimulusSpec -> stimuli::RenderOptions):
//   mode          warp/diffuse/blackshot/2.5d -> ShadingParams::mode;
//                 physical -> the rough-surface reference (stimuli/
//                 reference.h): surface_preset's field seeded by
//                 surface_seed, rendered with BuiltinReferenceOptions() at
//                 theta_deg and phi_deg, one pixel per texel; the
//                 width_px x height_px patch at offset_x/_y (periodic)
//   texture       texture_file when set (the resolved path), else texture
//                 ("builtin:NAME"), loaded with LoadTexture, values as stored
//   object        plane/cylinder/sphere/torus, or a mesh: object_file when
//                 set, else object, as SceneOptions::mesh_path
//   s, profile, fiducial, roughness -> ShadingParams
//   theta_deg, phi_deg, width_px x height_px, offset_x/_y (texels; the
//                 renderer repeats the texture), texture_scale, background
//                 -> SceneOptions
// Everything a spec does not say keeps the renderer's default: orthographic
// camera, orthographic texture mapping, no rotation, no supersampling.
#ifndef RELIEF_PROTOCOLS_STIMULUS_RENDER_H_
#define RELIEF_PROTOCOLS_STIMULUS_RENDER_H_

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "relief/base/status.h"
#include "relief/protocols/observers.h"
#include "relief/protocols/stimulus_spec.h"
#include "relief/stimuli/caches.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/shading.h"
#include "relief/stimuli/statistics.h"

namespace relief::protocols {

/// Bumped whenever this mapping changes the image of some spec (it is part
/// of every stimulus's input hash, with stimuli::kRendererVersion).
inline constexpr int kStimulusMappingVersion = 2;  // 2: physical stimuli

/// MapStimulus's message for `physical` stimuli, which are rendered by the
/// rough-surface reference (StimulusRenderer), not through a texture.
inline constexpr std::string_view kPhysicalNotTextured =
    "physical stimuli are rendered by the rough-surface reference, not "
    "through a texture";

/// What the texture renderer needs to draw a spec.
struct MappedStimulus {
  /// LoadTexture's argument: the resolved file, or "builtin:NAME".
  std::string texture_source;
  stimuli::RenderOptions options;
};

/// Maps `spec` (reads no file); `options.threads` is 0. kInvalidInput with
/// a one-line message for `physical` (kPhysicalNotTextured), an unknown
/// object, or values the renderer rejects (naming the value).
Result<MappedStimulus> MapStimulus(const StimulusSpec& spec);

/// Whether `spec` can be rendered (reads no file): the checks of MapStimulus
/// for texture-mapped modes; for `physical`, a plane, a known surface preset
/// (low or high), theta in [0, 89.5] degrees and a valid size. Commands
/// check a whole set with it before they render or write anything.
/// kInvalidInput with a one-line message (as MapStimulus's) when it cannot.
Status CheckRenderable(const StimulusSpec& spec);

/// A renderer backend: draws a texture under RenderOptions. One instance is
/// used by one thread at a time.
class ImageBackend {
 public:
  virtual ~ImageBackend() = default;
  /// As stimuli::Renderer::Render: false and a one-line `error` on failure.
  virtual bool Render(const stimuli::TexturePtr& texture,
                      const stimuli::RenderOptions& options,
                      stimuli::RenderResult* result, std::string* error) = 0;
};

/// Makes one backend per concurrent caller. The CPU renderer is the
/// default; the app supplies others (the GL backend).
using BackendFactory = std::function<std::unique_ptr<ImageBackend>()>;

/// The CPU renderer (stimuli::Renderer) as a backend, on the process-wide
/// caches (stimuli::Caches::Default()).
std::unique_ptr<ImageBackend> MakeCpuBackend();
/// Makes CPU backends whose meshes and shading tables come from `caches`
/// (not owned; nullptr: the process-wide ones).
BackendFactory CpuBackendFactory(stimuli::Caches* caches);

/// A rendered stimulus and its image statistics (docs/STIMULI.md
/// "Statistics").
struct RenderedStimulus {
  stimuli::RenderResult image;
  /// Over the object's pixels, from the unquantised values, default black
  /// level (2/255).
  stimuli::ImageStatistics statistics;
};

struct StimulusRendererOptions {
  /// Default (empty): CpuBackendFactory(caches).
  BackendFactory backend;
  /// Where textures, physical references (their height fields and renders)
  /// and, with the default backend, meshes and shading tables are kept (not
  /// owned; must outlive the renderer). nullptr: stimuli::Caches::Default().
  stimuli::Caches* caches = nullptr;
  /// RenderOptions::threads of each render: 0 uses every core (through
  /// oneTBB, so concurrent renders share the cores), 1 renders serially.
  int threads_per_render = 0;
};

/// Renders specs; thread-safe. Each concurrent call takes a backend of its
/// own from a pool (one per thread that renders at the same time; each
/// keeps the geometry of its last scene for the next render).
class StimulusRenderer {
 public:
  explicit StimulusRenderer(StimulusRendererOptions options = {});
  ~StimulusRenderer();
  StimulusRenderer(const StimulusRenderer&) = delete;
  StimulusRenderer& operator=(const StimulusRenderer&) = delete;

  /// Renders `spec` and computes its statistics. kInvalidInput with a
  /// one-line message for the texture or mesh that cannot be read, invalid
  /// values, or any other failure of the backend's Render (which does not
  /// say its kind); kInternal when the backend cannot be created or a
  /// checked physical stimulus's surface or reference render fails.
  Result<RenderedStimulus> Render(const StimulusSpec& spec);
  /// The same into `out`, whose buffers (the pixels) are reused where they
  /// are large enough: a caller rendering many stimuli of one size keeps
  /// one RenderedStimulus per thread and faults in no fresh memory per
  /// stimulus. On failure `out` holds nothing of use.
  Status RenderInto(const StimulusSpec& spec, RenderedStimulus* out);

 private:
  std::unique_ptr<ImageBackend> Acquire();
  void Release(std::unique_ptr<ImageBackend> backend);

  StimulusRendererOptions options_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<ImageBackend>> idle_;
};

/// The image-computable observer's measure: the contrast (docs/STIMULI.md
/// "Statistics") of a spec
/// rendered by `renderer`, cached by ContentHash() so that each distinct
/// stimulus is rendered once. Thread-safe.
class RenderedContrast : public StimulusMeasure {
 public:
  /// `renderer` is not owned and must outlive this object.
  explicit RenderedContrast(StimulusRenderer* renderer);

  /// nullopt when p50 = 0 or when the stimulus cannot be rendered (then
  /// first_error() says why).
  std::optional<double> Contrast(const StimulusSpec& spec) override;

  /// Distinct stimuli rendered so far.
  int renders() const;
  /// The first render error ("" if none).
  std::string first_error() const;

 private:
  StimulusRenderer* renderer_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, std::optional<double>> cache_;
  int renders_ = 0;
  std::string first_error_;
};

/// Identifies a file's bytes: "bytes=SIZE sha256=HEX". kInvalidInput with
/// a one-line message naming the file when it cannot be read.
Result<std::string> FileFingerprint(const std::string& path);

/// The hash of everything that changes a stimulus file: the spec's
/// canonical text, the bytes of its texture and mesh files (a fingerprint
/// computed once per file and cached), stimuli::kRendererVersion,
/// kStimulusMappingVersion, and the caller's `context` (backend, output
/// format). Thread-compatible (one hasher per thread, or external locking).
class StimulusInputHasher {
 public:
  explicit StimulusInputHasher(std::string context);
  /// 16 hex digits of a SHA-256. kInvalidInput with a one-line message
  /// naming the file when an asset file cannot be read.
  Result<std::string> Hash(const StimulusSpec& spec);

 private:
  Result<std::string> Fingerprint(const std::string& path);
  std::string context_;
  std::unordered_map<std::string, std::string> fingerprints_;
};

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_STIMULUS_RENDER_H_
