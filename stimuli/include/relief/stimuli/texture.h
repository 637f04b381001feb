// Textures: the gray values `t` (docs/STIMULI.md "The four modes"), their
// fiducial and quantiles.
//
// A texture holds, for every texel in file order (row 0 is the file's first
// row), its gray value t in [0, 1] computed in double precision from the
// stored sample (8-bit v/255, 16-bit v/65535, float as stored; RGB reduced
// with the Rec. 709 weights on the stored values). Colour textures also keep
// their channels so that a shaded texel can be scaled by t'/t. Alpha is
// ignored. The median, mean and quantile function are computed once, on
// first use, and cached (thread-safe).
#ifndef RELIEF_STIMULI_TEXTURE_H_
#define RELIEF_STIMULI_TEXTURE_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace relief::stimuli {

class Caches;

/// How a texture's samples were stored; outputs keep it where the file
/// format allows (docs/STIMULI.md "Scenes", outputs).
enum class SampleFormat { kUInt8, kUInt16, kFloat };

/// Rec. 709 luma of stored values, in double precision (docs/STIMULI.md "The
/// four modes").
inline double Luma709(double r, double g, double b) {
  return 0.2126 * r + 0.7152 * g + 0.0722 * b;
}

struct TextureLoadOptions {
  /// Decode sRGB-encoded 8/16-bit samples to linear before use (`--linear`;
  /// docs/STIMULI.md "The four modes"; off by default, values are used as
  /// stored).
  bool decode_srgb = false;
  /// Files declaring more texels than this are rejected before any pixel
  /// data is read.
  int64_t max_texels = int64_t{1} << 28;
  /// Largest accepted width or height.
  int max_dimension = 1 << 16;
  /// Keep the texture for later loads of the same source (and take it
  /// from there). False loads anew and keeps nothing (fuzzing, tests).
  bool use_cache = true;
  /// The caches to use (not owned); nullptr: Caches::Default().
  Caches* caches = nullptr;
};

class Texture {
 public:
  /// Builds a gray texture from `gray` (width*height values in [0, 1], file
  /// order). Returns nullptr and sets `error` for bad sizes or values (NaN,
  /// infinite, negative or above 1).
  static std::shared_ptr<const Texture> FromGray(std::string name, int width,
                                                 int height,
                                                 std::vector<double> gray,
                                                 SampleFormat format,
                                                 std::string* error);
  /// Builds a colour texture from interleaved RGB values in [0, 1]; t is
  /// their Rec. 709 luma in double precision.
  static std::shared_ptr<const Texture> FromRgb(std::string name, int width,
                                                int height,
                                                const std::vector<double>& rgb,
                                                SampleFormat format,
                                                std::string* error);

  /// Builds a colour texture from its channels (interleaved RGB in [0, 1],
  /// as floats) and their Rec. 709 luma computed in double precision from
  /// the stored values (what an image loader has at hand: the result equals
  /// FromRgb's on those values); `luma` is checked as FromGray checks.
  static std::shared_ptr<const Texture> FromLumaAndRgb(
      std::string name, int width, int height, std::vector<double> luma,
      std::vector<float> rgb, SampleFormat format, std::string* error);

  /// Builds a gray texture from its stored integer levels (width*height,
  /// file order): t = k / 255 for 8-bit levels, k / 65535 for 16-bit ones,
  /// the values FromGray would be given. The levels are kept as they are
  /// (1 or 2 bytes a texel); gray() is computed from them on first use.
  static std::shared_ptr<const Texture> FromLevels(std::string name, int width,
                                                   int height,
                                                   std::vector<uint8_t> levels,
                                                   std::string* error);
  static std::shared_ptr<const Texture> FromLevels(std::string name, int width,
                                                   int height,
                                                   std::vector<uint16_t> levels,
                                                   std::string* error);

  ~Texture();
  Texture(const Texture&) = delete;
  Texture& operator=(const Texture&) = delete;

  const std::string& name() const { return name_; }
  int width() const { return width_; }
  int height() const { return height_; }
  int64_t texel_count() const { return int64_t{width_} * height_; }
  SampleFormat format() const { return format_; }
  bool is_color() const { return !rgb_.empty(); }
  /// A process-unique id, for caches keyed on the texture.
  uint64_t id() const { return id_; }

  /// t of every texel, file order (for a texture built from levels,
  /// computed on the first call; thread-safe).
  const std::vector<double>& gray() const;
  /// The stored levels of a texture built by FromLevels (8 or 16 bits;
  /// empty otherwise): t of texel i is levels8()[i] / 255.0 or
  /// levels16()[i] / 65535.0. What per-texel work can read instead of
  /// gray() (a lookup table over the levels).
  const std::vector<uint8_t>& levels8() const { return levels8_; }
  const std::vector<uint16_t>& levels16() const { return levels16_; }
  bool has_levels() const { return !levels8_.empty() || !levels16_.empty(); }
  /// Interleaved RGB as float (empty for gray textures).
  const std::vector<float>& rgb() const { return rgb_; }

  /// Median of t (linear interpolation between the two middle values).
  double Median() const;
  /// Mean of t.
  double Mean() const;
  /// Quantile function Q(p), p in [0, 1] (clamped), linear interpolation
  /// between order statistics (numpy's default).
  double Quantile(double p) const;
  /// The largest p with Q(p) <= t: for t >= min, (count(texels <= t) - 1)
  /// / (N - 1); so t < Q(p) exactly when p > RankAtOrBelow(t). Returns -1
  /// for t below every texel. For N = 1 returns 0.
  double RankAtOrBelow(double t) const;
  /// For a texture with levels (has_levels()): the number of texels at or
  /// below each level (256 or 65536 entries), counted once, with the
  /// median and quantiles. Empty where the texels are not all levels.
  const std::vector<int64_t>& CountsAtOrBelowLevels() const;

 private:
  struct Cache;
  Texture() = default;
  static std::shared_ptr<Texture> Make(std::string name, int width, int height,
                                       std::vector<double> gray,
                                       std::vector<float> rgb,
                                       SampleFormat format, std::string* error);
  template <typename Level>
  static std::shared_ptr<const Texture> MakeFromLevels(
      std::string name, int width, int height, std::vector<Level> levels,
      std::string* error);
  const Cache& cache() const;

  std::string name_;
  int width_ = 0;
  int height_ = 0;
  SampleFormat format_ = SampleFormat::kUInt8;
  uint64_t id_ = 0;
  mutable std::vector<double> gray_;  // lazily from the levels, if any
  std::vector<uint8_t> levels8_;
  std::vector<uint16_t> levels16_;
  std::vector<float> rgb_;
  std::unique_ptr<Cache> cache_;
};

using TexturePtr = std::shared_ptr<const Texture>;

/// Loads `source`: either `builtin:NAME` (see BuiltinTextureNames()) or an
/// image file (ReadImageFile: 8-bit, 16-bit or float; 1 to 4
/// channels: gray, gray+alpha, RGB, RGBA). Returns nullptr and a one-line
/// `error` naming the file and what is wrong for missing, unreadable,
/// truncated, zero-size, oversized or non-finite/negative/above-1 inputs;
/// for a file that does not exist the error also lists the built-in
/// textures (BuiltinTextureList()), which need no file. Results are kept in
/// options.caches' texture cache (relief/stimuli/caches.h) per (source,
/// decode_srgb) and, for files, the file's size, modification time and
/// inode, so that a file rewritten under the same path is read again; not
/// when options.use_cache is false. Built-in textures are generated once,
/// in Caches::Default(), and shared with the caller's caches.
TexturePtr LoadTexture(const std::string& source,
                       const TextureLoadOptions& options, std::string* error);

/// Names accepted after `builtin:`.
std::vector<std::string> BuiltinTextureNames();

/// Every built-in texture as a texture source, for help texts and messages:
/// "builtin:gaussian, builtin:plaster, ...".
std::string BuiltinTextureList();

/// Registers a generator for a built-in texture (used by libraries above
/// the core, e.g. the physical reference, to add `builtin:gaussian-low`).
/// The generator must be deterministic; its result is cached.
void RegisterBuiltinTexture(const std::string& name,
                            TexturePtr (*generate)(std::string* error));

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_TEXTURE_H_
