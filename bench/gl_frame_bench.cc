// GL frame time (docs/PERFORMANCE.md "GL frame time" and "Targets"): the same
// scene drawn in `diffuse` (the plain Lambertian shader, t max(cos theta, 0)
// and nothing else) and in `2.5d` (the A/B shader), alternately in one run, at
// 1920 x 1080 into an RGBA8 offscreen target like a window's, timed with GPU
// timer queries (GL_TIME_ELAPSED; an offscreen context has no vsync). Each
// iteration draws one frame of each; the counters are the medians over the
// iterations:
//   gpu_diffuse_ms, gpu_2.5d_ms   GPU time of one frame (timer queries)
//   gpu_ratio                     the median of 2.5d / diffuse time of
//                                 the two frames of each iteration
//                                 (target <= 1.05)
//   wall_diffuse_ms, wall_2.5d_ms, wall_ratio
//                                 the same from CPU wall time around
//                                 glFinish-bracketed frames: a cross-check
//                                 on a GPU, and the measure that counts on
//                                 Mesa's llvmpipe, whose timer queries do
//                                 not cover its rasterizer threads
//   cpu_ratio                     the same from the process CPU time of
//                                 the frames: on llvmpipe, its rasterizer
//                                 threads' time, which time slices other
//                                 processes take do not inflate
//   fps_diffuse, fps_2.5d         1000 / wall ms
// 40 iterations (80 frames) per scene; repeat with
// --benchmark_repetitions=N to see the spread.
// Scenes: the plane filling the screen (the cheapest geometry, so shading
// dominates), the ray-cast sphere, and the rasterized built-in knot; each
// with exact nearest texels and with mip-mapped tables.
//
//   relief_gl_frame_bench --benchmark_counters_tabular=true
//
// prints the GL renderer string first. docs/PERFORMANCE.md, "GL frame time".
#include <benchmark/benchmark.h>
#include <epoxy/gl.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "bench/gl_bench_util.h"
#include "relief/stimuli/builtin_meshes.h"
#include "relief/stimuli_gl/renderer.h"

namespace {

namespace gl = relief::stimuli::gl;
using relief::bench::GlBench;
using relief::bench::Median;
using relief::bench::PairedRatio;
using relief::stimuli::Mode;
using relief::stimuli::ObjectKind;

// The shared GL state and this benchmark's 1920 x 1080 RGBA8 target;
// prints the GL renderer string on first use.
GlBench& Shared(gl::GlTarget** target, std::string* error) {
  static std::unique_ptr<gl::GlTarget> t;
  GlBench& g = relief::bench::SharedGlBench();
  if (!g.renderer) {
    *error = g.error;
    return g;
  }
  if (!t) {
    std::printf("GL: %s\n", g.Describe().c_str());
    t = gl::GlTarget::Create(1920, 1080, gl::TargetFormat::kUnorm8, error);
  }
  *target = t.get();
  return g;
}

void BM_GlFrame1080(benchmark::State& state, ObjectKind object,
                    gl::Filter filter) {
  gl::GlTarget* target = nullptr;
  std::string error;
  GlBench& g = Shared(&target, &error);
  if (!g.renderer || !target) {
    state.SkipWithError(("no GL: " + error).c_str());
    return;
  }
  relief::stimuli::RenderOptions options[2];
  for (int m = 0; m < 2; ++m) {
    relief::stimuli::RenderOptions& o = options[m];
    o.scene.object = object;
    o.scene.width = 1920;
    o.scene.height = 1080;
    o.scene.theta_deg = 40;
    o.scene.phi_deg = 30;
    if (object != ObjectKind::kPlane) {
      o.scene.rotate_x_deg = 20;
      o.scene.rotate_y_deg = 30;
    }
    if (object == ObjectKind::kMesh) o.scene.mesh_path = "builtin:knot";
    o.shading.mode = m == 0 ? Mode::kDiffuse : Mode::k25D;
    o.shading.s = 0.09;
  }
  gl::GlRenderOptions gl_options;
  gl_options.filter = filter;
  if (object == ObjectKind::kMesh) {
    gl_options.mesh = relief::stimuli::BuiltinMesh("knot", &error);
  }
  // Warm up: programs compiled, tables uploaded.
  for (int m = 0; m < 2; ++m) {
    for (int k = 0; k < 2; ++k) {
      if (!g.renderer->Draw(g.plaster, options[m], gl_options, target,
                            &error)) {
        state.SkipWithError(error.c_str());
        return;
      }
    }
  }
  glFinish();
  std::vector<double> gpu[2], wall[2], cpu[2];
  int64_t iteration = 0;
  for (auto _ : state) {
    double total = 0;
    // Alternate which mode goes first, so that neither always follows.
    const int first = int(iteration++ % 2);
    for (int k = 0; k < 2; ++k) {
      const int m = k ^ first;
      relief::bench::FrameTime t;
      relief::bench::TimeGlFrame(g, options[m], gl_options, target, &t, &error);
      gpu[m].push_back(t.gpu_s * 1e3);
      wall[m].push_back(t.wall_s * 1e3);
      cpu[m].push_back(t.cpu_s * 1e3);
      total += t.gpu_s;
    }
    state.SetIterationTime(total);
  }
  const double d = Median(gpu[0]), a = Median(gpu[1]);
  state.counters["gpu_diffuse_ms"] = d;
  state.counters["gpu_2.5d_ms"] = a;
  state.counters["gpu_ratio"] = PairedRatio(gpu[0], gpu[1]);
  const double wd = Median(wall[0]), wa = Median(wall[1]);
  state.counters["wall_diffuse_ms"] = wd;
  state.counters["wall_2.5d_ms"] = wa;
  state.counters["wall_ratio"] = PairedRatio(wall[0], wall[1]);
  state.counters["cpu_ratio"] = PairedRatio(cpu[0], cpu[1]);
  state.counters["fps_diffuse"] = wd > 0 ? 1e3 / wd : 0;
  state.counters["fps_2.5d"] = wa > 0 ? 1e3 / wa : 0;
}

#define RELIEF_GL_BENCH(name, object, filter)             \
  BENCHMARK_CAPTURE(BM_GlFrame1080, name, object, filter) \
      ->UseManualTime()                                   \
      ->Unit(benchmark::kMillisecond)                     \
      ->Iterations(40)

RELIEF_GL_BENCH(plane_nearest, ObjectKind::kPlane, gl::Filter::kNearest);
RELIEF_GL_BENCH(plane_mipmap, ObjectKind::kPlane, gl::Filter::kMipmap);
RELIEF_GL_BENCH(sphere_nearest, ObjectKind::kSphere, gl::Filter::kNearest);
RELIEF_GL_BENCH(sphere_mipmap, ObjectKind::kSphere, gl::Filter::kMipmap);
RELIEF_GL_BENCH(knot_nearest, ObjectKind::kMesh, gl::Filter::kNearest);
RELIEF_GL_BENCH(knot_mipmap, ObjectKind::kMesh, gl::Filter::kMipmap);

}  // namespace

BENCHMARK_MAIN();
