// The work around the shading kernels (docs/PERFORMANCE.md, "Whole jobs"):
//
//   BM_StatisticsVsRender/size:N/threads:T/levels:L  statistics of a render
//       against the render itself (the plane contract, 2.5d, theta 40, an
//       8-bit photograph-like N x N texture, L = 1 built from its levels as
//       a file's is, 0 from the same values as doubles; geometry and
//       tables cached). Each iteration renders, takes the statistics of
//       that render (as relief stimuli and relief render --stats do), then
//       the sorting statistics of before (tests/stimuli/
//       statistics_reference.h) on the same image, then the statistics
//       again: the image then no longer in the caches, which the sort
//       filled with other data. Counters (medians of the iterations, CPU
//       time: of the thread with one thread, of the process with all):
//       render_ns_per_pixel, stats_ns_per_pixel, ratio (stats / render),
//       cold_ratio (the statistics after the sort / render),
//       sorting_ratio (the sorting statistics / render).
//   BM_Geometry/scene/size:N  the geometry pass alone (internal::
//       BuildGBuffer, or nothing for the plane contract), one thread;
//       counter geometry_ns_per_pixel. Scenes: the plane contract, a plane
//       half a texel off it, cylinder, sphere, torus, the sphere and the
//       torus with the uv mapping, and the built-in knot mesh
//       (BM_Geometry only).
//   BM_FirstRender/scene/size:N/threads:T  a render by a new Renderer (its
//       geometry built) against a render that reuses it, alternately;
//       counters first_ns_per_pixel, cached_ns_per_pixel and
//       geometry_ns_per_pixel (their difference, median of the pairs).
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "relief/stimuli/builtin_meshes.h"
#include "relief/stimuli/random_field.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/statistics.h"
#include "relief/stimuli/texture.h"
#include "stimuli/internal/geometry.h"
#include "tests/stimuli/statistics_reference.h"

namespace {

using relief::stimuli::ObjectKind;
using relief::stimuli::Renderer;
using relief::stimuli::RenderOptions;
using relief::stimuli::RenderResult;
using relief::stimuli::TexturePtr;

double Seconds(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// CPU time of what is measured: the thread's with one thread, the
// process's with several (TBB workers).
double Cpu(int threads) {
  return Seconds(threads == 1 ? CLOCK_THREAD_CPUTIME_ID
                              : CLOCK_PROCESS_CPUTIME_ID);
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// An 8-bit n x n texture with a photograph's character: correlated
// structure at several scales, fine grain, a skewed tone curve (texels
// above twice the median included). Cached per size. `levels`: built from
// its 8-bit levels, as a texture read from a file is (its shading tables
// per level), else from the same values as doubles (tables per texel).
TexturePtr PhotoLike(int n, bool levels = false) {
  static std::map<std::pair<int, bool>, TexturePtr> cache;
  auto it = cache.find({n, levels});
  if (it != cache.end()) return it->second;
  const std::vector<double> coarse =
      relief::stimuli::PeriodicGaussianField(n, n, n / 64.0, 11);
  const std::vector<double> fine =
      relief::stimuli::PeriodicGaussianField(n, n, 1.5, 12);
  relief::stimuli::SplitMix64 rng(13);
  std::vector<double> gray(size_t(n) * n);
  for (size_t i = 0; i < gray.size(); ++i) {
    const double z = coarse[i] + 0.6 * fine[i] + 0.35 * rng.Normal();
    const double v = std::pow(1.0 / (1.0 + std::exp(-1.1 * z)), 1.6);
    gray[i] = std::round(255.0 * v) / 255.0;
  }
  std::string error;
  TexturePtr t;
  if (levels) {
    std::vector<uint8_t> k(gray.size());
    for (size_t i = 0; i < k.size(); ++i) k[i] = uint8_t(255.0 * gray[i] + 0.5);
    t = relief::stimuli::Texture::FromLevels("photo-like", n, n, std::move(k),
                                             &error);
  } else {
    t = relief::stimuli::Texture::FromGray(
        "photo-like", n, n, std::move(gray),
        relief::stimuli::SampleFormat::kUInt8, &error);
  }
  cache[{n, levels}] = t;
  return t;
}

RenderOptions PlaneContract(int threads) {
  RenderOptions o;
  o.scene.object = ObjectKind::kPlane;
  o.scene.theta_deg = 40;
  o.shading.mode = relief::stimuli::Mode::k25D;
  o.shading.s = 0.09;
  o.threads = threads;
  return o;
}

void BM_StatisticsVsRender(benchmark::State& state) {
  const int n = int(state.range(0));
  const int threads = int(state.range(1));
  const TexturePtr texture = PhotoLike(n, state.range(2) != 0);
  const RenderOptions options = PlaneContract(threads);
  Renderer renderer;
  RenderResult result;
  std::string error;
  if (!renderer.Render(texture, options, &result, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  // One thread: the statistics in an arena of one, as the render.
  tbb::task_arena arena(threads > 0 ? threads
                                    : tbb::this_task_arena::max_concurrency());
  std::vector<double> render_t, stats_t, cold_t, sort_t;
  for (auto _ : state) {
    auto render = [&] {
      const double c0 = Cpu(threads);
      renderer.Render(texture, options, &result, &error);
      benchmark::DoNotOptimize(result.pixels.data());
      render_t.push_back(Cpu(threads) - c0);
    };
    auto stats = [&](std::vector<double>* times) {
      const double c0 = Cpu(threads);
      arena.execute([&] {
        const auto st = relief::stimuli::GrayStatistics(result, {});
        benchmark::DoNotOptimize(st.p50);
      });
      times->push_back(Cpu(threads) - c0);
    };
    render();
    stats(&stats_t);
    const double c0 = Cpu(threads);
    const auto st =
        relief::testing::SortingStatistics(result.pixels, result.mask(), {});
    benchmark::DoNotOptimize(st.p50);
    sort_t.push_back(Cpu(threads) - c0);
    stats(&cold_t);
  }
  const double px = double(n) * n;
  std::vector<double> ratio, cold, sorting;
  for (size_t i = 0; i < render_t.size(); ++i) {
    ratio.push_back(stats_t[i] / render_t[i]);
    cold.push_back(cold_t[i] / render_t[i]);
    sorting.push_back(sort_t[i] / render_t[i]);
  }
  state.counters["render_ns_per_pixel"] = 1e9 * Median(render_t) / px;
  state.counters["stats_ns_per_pixel"] = 1e9 * Median(stats_t) / px;
  state.counters["sorting_ns_per_pixel"] = 1e9 * Median(sort_t) / px;
  state.counters["ratio"] = Median(ratio);
  state.counters["cold_ratio"] = Median(cold);
  state.counters["sorting_ratio"] = Median(sorting);
}
BENCHMARK(BM_StatisticsVsRender)
    ->ArgNames({"size", "threads", "levels"})
    ->ArgsProduct({{256, 1024, 4096}, {1, 0}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(9);

// Scenes of the geometry benchmarks.
enum Scene {
  kPlaneContract,
  kPlaneSized,
  kCylinder,
  kSphere,
  kTorus,
  kSphereUv,
  kTorusUv,
  kKnot
};

RenderOptions SceneOptions(Scene scene, int n, int threads) {
  RenderOptions o = PlaneContract(threads);
  if (scene != kPlaneContract) {
    o.scene.width = n;
    o.scene.height = n;
  }
  // Half a texel off: the general path, each sample intersected.
  if (scene == kPlaneSized) o.scene.offset_x = 0.5;
  if (scene == kCylinder) o.scene.object = ObjectKind::kCylinder;
  if (scene == kSphere) o.scene.object = ObjectKind::kSphere;
  if (scene == kTorus || scene == kTorusUv) {
    o.scene.object = ObjectKind::kTorus;
  }
  if (scene == kSphereUv) o.scene.object = ObjectKind::kSphere;
  if (scene == kSphereUv || scene == kTorusUv) {
    o.scene.mapping = relief::stimuli::Mapping::kUv;
  }
  // The built-in trefoil knot (46,080 triangles), handed to the geometry
  // pass as a mesh (BM_Geometry only: a Renderer reads meshes from files).
  if (scene == kKnot) o.scene.object = ObjectKind::kMesh;
  return o;
}

void BM_Geometry(benchmark::State& state, Scene scene) {
  const int n = int(state.range(0));
  const TexturePtr texture = PhotoLike(n);
  const RenderOptions o = SceneOptions(scene, n, 1);
  std::string error;
  const auto mesh =
      scene == kKnot ? relief::stimuli::BuiltinMesh("knot", &error) : nullptr;
  tbb::task_arena one(1);
  std::vector<double> t;
  for (auto _ : state) {
    const double c0 = Cpu(1);
    one.execute([&] {
      auto g = relief::stimuli::internal::BuildGBuffer(
          o.scene, n, n, texture->width(), texture->height(), mesh.get());
      benchmark::DoNotOptimize(g.get());
    });
    t.push_back(Cpu(1) - c0);
  }
  state.counters["geometry_ns_per_pixel"] = 1e9 * Median(t) / (double(n) * n);
}

void BM_FirstRender(benchmark::State& state, Scene scene) {
  const int n = int(state.range(0));
  const int threads = int(state.range(1));
  const TexturePtr texture = PhotoLike(n);
  const RenderOptions o = SceneOptions(scene, n, threads);
  RenderResult result;
  std::string error;
  {
    Renderer warm;  // shading tables built and cached before timing
    warm.Render(texture, o, &result, &error);
  }
  tbb::task_arena arena(threads > 0 ? threads
                                    : tbb::this_task_arena::max_concurrency());
  std::vector<double> first, cached, geometry;
  for (auto _ : state) {
    arena.execute([&] {
      Renderer renderer;
      double c0 = Cpu(threads);
      renderer.Render(texture, o, &result, &error);
      const double f = Cpu(threads) - c0;
      c0 = Cpu(threads);
      renderer.Render(texture, o, &result, &error);
      const double c = Cpu(threads) - c0;
      first.push_back(f);
      cached.push_back(c);
      geometry.push_back(f - c);
    });
  }
  const double px = double(n) * n;
  state.counters["first_ns_per_pixel"] = 1e9 * Median(first) / px;
  state.counters["cached_ns_per_pixel"] = 1e9 * Median(cached) / px;
  state.counters["geometry_ns_per_pixel"] = 1e9 * Median(geometry) / px;
}

#define RELIEF_GEOMETRY_BENCH(scene)              \
  BENCHMARK_CAPTURE(BM_Geometry, scene, scene)    \
      ->ArgNames({"size"})                        \
      ->Arg(256)                                  \
      ->Arg(1024)                                 \
      ->Unit(benchmark::kMillisecond)             \
      ->Iterations(7);                            \
  BENCHMARK_CAPTURE(BM_FirstRender, scene, scene) \
      ->ArgNames({"size", "threads"})             \
      ->ArgsProduct({{256, 1024}, {1, 0}})        \
      ->Unit(benchmark::kMillisecond)             \
      ->Iterations(7)

RELIEF_GEOMETRY_BENCH(kPlaneContract);
RELIEF_GEOMETRY_BENCH(kPlaneSized);
RELIEF_GEOMETRY_BENCH(kCylinder);
RELIEF_GEOMETRY_BENCH(kSphere);
RELIEF_GEOMETRY_BENCH(kTorus);
RELIEF_GEOMETRY_BENCH(kSphereUv);
RELIEF_GEOMETRY_BENCH(kTorusUv);
BENCHMARK_CAPTURE(BM_Geometry, kKnot, kKnot)
    ->ArgNames({"size"})
    ->Arg(256)
    ->Arg(1024)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(7);

}  // namespace

BENCHMARK_MAIN();
