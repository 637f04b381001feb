// The CPU renderer: one object, one texture, one shading mode.
//
// A render is a geometry pass (which samples see the object, their normals
// and texels; cached per scene geometry, independent of light and mode)
// followed by a shading pass over the object samples only, through the
// per-texel tables of the mode (relief/stimuli/tables.h), multi-threaded with
// oneTBB. Samples certainly in attached shadow are set to 0 without
// evaluating the model.
#ifndef RELIEF_STIMULI_RENDERER_H_
#define RELIEF_STIMULI_RENDERER_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "relief/stimuli/caches.h"
#include "relief/stimuli/scene.h"
#include "relief/stimuli/shading.h"
#include "relief/stimuli/statistics.h"
#include "relief/stimuli/texture.h"

namespace relief::stimuli {

namespace internal {
class LevelValues;
}  // namespace internal

/// The version of what this renderer draws: bump it whenever a change makes
/// some render differ (by a single bit of a pixel) from before, so that
/// stimulus sets that cache renders by their inputs (`relief stimuli`)
/// render them again.
inline constexpr int kRendererVersion = 1;

struct RenderOptions {
  SceneOptions scene;
  ShadingParams shading;
  /// Worker threads for the geometry and shading passes; 0 uses every
  /// core.
  int threads = 0;

  bool IsValid(std::string* why) const;
};

/// Which output pixels see the object. Where every pixel wholly does (the
/// plane contract: AllObject), the per-pixel arrays are made only when
/// first asked for, so that a render that needs no mask keeps none.
class PixelCoverage {
 public:
  PixelCoverage() = default;
  PixelCoverage(const PixelCoverage&) = delete;
  PixelCoverage& operator=(const PixelCoverage&) = delete;

  /// `pixels` pixels, every one wholly the object.
  static std::shared_ptr<const PixelCoverage> AllObject(size_t pixels);

  /// Fraction of each pixel's samples that see the object (0 or 1 without
  /// supersampling).
  const std::vector<float>& fraction() const;
  /// 1 for pixels whose every sample sees the object: the mask of
  /// statistics.
  const std::vector<uint8_t>& mask() const;
  /// How many pixels there are (the arrays' size, made or not).
  size_t pixels() const { return all_object_ ? pixels_ : mask_.size(); }
  /// Every pixel wholly the object (mask() all ones).
  bool all_object() const {
    return all_object_ || object_pixels == int64_t(mask_.size());
  }

  /// For the code that builds a coverage (not one made by AllObject).
  std::vector<float>& mutable_fraction() { return fraction_; }
  std::vector<uint8_t>& mutable_mask() { return mask_; }

  /// Pixels whose every sample sees the object.
  int64_t object_pixels = 0;

 private:
  bool all_object_ = false;
  size_t pixels_ = 0;
  mutable std::once_flag fraction_made_, mask_made_;
  mutable std::vector<float> fraction_;
  mutable std::vector<uint8_t> mask_;
};

struct RenderResult {
  int width = 0;
  int height = 0;
  int channels = 1;  // 1 for gray textures, 3 for colour
  /// The texture's sample format, which an output file keeps (docs/STIMULI.md
  /// "Scenes", outputs).
  SampleFormat format = SampleFormat::kUInt8;
  /// Row-major, channels interleaved, unquantised values in [0, 1]; pixels
  /// outside the object hold the background level.
  std::vector<float> pixels;
  /// Which pixels see the object; shared with the cached geometry.
  std::shared_ptr<const PixelCoverage> coverage;
  /// One-line warnings for the user (each reported once per process by
  /// the app).
  std::vector<std::string> warnings;

  const std::vector<uint8_t>& mask() const { return coverage->mask(); }
  /// What WriteImageFile's object_mask takes: null where every pixel is the
  /// object (no mask is stored then), so that no mask need be made.
  const std::vector<uint8_t>* StoredMask() const {
    return coverage->all_object() ? nullptr : &coverage->mask();
  }

  /// Set by the CPU renderer where every pixel is the value of its texel's
  /// level (the plane contract of a gray texture read from an 8- or 16-bit
  /// file; reset by every render): GrayStatistics then counts the
  /// histogram and percentiles from the texture's levels and sums only the
  /// pixels, whose sum and second moment must agree with the levels' (a
  /// stale one, pixels changed since, is found so). Null otherwise.
  std::shared_ptr<const internal::LevelValues> level_values;

  /// Gray value of every pixel (the pixels themselves, or Rec. 709 luma of
  /// RGB).
  std::vector<float> Gray() const;
};

/// The statistics (relief/stimuli/statistics.h) of the gray values of
/// `result` over its mask: ComputeStatistics(result.Gray(), result.mask(),
/// options), without the copy of a gray image's pixels.
ImageStatistics GrayStatistics(const RenderResult& result,
                               const StatisticsOptions& options);

/// Renders scenes, keeping the last geometry and work buffers for the next
/// render. One Renderer per thread: Render is not for concurrent calls on
/// the same object.
class Renderer {
 public:
  /// Meshes and shading tables come from Caches::Default().
  Renderer();
  /// Meshes and shading tables come from `caches` (not owned; must outlive
  /// the renderer; nullptr: Caches::Default()).
  explicit Renderer(Caches* caches);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Renders `texture` under `options`. Returns false and a one-line
  /// `error` for invalid options or an unreadable mesh; never NaN in the
  /// result. Reuses the geometry of the previous render when only the
  /// light, mode, shading parameters or background changed.
  bool Render(const TexturePtr& texture, const RenderOptions& options,
              RenderResult* result, std::string* error);

  /// The output size `options` resolves to for `texture` (the plane
  /// contract's texture size, 512 x 512, or the given size).
  static void ResolveSize(const SceneOptions& scene, const Texture& texture,
                          int* width, int* height);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_RENDERER_H_
