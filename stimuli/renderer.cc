#include "relief/stimuli/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "internal/geometry.h"
#include "internal/huge_pages.h"
#include "internal/kernels.h"
#include "internal/level_statistics.h"
#include "internal/level_values.h"
#include "internal/threads.h"
#include "relief/base/check.h"
#include "relief/base/stage_timer.h"
#include "relief/stimuli/mesh.h"
#include "relief/stimuli/tables.h"

namespace relief::stimuli {

bool RenderOptions::IsValid(std::string* why) const {
  why = ReasonSink(why);
  if (!scene.IsValid(why) || !shading.IsValid(why)) return false;
  if (threads < 0 || threads > 1024) {
    *why = "threads = " + std::to_string(threads) + " is outside [0, 1024]";
    return false;
  }
  return true;
}

std::vector<float> RenderResult::Gray() const {
  if (channels == 1) return pixels;
  std::vector<float> gray(size_t(width) * height);
  for (size_t i = 0; i < gray.size(); ++i) {
    gray[i] =
        float(Luma709(pixels[3 * i], pixels[3 * i + 1], pixels[3 * i + 2]));
  }
  return gray;
}

std::shared_ptr<const PixelCoverage> PixelCoverage::AllObject(size_t pixels) {
  auto cov = std::make_shared<PixelCoverage>();
  cov->all_object_ = true;
  cov->pixels_ = pixels;
  cov->object_pixels = int64_t(pixels);
  return cov;
}

const std::vector<float>& PixelCoverage::fraction() const {
  if (all_object_) {
    std::call_once(fraction_made_, [&] { fraction_.assign(pixels_, 1.0f); });
  }
  return fraction_;
}

const std::vector<uint8_t>& PixelCoverage::mask() const {
  if (all_object_) {
    std::call_once(mask_made_, [&] { mask_.assign(pixels_, 1); });
  }
  return mask_;
}

namespace internal {

LevelValues::LevelValues(TexturePtr texture,
                         std::shared_ptr<const ShadingTables> tables, Isa isa,
                         const float light[3], const float normal[3])
    : texture_(std::move(texture)),
      tables_(std::move(tables)),
      isa_(isa),
      light_{light[0], light[1], light[2]},
      normal_{normal[0], normal[1], normal[2]} {}

const std::vector<int64_t>& LevelValues::counts() const {
  std::call_once(counts_once_, [&] {
    const std::vector<int64_t>& at_or_below = texture_->CountsAtOrBelowLevels();
    counts_.resize(at_or_below.size());
    for (size_t k = 0; k < counts_.size(); ++k) {
      counts_[k] = at_or_below[k] - (k > 0 ? at_or_below[k - 1] : 0);
    }
  });
  return counts_;
}

const std::vector<float>& LevelValues::values() const {
  std::call_once(values_once_, [&] {
    const size_t levels = texture_->levels8().empty() ? 65536 : 256;
    std::vector<uint32_t> level(levels);
    for (size_t k = 0; k < levels; ++k) level[k] = uint32_t(k);
    const std::vector<float> nx(levels, normal_[0]), ny(levels, normal_[1]),
        nz(levels, normal_[2]);
    KernelTables kt;
    kt.t = tables_->t_level.data();
    kt.ab_half = tables_->ab_level.data();
    kt.black_cos = tables_->black_cos_level.data();
    kt.skip_cos = tables_->skip_cos;
    const KernelInput in{nx.data(), ny.data(), nz.data(), level.data(),
                         levels,    light_[0], light_[1], light_[2]};
    values_.resize(levels);
    ShadeRunIsa(isa_, tables_->mode, kt, in, values_.data());
  });
  return values_;
}

}  // namespace internal

ImageStatistics GrayStatistics(const RenderResult& result,
                               const StatisticsOptions& options) {
  // A render from levels: counted from the texture's levels, summed from
  // the pixels (internal/level_statistics.h).
  if (result.level_values && result.channels == 1 && result.coverage &&
      result.coverage->all_object()) {
    const internal::LevelValues& lv = *result.level_values;
    const Texture& t = lv.texture();
    if (t.width() == result.width && t.height() == result.height) {
      internal::LevelFrame frame;
      frame.values = result.pixels;
      frame.level_value = lv.values();
      frame.level_count = lv.counts();
      std::optional<ImageStatistics> st =
          internal::LevelStatistics(frame, options);
      if (st) return *std::move(st);
    }
  }
  // Every pixel in the object (the plane contract): no mask to read.
  const PixelCoverage& cov = *result.coverage;
  const std::span<const uint8_t> mask =
      cov.all_object() ? std::span<const uint8_t>()
                       : std::span<const uint8_t>(cov.mask());
  if (result.channels == 1) {
    return ComputeStatistics(std::span<const float>(result.pixels), mask,
                             options);
  }
  const std::vector<float> gray = result.Gray();
  return ComputeStatistics(std::span<const float>(gray), mask, options);
}

struct Renderer::Impl {
  Caches* caches = nullptr;  // nullptr: Caches::Default()
  std::string geometry_key;
  std::shared_ptr<const internal::GBuffer> gbuffer;
  std::vector<float> grid;  // supersampled shading buffer, reused
};

namespace {

// Sets every sample of the grid that no span covers to the background.
void FillBackground(const internal::GBuffer& g, int nch, float bg,
                    float* grid) {
  size_t s = 0;
  for (int row = 0; row < g.height; ++row) {
    float* line = grid + size_t(row) * g.width * nch;
    int x = 0;
    while (s < g.spans.size() && g.spans[s].row == row) {
      std::fill(line + size_t(x) * nch, line + size_t(g.spans[s].x0) * nch, bg);
      x = g.spans[s].x0 + g.spans[s].count;
      ++s;
    }
    std::fill(line + size_t(x) * nch, line + size_t(g.width) * nch, bg);
  }
}

// Runs body(begin, end) over [0, count) as parallel ranges of at least
// `grain`, on `threads` threads (1: this one; 0: all).
template <typename Body>
void ParallelRanges(int threads, size_t count, size_t grain, const Body& body) {
  auto run = [&] {
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, count, grain),
        [&](const tbb::blocked_range<size_t>& r) { body(r.begin(), r.end()); });
  };
  if (threads == 1) {
    body(size_t{0}, count);
  } else {
    internal::RunWithThreads(threads, run);
  }
}

// The geometry of `scene`: the cached one when only light, mode or
// background changed since the last render (key in *cached_key).
bool CachedGeometry(const SceneOptions& scene, int width, int height,
                    int threads, const Texture& texture,
                    std::string* cached_key,
                    std::shared_ptr<const internal::GBuffer>* cached,
                    std::shared_ptr<const internal::GBuffer>* g, Caches* caches,
                    std::string* error) {
  const std::string key = internal::GeometryKey(
      scene, width, height, texture.width(), texture.height());
  if (*cached && *cached_key == key) {
    *g = *cached;
    return true;
  }
  std::shared_ptr<const Mesh> mesh;
  if (scene.object == ObjectKind::kMesh) {
    mesh = LoadObjMesh(scene.mesh_path, error, kMaxObjTriangles, true,
                       &Caches::Or(caches).meshes());
    if (!mesh) return false;
  }
  ::relief::ScopedStage stage("geometry");
  // On the render's threads, as the shading pass.
  internal::RunWithThreads(threads, [&] {
    *g = internal::BuildGBuffer(scene, width, height, texture.width(),
                                texture.height(), mesh.get());
  });
  *cached = *g;
  *cached_key = key;
  return true;
}

// Where the tables are per level (ShadingTables::by_level), the kernels get
// each sample's level in place of its texel index.
struct LevelMap {
  const uint8_t* levels8 = nullptr;
  const uint16_t* levels16 = nullptr;
  bool active() const { return levels8 != nullptr || levels16 != nullptr; }
  // The levels of texels [first, first + n).
  void Widen(size_t first, size_t n, uint32_t* out) const {
    if (levels8 != nullptr) {
      const uint8_t* in = levels8 + first;
      for (size_t i = 0; i < n; ++i) out[i] = in[i];
    } else {
      const uint16_t* in = levels16 + first;
      for (size_t i = 0; i < n; ++i) out[i] = in[i];
    }
  }
  void Apply(const uint32_t* texel, size_t n, uint32_t* out) const {
    if (levels8 != nullptr) {
      for (size_t i = 0; i < n; ++i) out[i] = levels8[texel[i]];
    } else {
      for (size_t i = 0; i < n; ++i) out[i] = levels16[texel[i]];
    }
  }
};

// The plane contract: rows of constant normal and consecutive texels
// (wrapped at the texture's edge), in runs of kRun samples. kRun is a
// multiple of every kernel width, so that the same samples go to the
// vector and to the scalar code as in one run per row.
template <typename Parallel, typename ShadeRunFn>
void ShadePlaneContract(const internal::GBuffer& g, const Texture& texture,
                        int width, int height, int nch,
                        const internal::KernelInput& light,
                        const LevelMap& level_map, float* grid,
                        const Parallel& parallel, const ShadeRunFn& shade_run) {
  constexpr int kRun = 1024;
  const std::vector<float> nx(kRun, g.normal[0]), ny(kRun, g.normal[1]),
      nz(kRun, g.normal[2]);
  const int tw = texture.width(), th = texture.height();
  parallel(size_t(height), 4, [&](size_t begin, size_t end) {
    uint32_t texel[kRun];
    std::vector<float> gray;
    for (size_t y = begin; y < end; ++y) {
      const uint32_t row =
          uint32_t((y + size_t(g.shift_y)) % size_t(th)) * uint32_t(tw);
      float* out = grid + y * size_t(width) * nch;
      for (int x0 = 0; x0 < width; x0 += kRun) {
        const int count = std::min(kRun, width - x0);
        uint32_t tx = uint32_t((x0 + g.shift_x) % tw);
        if (level_map.active()) {
          // The run's levels, a contiguous piece of the row at a time.
          for (int i = 0; i < count;) {
            const int piece = std::min(count - i, tw - int(tx));
            level_map.Widen(row + tx, size_t(piece), texel + i);
            i += piece;
            tx = 0;
          }
        } else {
          for (int i = 0; i < count; ++i) {
            texel[i] = row + tx;
            tx = tx + 1 == uint32_t(tw) ? 0 : tx + 1;
          }
        }
        internal::KernelInput in = light;
        in.nx = nx.data();
        in.ny = ny.data();
        in.nz = nz.data();
        in.texel = texel;
        in.count = size_t(count);
        shade_run(in, out + size_t(x0) * nch, &gray);
      }
    }
  });
}

// Every span of the grid's rows; the samples between spans take the
// background.
template <typename Parallel, typename ShadeRunFn>
void ShadeSpans(const internal::GBuffer& g, int nch, float bg,
                const internal::KernelInput& light, const LevelMap& level_map,
                float* grid, const Parallel& parallel,
                const ShadeRunFn& shade_run) {
  FillBackground(g, nch, bg, grid);
  parallel(g.spans.size(), 16, [&](size_t begin, size_t end) {
    std::vector<float> gray;
    std::vector<uint32_t> levels;
    for (size_t s = begin; s < end; ++s) {
      const internal::Span& span = g.spans[s];
      internal::KernelInput in = light;
      in.nx = g.nx + span.first;
      in.ny = g.ny + span.first;
      in.nz = g.nz + span.first;
      in.texel = g.texel + span.first;
      in.count = size_t(span.count);
      if (level_map.active()) {
        levels.resize(in.count);
        level_map.Apply(in.texel, in.count, levels.data());
        in.texel = levels.data();
      }
      shade_run(in, grid + (size_t(span.row) * g.width + span.x0) * nch, &gray);
    }
  });
}

// The box-filtered pixels of the ss x ss supersampled grid.
void BoxFilter(const float* grid, const internal::GBuffer& g, int width,
               int height, int ss, int nch, RenderResult* result) {
  const size_t npix = size_t(width) * height;
  const int per_pixel = ss * ss;
  result->pixels.assign(npix * nch, 0.0f);
  const float inv = 1.0f / per_pixel;
  tbb::parallel_for(0, height, [&](int py) {
    for (int px = 0; px < width; ++px) {
      for (int c = 0; c < nch; ++c) {
        double sum = 0;
        for (int sy = 0; sy < ss; ++sy) {
          const float* src =
              grid + ((size_t(py) * ss + sy) * g.width + size_t(px) * ss) * nch;
          for (int sx = 0; sx < ss; ++sx) sum += src[sx * nch + c];
        }
        result->pixels[(size_t(py) * width + px) * nch + c] = float(sum) * inv;
      }
    }
  });
}

}  // namespace

Renderer::Renderer() : impl_(std::make_unique<Impl>()) {}
Renderer::Renderer(Caches* caches) : impl_(std::make_unique<Impl>()) {
  impl_->caches = caches;
}
Renderer::~Renderer() = default;

void Renderer::ResolveSize(const SceneOptions& scene, const Texture& texture,
                           int* width, int* height) {
  if (scene.width > 0 && scene.height > 0) {
    *width = scene.width;
    *height = scene.height;
  } else if (scene.object == ObjectKind::kPlane) {
    *width = texture.width();
    *height = texture.height();
  } else {
    *width = 512;
    *height = 512;
  }
}

bool Renderer::Render(const TexturePtr& texture, const RenderOptions& options,
                      RenderResult* result, std::string* error) {
  result->level_values.reset();
  if (!options.IsValid(error)) return false;
  const SceneOptions& scene = options.scene;
  int width, height;
  ResolveSize(scene, *texture, &width, &height);
  if (int64_t{width} * height * scene.supersample * scene.supersample >
      (int64_t{1} << 28)) {
    *error = "size " + std::to_string(width) + "x" + std::to_string(height) +
             " with supersample " + std::to_string(scene.supersample) +
             " exceeds 2^28 samples";
    return false;
  }

  std::shared_ptr<const internal::GBuffer> g;
  if (!CachedGeometry(scene, width, height, options.threads, *texture,
                      &impl_->geometry_key, &impl_->gbuffer, &g, impl_->caches,
                      error)) {
    return false;
  }

  std::shared_ptr<const ShadingTables> tables;
  {
    ::relief::ScopedStage stage("tables");
    tables = GetShadingTables(texture, options.shading,
                              &Caches::Or(impl_->caches).tables());
  }
  // Tables per level: the kernels index them by level.
  internal::KernelTables kt;
  LevelMap level_map;
  if (tables->by_level) {
    kt.t = tables->t_level.data();
    kt.ab_half = tables->ab_level.data();
    kt.black_cos = tables->black_cos_level.data();
    if (!texture->levels8().empty()) {
      level_map.levels8 = texture->levels8().data();
    } else {
      level_map.levels16 = texture->levels16().data();
    }
  } else {
    kt.t = tables->t.data();
    kt.ab_half = tables->ab_half.data();
    kt.black_cos = tables->black_cos.data();
  }
  kt.skip_cos = tables->skip_cos;

  const glm::dvec3 l = LightDirection(scene.theta_deg, scene.phi_deg);
  const bool color = texture->is_color();
  const int nch = color ? 3 : 1;
  const int ss = scene.supersample;
  const float bg = float(scene.background);

  result->width = width;
  result->height = height;
  result->channels = nch;
  result->format = texture->format();
  result->warnings = tables->warnings;

  result->coverage = g->coverage;

  // Shade into the sample grid: the output itself without supersampling.
  // Only the gaps between spans take the background.
  std::vector<float>& grid_storage = impl_->grid;
  float* grid;
  const size_t grid_size = size_t(g->width) * g->height * nch;
  if (ss == 1) {
    internal::ReserveHuge(&result->pixels, grid_size);
    result->pixels.resize(grid_size);
    grid = result->pixels.data();
  } else {
    internal::ReserveHuge(&grid_storage, grid_size);
    grid_storage.resize(grid_size);
    grid = grid_storage.data();
  }
  const internal::KernelInput light{nullptr,    nullptr,   nullptr,
                                    nullptr,    0,         float(l.x),
                                    float(l.y), float(l.z)};
  auto shade_run = [&](internal::KernelInput in, float* out,
                       std::vector<float>* gray) {
    if (!color) {
      internal::ShadeRun(tables->mode, kt, in, out);
    } else {
      gray->resize(in.count);
      internal::ShadeRun(tables->mode, kt, in, gray->data());
      internal::ColorizeRun(tables->color_gain.data(), in.texel, gray->data(),
                            in.count, out);
    }
  };
  auto parallel = [&](size_t count, size_t grain, const auto& body) {
    ParallelRanges(options.threads, count, grain, body);
  };

  ::relief::ScopedStage stage("render");
  if (g->identity) {
    ShadePlaneContract(*g, *texture, width, height, nch, light, level_map, grid,
                       parallel, shade_run);
    const internal::Isa isa = internal::ActiveIsa();
    if (level_map.active() && !color &&
        size_t(width) % internal::KernelWidth(isa) == 0) {
      // Every pixel is the value of its texel's level: each run of a row
      // went to the vector kernels whole, as the levels' values do
      // (LevelValues::values).
      const float lf[3] = {float(l.x), float(l.y), float(l.z)};
      result->level_values = std::make_shared<internal::LevelValues>(
          texture, tables, isa, lf, g->normal);
    }
  } else {
    ShadeSpans(*g, nch, bg, light, level_map, grid, parallel, shade_run);
  }
  if (ss > 1) BoxFilter(grid, *g, width, height, ss, nch, result);
  return true;
}

}  // namespace relief::stimuli
