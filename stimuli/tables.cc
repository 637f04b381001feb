#include "relief/stimuli/tables.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <future>
#include <map>
#include <mutex>
#include <tuple>

#include "internal/half.h"
#include "internal/huge_pages.h"
#include "relief/base/check.h"
#include "relief/base/format.h"
#include "relief/base/text.h"
#include "relief/stimuli/caches.h"

namespace relief::stimuli {

namespace {

// out[i] = table[levels[i]]: per-level values spread over the texels of a
// texture built from levels.
template <typename T, typename Level>
void LookUpLevels(const std::vector<Level>& levels, const std::vector<T>& table,
                  std::vector<T>* out) {
  const size_t n = levels.size();
  internal::ReserveHuge(out, n);
  out->resize(n);
  const Level* __restrict in = levels.data();
  const T* __restrict lut = table.data();
  T* __restrict dst = out->data();
  for (size_t i = 0; i < n; ++i) dst[i] = lut[in[i]];
}

// The levels a texture built from levels uses (all 256 of 8 bits; those
// that occur of 16).
std::vector<char> UsedLevels(const Texture& texture) {
  if (!texture.levels8().empty()) return std::vector<char>(256, 1);
  std::vector<char> used(65536, 0);
  for (uint16_t k : texture.levels16()) used[k] = 1;
  return used;
}

// `per_value` of every level a texture built from levels uses (T{} for the
// others): 256 or 65536 values.
template <typename T, typename Fn>
std::vector<T> PerLevel(const Texture& texture, Fn&& per_value) {
  const bool eight = !texture.levels8().empty();
  const int levels = eight ? 256 : 65536;
  const double scale = levels - 1;
  const std::vector<char> used = UsedLevels(texture);
  std::vector<T> table(levels, T{});
  for (int k = 0; k < levels; ++k) {
    // k / scale: the texel's t, as gray() has it.
    if (used[k]) per_value(k / scale, &table[k]);
  }
  return table;
}

// `per_value` of every texel of a texture not built from levels, evaluated
// once per distinct value where the values are those of 8- or 16-bit
// levels (a lookup table over t), else once per texel.
template <typename T, typename Fn>
void ForEachTexelValue(const Texture& texture, Fn&& per_value,
                       std::vector<T>* out, int stride) {
  const std::vector<double>& gray = texture.gray();
  const size_t n = gray.size();
  out->resize(n * stride);
  const bool lut =
      !texture.is_color() && texture.format() != SampleFormat::kFloat;
  if (lut) {
    const int levels = texture.format() == SampleFormat::kUInt8 ? 256 : 65536;
    const double scale = levels - 1;
    std::vector<T> table(size_t(levels) * stride);
    std::vector<char> done(levels, 0);
    std::vector<double> value(levels);  // k / scale, without a division
    for (int k = 0; k < levels; ++k) value[k] = double(k) / scale;
    for (size_t i = 0; i < n; ++i) {
      // A candidate level (the check below rejects a wrong one, which the
      // slow path then computes directly); inline, unlike std::lround.
      const long k = long(gray[i] * scale + 0.5);
      if (k < 0 || k >= levels || value[size_t(k)] != gray[i]) {
        per_value(gray[i], out->data() + i * stride);
        continue;
      }
      if (!done[k]) {
        per_value(gray[i], table.data() + size_t(k) * stride);
        done[k] = 1;
      }
      for (int c = 0; c < stride; ++c) {
        (*out)[i * stride + c] = table[size_t(k) * stride + c];
      }
    }
    return;
  }
  for (size_t i = 0; i < n; ++i) per_value(gray[i], out->data() + i * stride);
}

// `per_texel` where the tables are per texel, else `per_level` looked up
// through the texture's levels into `*expanded`.
template <typename T>
const std::vector<T>& PerTexel(const Texture& texture, bool by_level,
                               const std::vector<T>& per_texel,
                               const std::vector<T>& per_level,
                               std::vector<T>* expanded) {
  if (!by_level) return per_texel;
  expanded->clear();
  if (per_level.empty()) return *expanded;
  if (!texture.levels8().empty()) {
    LookUpLevels(texture.levels8(), per_level, expanded);
  } else {
    LookUpLevels(texture.levels16(), per_level, expanded);
  }
  return *expanded;
}

}  // namespace

const std::vector<float>& ShadingTables::PerTexelT(
    const Texture& texture, std::vector<float>* expanded) const {
  return PerTexel(texture, by_level, t, t_level, expanded);
}

const std::vector<float>& ShadingTables::PerTexelBlackCos(
    const Texture& texture, std::vector<float>* expanded) const {
  return PerTexel(texture, by_level, black_cos, black_cos_level, expanded);
}

const std::vector<uint32_t>& ShadingTables::PerTexelAbHalf(
    const Texture& texture, std::vector<uint32_t>* expanded) const {
  return PerTexel(texture, by_level, ab_half, ab_level, expanded);
}

std::vector<float> ShadingTables::AbFloat(const Texture& texture) const {
  std::vector<uint32_t> expanded;
  const std::vector<uint32_t>& words = PerTexelAbHalf(texture, &expanded);
  std::vector<float> ab(2 * words.size());
  for (size_t i = 0; i < words.size(); ++i) {
    ab[2 * i] = internal::HalfToFloat(uint16_t(words[i] & 0xffff));
    ab[2 * i + 1] = internal::HalfToFloat(uint16_t(words[i] >> 16));
  }
  return ab;
}

std::shared_ptr<const ShadingTables> BuildShadingTables(
    const Texture& texture, const ShadingParams& params) {
  auto tables = std::make_shared<ShadingTables>();
  tables->mode = params.mode;
  tables->width = texture.width();
  tables->height = texture.height();
  // One value per level, none per texel, for a texture built from levels:
  // a new s or roughness costs 256 (or the used of 65536) evaluations, no
  // frame-sized table.
  tables->by_level = texture.has_levels() && !texture.is_color();
  // t of every texel as float (warp, diffuse, blackshot).
  auto assign_t = [&] {
    if (tables->by_level) {
      tables->t_level = PerLevel<float>(
          texture, [](double t, float* out) { *out = static_cast<float>(t); });
    } else {
      tables->t.assign(texture.gray().begin(), texture.gray().end());
    }
  };

  switch (params.mode) {
    case Mode::kWarp:
    case Mode::kDiffuse:
      tables->skip_cos = params.mode == Mode::kWarp ? -2.0f : 0.0f;
      assign_t();
      break;
    case Mode::kBlackshot: {
      tables->skip_cos = 0.0f;
      assign_t();
      const double alpha = params.roughness;
      const auto black = [&](double t, float* out) {
        const double rank = texture.RankAtOrBelow(t);
        // Clipped where f(theta) > rank, i.e. theta > SmithInverse(rank).
        *out = rank >= 1.0
                   ? -2.0f
                   : static_cast<float>(std::cos(SmithInverse(rank, alpha)));
      };
      if (tables->by_level) {
        tables->black_cos_level = PerLevel<float>(texture, black);
      } else {
        ForEachTexelValue(texture, black, &tables->black_cos, 1);
      }
      break;
    }
    case Mode::k25D: {
      const double m = ResolveFiducial(texture, params.fiducial);
      tables->fiducial = m;
      tables->fiducial_usable = m > kMinFiducial;
      if (!tables->fiducial_usable) {
        tables->warnings.push_back(
            texture.name() + ": fiducial m = " + ::relief::FormatShortest(m) +
            " <= 1e-6 has no usable value; 2.5d degrades to diffuse "
            "(Delta = 0)");
      }
      const double max_delta = tables->fiducial_usable ? MaxDelta(params.s) : 0;
      // theta >= 90 deg + max Delta is certainly dark; one float step lower
      // so that rounding never skips a lit pixel.
      tables->skip_cos =
          std::nextafter(static_cast<float>(-std::sin(max_delta)), -2.0f);
      // A and B rounded once, from the double values, to binary16; GL
      // widens the same words to float (AbFloat): every renderer reads
      // the same numbers.
      const auto ab = [&](double t, uint32_t* out) {
        const double d = Delta(t, m, params.s, params.profile);
        *out = uint32_t(internal::DoubleToHalf(t * std::cos(d))) |
               uint32_t(internal::DoubleToHalf(t * std::sin(d))) << 16;
      };
      if (tables->by_level) {
        tables->ab_level = PerLevel<uint32_t>(texture, ab);
      } else {
        ForEachTexelValue(texture, ab, &tables->ab_half, 1);
      }
      break;
    }
    case Mode::kPhysical:
      RELIEF_CHECK(false, "shading tables: 'physical' is not a shading model");
      break;
  }
  if (texture.is_color()) {
    const std::vector<double>& gray = texture.gray();
    const std::vector<float>& rgb = texture.rgb();
    tables->color_gain.resize(rgb.size());
    for (size_t i = 0; i < gray.size(); ++i) {
      for (int c = 0; c < 3; ++c) {
        tables->color_gain[3 * i + c] =
            gray[i] > 0 ? static_cast<float>(rgb[3 * i + c] / gray[i]) : 0.0f;
      }
    }
  }
  return tables;
}

std::shared_ptr<const ShadingTables> GetShadingTables(
    const TexturePtr& texture, const ShadingParams& params, TableCache* cache) {
  using Entry = std::shared_future<std::shared_ptr<const ShadingTables>>;
  TableCache& tables_cache = cache ? *cache : Caches::Default().tables();
  // Only the parameters a mode depends on are part of its key.
  const bool is25d = params.mode == Mode::k25D;
  const bool isblack = params.mode == Mode::kBlackshot;
  const TableKey key{texture->id(),
                     static_cast<int>(params.mode),
                     is25d ? params.s : 0.0,
                     is25d ? static_cast<int>(params.profile) : 0,
                     is25d ? static_cast<int>(params.fiducial.kind) : 0,
                     is25d ? params.fiducial.value : 0.0,
                     isblack ? params.roughness : 0.0};
  // The first caller builds; concurrent callers with the same key (the
  // renders of one stimulus set) wait for it instead of building again.
  std::promise<std::shared_ptr<const ShadingTables>> promise;
  bool build = false;
  const Entry entry = tables_cache.FindOrInsert(
      key, [&promise] { return promise.get_future().share(); }, &build);
  if (!build) return entry.get();
  try {
    auto tables = BuildShadingTables(*texture, params);
    promise.set_value(tables);
    return tables;
  } catch (...) {
    promise.set_exception(std::current_exception());
    tables_cache.Erase(key);
    throw;
  }
}

}  // namespace relief::stimuli
