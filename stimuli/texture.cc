#include "relief/stimuli/texture.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <numeric>
#include <optional>

#include "relief/base/format.h"
#include "relief/base/stage_timer.h"
#include "relief/base/text.h"
#include "relief/stimuli/caches.h"
#include "relief/stimuli/image_io.h"

namespace relief::stimuli {

// The sorted texels: for gray textures whose every texel is an exact 8- or
// 16-bit level k / (levels - 1), the count of texels at or below each level
// (a sorted array in a few kilobytes instead of 8 bytes per texel);
// otherwise the sorted values.
struct Texture::Cache {
  std::once_flag once;              // cumulative / sorted
  std::once_flag mean_once;         // mean
  std::once_flag gray_once;         // gray_ from the levels
  std::vector<int64_t> cumulative;  // empty unless levels
  double scale = 0;                 // levels - 1
  std::vector<double> sorted;
  double mean = 0;
  size_t size() const {
    return cumulative.empty() ? sorted.size() : size_t(cumulative.back());
  }
  // The r-th smallest texel (0-based).
  double At(size_t r) const {
    if (cumulative.empty()) return sorted[r];
    const size_t k =
        std::upper_bound(cumulative.begin(), cumulative.end(), int64_t(r)) -
        cumulative.begin();
    return double(k) / scale;
  }
  // The count of texels <= t.
  size_t CountAtOrBelow(double t) const {
    if (cumulative.empty()) {
      return std::upper_bound(sorted.begin(), sorted.end(), t) - sorted.begin();
    }
    // The levels whose value k / scale is <= t: 0 .. lo - 1.
    size_t lo = 0, hi = cumulative.size();
    while (lo < hi) {
      const size_t mid = (lo + hi) / 2;
      if (double(mid) / scale <= t) {
        lo = mid + 1;
      } else {
        hi = mid;
      }
    }
    return lo == 0 ? 0 : size_t(cumulative[lo - 1]);
  }
};

namespace {

std::atomic<uint64_t> next_texture_id{1};

bool ValidSize(int width, int height, std::string* error) {
  if (width <= 0 || height <= 0) {
    *error = "texture size " + std::to_string(width) + "x" +
             std::to_string(height) + " is empty";
    return false;
  }
  return true;
}

std::string DescribeTexel(const std::string& name, int64_t index, int width,
                          double value) {
  return name + ": texel (" + std::to_string(index % width) + ", " +
         std::to_string(index / width) + ") has value " +
         ::relief::FormatShortest(value) + ", outside [0, 1]";
}

}  // namespace

Texture::~Texture() = default;

std::shared_ptr<const Texture> Texture::FromGray(std::string name, int width,
                                                 int height,
                                                 std::vector<double> gray,
                                                 SampleFormat format,
                                                 std::string* error) {
  return Make(std::move(name), width, height, std::move(gray), {}, format,
              error);
}

std::shared_ptr<Texture> Texture::Make(std::string name, int width, int height,
                                       std::vector<double> gray,
                                       std::vector<float> rgb,
                                       SampleFormat format,
                                       std::string* error) {
  if (!ValidSize(width, height, error)) return nullptr;
  if (gray.size() != size_t(width) * size_t(height)) {
    *error = name + ": expected " + std::to_string(size_t(width) * height) +
             " gray values, got " + std::to_string(gray.size());
    return nullptr;
  }
  for (size_t i = 0; i < gray.size(); ++i) {
    const double v = gray[i];
    if (!(v >= 0.0 && v <= 1.0)) {
      *error = DescribeTexel(name, int64_t(i), width, v);
      return nullptr;
    }
  }
  std::shared_ptr<Texture> texture(new Texture());
  texture->name_ = std::move(name);
  texture->width_ = width;
  texture->height_ = height;
  texture->format_ = format;
  texture->id_ = next_texture_id++;
  texture->gray_ = std::move(gray);
  texture->rgb_ = std::move(rgb);
  texture->cache_ = std::make_unique<Cache>();
  return texture;
}

template <typename Level>
std::shared_ptr<const Texture> Texture::MakeFromLevels(
    std::string name, int width, int height, std::vector<Level> levels,
    std::string* error) {
  if (!ValidSize(width, height, error)) return nullptr;
  if (levels.size() != size_t(width) * size_t(height)) {
    *error = name + ": expected " + std::to_string(size_t(width) * height) +
             " levels, got " + std::to_string(levels.size());
    return nullptr;
  }
  std::shared_ptr<Texture> texture(new Texture());
  texture->name_ = std::move(name);
  texture->width_ = width;
  texture->height_ = height;
  texture->id_ = next_texture_id++;
  if constexpr (sizeof(Level) == 1) {
    texture->format_ = SampleFormat::kUInt8;
    texture->levels8_ = std::move(levels);
  } else {
    texture->format_ = SampleFormat::kUInt16;
    texture->levels16_ = std::move(levels);
  }
  texture->cache_ = std::make_unique<Cache>();
  return texture;
}

std::shared_ptr<const Texture> Texture::FromLevels(std::string name, int width,
                                                   int height,
                                                   std::vector<uint8_t> levels,
                                                   std::string* error) {
  return MakeFromLevels(std::move(name), width, height, std::move(levels),
                        error);
}

std::shared_ptr<const Texture> Texture::FromLevels(std::string name, int width,
                                                   int height,
                                                   std::vector<uint16_t> levels,
                                                   std::string* error) {
  return MakeFromLevels(std::move(name), width, height, std::move(levels),
                        error);
}

const std::vector<double>& Texture::gray() const {
  if (!has_levels()) return gray_;
  std::call_once(cache_->gray_once, [this] {
    // k / 255.0 (k / 65535.0), as Image::Value computes it.
    if (!levels8_.empty()) {
      double value[256];
      for (int k = 0; k < 256; ++k) value[k] = k / 255.0;
      gray_.resize(levels8_.size());
      for (size_t i = 0; i < levels8_.size(); ++i) {
        gray_[i] = value[levels8_[i]];
      }
    } else {
      gray_.resize(levels16_.size());
      for (size_t i = 0; i < levels16_.size(); ++i) {
        gray_[i] = levels16_[i] / 65535.0;
      }
    }
  });
  return gray_;
}

std::shared_ptr<const Texture> Texture::FromRgb(std::string name, int width,
                                                int height,
                                                const std::vector<double>& rgb,
                                                SampleFormat format,
                                                std::string* error) {
  if (!ValidSize(width, height, error)) return nullptr;
  const size_t n = size_t(width) * size_t(height);
  if (rgb.size() != 3 * n) {
    *error = name + ": expected " + std::to_string(3 * n) +
             " RGB values, got " + std::to_string(rgb.size());
    return nullptr;
  }
  std::vector<double> gray(n);
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      const double v = rgb[3 * i + c];
      if (!(v >= 0.0 && v <= 1.0)) {
        *error = DescribeTexel(name, int64_t(i), width, v);
        return nullptr;
      }
    }
    gray[i] = Luma709(rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]);
  }
  return Make(std::move(name), width, height, std::move(gray),
              std::vector<float>(rgb.begin(), rgb.end()), format, error);
}

std::shared_ptr<const Texture> Texture::FromLumaAndRgb(
    std::string name, int width, int height, std::vector<double> luma,
    std::vector<float> rgb, SampleFormat format, std::string* error) {
  if (!ValidSize(width, height, error)) return nullptr;
  if (rgb.size() != 3 * luma.size()) {
    *error = name + ": expected " + std::to_string(3 * luma.size()) +
             " RGB values, got " + std::to_string(rgb.size());
    return nullptr;
  }
  return Make(std::move(name), width, height, std::move(luma), std::move(rgb),
              format, error);
}

namespace {

// The count of texels at or below each level.
template <typename Level>
std::vector<int64_t> CumulativeCounts(const std::vector<Level>& levels,
                                      int count) {
  std::vector<int64_t> cumulative(count, 0);
  if constexpr (sizeof(Level) == 1) {
    // Four histograms, so that runs of one level do not serialise on one
    // counter.
    std::vector<uint32_t> part(4 * 256, 0);
    const size_t n = levels.size();
    size_t i = 0;
    for (size_t end = 0; i < n; i = end) {
      // 32-bit counters: at most 2^30 texels between flushes.
      end = std::min(n, i + (size_t{1} << 30));
      size_t j = i;
      for (; j + 4 <= end; j += 4) {
        ++part[levels[j]];
        ++part[256 + levels[j + 1]];
        ++part[512 + levels[j + 2]];
        ++part[768 + levels[j + 3]];
      }
      for (; j < end; ++j) ++part[levels[j]];
      for (int k = 0; k < 256; ++k) {
        cumulative[k] +=
            int64_t{part[k]} + part[256 + k] + part[512 + k] + part[768 + k];
        part[k] = part[256 + k] = part[512 + k] = part[768 + k] = 0;
      }
    }
  } else {
    for (Level k : levels) ++cumulative[k];
  }
  for (int k = 1; k < count; ++k) cumulative[k] += cumulative[k - 1];
  return cumulative;
}

}  // namespace

const Texture::Cache& Texture::cache() const {
  std::call_once(cache_->once, [this] {
    Cache& c = *cache_;
    bool counted = false;
    if (!levels8_.empty()) {
      c.cumulative = CumulativeCounts(levels8_, 256);
      c.scale = 255;
      counted = true;
    } else if (!levels16_.empty()) {
      c.cumulative = CumulativeCounts(levels16_, 65536);
      c.scale = 65535;
      counted = true;
    } else if (format_ != SampleFormat::kFloat && !is_color()) {
      // Integer gray samples: counts per level are exact and linear.
      const int levels = format_ == SampleFormat::kUInt8 ? 256 : 65536;
      const double scale = levels - 1;
      std::vector<int64_t> counts(levels, 0);
      std::vector<double> value(levels);  // k / scale, without a division
      for (int k = 0; k < levels; ++k) value[k] = double(k) / scale;
      counted = true;
      for (double v : gray_) {
        // v in [0, 1]: round half up (inline, unlike std::lround); a
        // wrong candidate fails the check, and the texels are sorted.
        const long k = long(v * scale + 0.5);
        if (k >= levels || value[size_t(k)] != v) {
          counted = false;
          break;
        }
        ++counts[k];
      }
      if (counted) {
        for (int k = 1; k < levels; ++k) counts[k] += counts[k - 1];
        c.cumulative = std::move(counts);
        c.scale = scale;
      }
    }
    if (!counted) {
      c.sorted = gray_;
      std::sort(c.sorted.begin(), c.sorted.end());
    }
  });
  return *cache_;
}

const std::vector<int64_t>& Texture::CountsAtOrBelowLevels() const {
  return cache().cumulative;
}

double Texture::Median() const { return Quantile(0.5); }

double Texture::Mean() const {
  std::call_once(cache_->mean_once, [this] {
    // Summed in file order in long double (a texture built from levels
    // sums the same doubles in the same order).
    long double sum = 0;
    if (!levels8_.empty()) {
      double value[256];
      for (int k = 0; k < 256; ++k) value[k] = k / 255.0;
      for (uint8_t k : levels8_) sum += value[k];
    } else if (!levels16_.empty()) {
      for (uint16_t k : levels16_) sum += k / 65535.0;
    } else {
      for (double v : gray_) sum += v;
    }
    cache_->mean = double(sum / texel_count());
  });
  return cache_->mean;
}

double Texture::Quantile(double p) const {
  const Cache& c = cache();
  const size_t n = c.size();
  p = std::clamp(p, 0.0, 1.0);
  const double h = (n - 1) * p;
  const size_t lo = static_cast<size_t>(std::floor(h));
  if (lo + 1 >= n) return c.At(n - 1);
  const double a = c.At(lo);
  return a + (h - lo) * (c.At(lo + 1) - a);
}

double Texture::RankAtOrBelow(double t) const {
  const Cache& c = cache();
  const size_t count = c.CountAtOrBelow(t);
  if (count == 0) return -1.0;
  if (c.size() == 1) return 0.0;
  return double(count - 1) / double(c.size() - 1);
}

// ---------------------------------------------------------------------------
// Loading.

namespace {

struct BuiltinRegistry {
  std::mutex mutex;
  std::map<std::string, TexturePtr (*)(std::string*)> generators;
};

BuiltinRegistry& Registry() {
  static BuiltinRegistry registry;
  return registry;
}

double SrgbToLinear(double v) {
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

TexturePtr LoadImageFile(const std::string& path,
                         const TextureLoadOptions& options,
                         std::string* error) {
  ImageReadLimits limits;
  limits.max_pixels = options.max_texels;
  limits.max_dimension = options.max_dimension;
  // A texture keeps t as a double per texel and, once its statistics are
  // asked for, a sorted copy; a colour one also its channels as floats.
  limits.extra_bytes_per_pixel = 2 * sizeof(double);
  limits.extra_bytes_per_color_pixel = 3 * sizeof(float);
  Image image;
  if (const Status s = ReadImageFile(path, limits, &image); !s.ok()) {
    *error = s.message();
    return nullptr;
  }
  std::string where;
  if (!ValuesInUnitRange(image, &where)) {
    *error = path + ": texel " + where;
    return nullptr;
  }
  const int nch = image.channels;
  const size_t n = image.pixel_count();
  const bool srgb = options.decode_srgb && image.format != SampleFormat::kFloat;
  // Integer gray (alpha ignored) as stored: the texture keeps the levels.
  if (nch <= 2 && !srgb && image.format != SampleFormat::kFloat) {
    const int width = image.width, height = image.height;
    // The stored samples, without the alpha of gray+alpha.
    auto from_levels = [&](auto levels) {
      if (nch == 2) {
        for (size_t i = 0; i < n; ++i) levels[i] = levels[2 * i];
        levels.resize(n);
        levels.shrink_to_fit();
      }
      image = Image{};
      return Texture::FromLevels(path, width, height, std::move(levels), error);
    };
    if (image.format == SampleFormat::kUInt8) {
      return from_levels(std::move(image.u8));
    }
    return from_levels(std::move(image.u16));
  }
  // RGB, RGBA (the colour channels come first), float and sRGB-decoded
  // gray: values converted in double precision straight from the stored
  // samples.
  auto value = [&](size_t i) {
    const double x = image.Value(i);
    return srgb ? SrgbToLinear(x) : x;
  };
  std::vector<double> gray(n);
  if (nch >= 3) {
    std::vector<float> rgb(3 * n);
    for (size_t i = 0; i < n; ++i) {
      const double r = value(i * nch), g = value(i * nch + 1),
                   b = value(i * nch + 2);
      gray[i] = Luma709(r, g, b);
      rgb[3 * i] = float(r);
      rgb[3 * i + 1] = float(g);
      rgb[3 * i + 2] = float(b);
    }
    const int width = image.width, height = image.height;
    const SampleFormat format = image.format;
    image = Image{};  // the samples are no longer needed
    return Texture::FromLumaAndRgb(path, width, height, std::move(gray),
                                   std::move(rgb), format, error);
  }
  for (size_t i = 0; i < n; ++i) gray[i] = value(i * nch);
  const int width = image.width, height = image.height;
  const SampleFormat format = image.format;
  image = Image{};
  return Texture::FromGray(path, width, height, std::move(gray), format, error);
}

}  // namespace

namespace internal {
void RegisterCoreBuiltinTextures();
}  // namespace internal

namespace {
// The core's built-ins are registered on first use of the registry.
void EnsureCoreBuiltins() {
  static std::once_flag once;
  std::call_once(once, internal::RegisterCoreBuiltinTextures);
}
}  // namespace

std::vector<std::string> BuiltinTextureNames() {
  EnsureCoreBuiltins();
  BuiltinRegistry& registry = Registry();
  std::lock_guard<std::mutex> lock(registry.mutex);
  std::vector<std::string> names;
  for (const auto& [name, generator] : registry.generators) {
    names.push_back(name);
  }
  return names;
}

std::string BuiltinTextureList() {
  std::string out;
  for (const std::string& name : BuiltinTextureNames()) {
    if (!out.empty()) out += ", ";
    out += "builtin:" + name;
  }
  return out;
}

void RegisterBuiltinTexture(const std::string& name,
                            TexturePtr (*generate)(std::string* error)) {
  BuiltinRegistry& registry = Registry();
  std::lock_guard<std::mutex> lock(registry.mutex);
  registry.generators[name] = generate;
}

TexturePtr LoadTexture(const std::string& source,
                       const TextureLoadOptions& options, std::string* error) {
  ::relief::ScopedStage stage("load");
  EnsureCoreBuiltins();

  const std::string prefix = "builtin:";
  const bool builtin = source.rfind(prefix, 0) == 0;
  TextureCache& cache = Caches::Or(options.caches).textures();
  // A file's key has its size, time and inode: a rewritten file is read
  // again (one that cannot be stat'ed is not cached: its load fails).
  std::optional<std::string> key;
  if (options.use_cache) {
    const std::optional<std::string> stamp =
        builtin ? std::optional<std::string>("") : FileStamp(source);
    if (stamp) {
      key = source + (options.decode_srgb ? "\x01srgb\x01" : "\x01stored\x01") +
            *stamp;
      if (std::optional<TexturePtr> hit = cache.Find(*key)) return *hit;
    }
  }
  TexturePtr texture;
  if (builtin && key && &cache != &Caches::Default().textures()) {
    // Built-ins are deterministic: generated once, in the process-wide
    // cache, and shared by every other (so an alias stays the same object).
    TextureLoadOptions shared = options;
    shared.caches = nullptr;
    texture = LoadTexture(source, shared, error);
  } else if (builtin) {
    const std::string name = source.substr(prefix.size());
    TexturePtr (*generate)(std::string*) = nullptr;
    {
      BuiltinRegistry& registry = Registry();
      std::lock_guard<std::mutex> lock(registry.mutex);
      auto it = registry.generators.find(name);
      if (it != registry.generators.end()) generate = it->second;
    }
    if (!generate) {
      *error = "unknown built-in texture '" + source +
               "' (known: " + BuiltinTextureList() + ")";
      return nullptr;
    }
    texture = generate(error);
  } else {
    texture = LoadImageFile(source, options, error);
    std::error_code ec;
    if (!texture && !std::filesystem::exists(source, ec)) {
      // Say what works without a file.
      *error += "; built-in textures: " + BuiltinTextureList();
    }
  }
  if (!texture) return nullptr;
  if (!key) return texture;
  return cache.Insert(*key, std::move(texture));
}

}  // namespace relief::stimuli
