// GL cases of relief_cost_bench: the scene of BM_Render and BM_Ratio25D
// (1024 x 1024, orthographic plane or cylinder, builtin:plaster, phi = 0,
// s = 0.09) drawn by the OpenGL renderer (relief::stimuli_gl, exact nearest
// texels, ray-cast objects) into an RGBA8 offscreen target (what a window
// shows; an offscreen context has no vsync). Every frame is timed three
// ways (bench/gl_bench_util.h): GPU timer queries, wall clock around
// glFinish, and process CPU time.
//
//   BM_GlFrame/<mode>/object:<plane|cylinder>/theta:<deg>
//       one mode's frames; counters gpu_ns_per_pixel, wall_ns_per_pixel,
//       cpu_ns_per_pixel (medians over the frames, per image pixel) and
//       timer_queries_valid (0 on a software rasterizer, where
//       gpu_ns_per_pixel does not measure the rendering).
//   BM_GlRatio25D/object:<plane|cylinder>/theta:<deg>
//       diffuse and 2.5d frames interleaved, the order swapped each
//       iteration, as BM_Ratio25D does on the CPU. diffuse_ns_per_pixel,
//       25d_ns_per_pixel and ratio (target <= 1.05) come from the clock
//       that measures the rendering: timer queries on a GPU, process CPU
//       time on a software rasterizer such as Mesa's llvmpipe (whose timer
//       queries do not cover its rasterizer threads); the label says
//       which. ratio_gpu, ratio_wall and ratio_cpu are each clock's. Every
//       ratio is the median of the two frames' quotients in each iteration.
//
// Without a GL context (no EGL, no display) every case fails with the
// reason, never a number.
#include <epoxy/gl.h>

#include <benchmark/benchmark.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "bench/cost_bench.h"
#include "bench/gl_bench_util.h"

namespace relief::bench {

namespace {

namespace gl = stimuli::gl;
using stimuli::Mode;
using stimuli::ObjectKind;

constexpr int kSize = 1024;
constexpr double kPixels = double(kSize) * kSize;

// The process's 1024 x 1024 RGBA8 target; nullptr (and `error`) when there
// is no GL.
gl::GlTarget* Target(std::string* error) {
  static std::unique_ptr<gl::GlTarget> target;
  if (!target) {
    target =
        gl::GlTarget::Create(kSize, kSize, gl::TargetFormat::kUnorm8, error);
  }
  return target.get();
}

GlBench* Gl(benchmark::State& state, gl::GlTarget** target) {
  GlBench& g = SharedGlBench();
  if (!g.renderer) {
    state.SkipWithError(g.error.c_str());
    return nullptr;
  }
  std::string error;
  *target = Target(&error);
  if (!*target) {
    state.SkipWithError(("GL target: " + error).c_str());
    return nullptr;
  }
  return &g;
}

stimuli::RenderOptions Scene(ObjectKind object, Mode mode, double theta) {
  stimuli::RenderOptions o;
  o.scene.object = object;
  o.scene.width = kSize;
  o.scene.height = kSize;
  o.scene.theta_deg = theta;
  o.scene.phi_deg = 0;
  o.shading.mode = mode;
  o.shading.s = 0.09;
  return o;
}

// Draws each scene twice untimed: programs compiled, tables uploaded.
bool WarmUp(benchmark::State& state, GlBench& g,
            const std::vector<stimuli::RenderOptions>& scenes,
            gl::GlTarget* target) {
  std::string error;
  for (const stimuli::RenderOptions& o : scenes) {
    for (int k = 0; k < 2; ++k) {
      if (!g.renderer->Draw(g.plaster, o, {}, target, &error)) {
        state.SkipWithError(error.c_str());
        return false;
      }
    }
  }
  glFinish();
  return true;
}

std::string ClockLabel(const GlBench& g) {
  return g.software ? "ratio from process CPU time (software rasterizer: "
                      "timer queries do not measure it); " +
                          g.context->renderer()
                    : "ratio from GPU timer queries; " + g.context->renderer();
}

struct Times {
  std::vector<double> gpu, wall, cpu;
  void Add(const FrameTime& t) {
    gpu.push_back(t.gpu_s);
    wall.push_back(t.wall_s);
    cpu.push_back(t.cpu_s);
  }
  // The clock that measures the rendering on this GL.
  const std::vector<double>& Counting(const GlBench& g) const {
    return g.software ? cpu : gpu;
  }
};

double NsPerPixel(const std::vector<double>& seconds) {
  return 1e9 * Median(seconds) / kPixels;
}

void BM_GlFrame(benchmark::State& state, Mode mode, ObjectKind object,
                double theta) {
  gl::GlTarget* target = nullptr;
  GlBench* g = Gl(state, &target);
  if (!g) return;
  const stimuli::RenderOptions o = Scene(object, mode, theta);
  if (!WarmUp(state, *g, {o}, target)) return;
  Times t;
  std::string error;
  for (auto _ : state) {
    FrameTime ft;
    if (!TimeGlFrame(*g, o, {}, target, &ft, &error)) {
      state.SkipWithError(error.c_str());
      break;
    }
    t.Add(ft);
    state.SetIterationTime(ft.wall_s);
  }
  state.counters["gpu_ns_per_pixel"] = NsPerPixel(t.gpu);
  state.counters["wall_ns_per_pixel"] = NsPerPixel(t.wall);
  state.counters["cpu_ns_per_pixel"] = NsPerPixel(t.cpu);
  state.counters["timer_queries_valid"] = g->software ? 0 : 1;
  state.SetLabel(g->context->renderer());
}

void BM_GlRatio25D(benchmark::State& state, ObjectKind object, double theta) {
  gl::GlTarget* target = nullptr;
  GlBench* g = Gl(state, &target);
  if (!g) return;
  const stimuli::RenderOptions scenes[2] = {
      Scene(object, Mode::kDiffuse, theta), Scene(object, Mode::k25D, theta)};
  if (!WarmUp(state, *g, {scenes[0], scenes[1]}, target)) return;
  Times t[2];
  std::string error;
  bool swap = false;
  for (auto _ : state) {
    double total = 0;
    for (int k = 0; k < 2; ++k) {
      const int m = swap ? 1 - k : k;
      FrameTime ft;
      if (!TimeGlFrame(*g, scenes[m], {}, target, &ft, &error)) {
        state.SkipWithError(error.c_str());
        break;
      }
      t[m].Add(ft);
      total += ft.wall_s;
    }
    if (state.error_occurred()) break;
    swap = !swap;
    state.SetIterationTime(total);
  }
  state.counters["diffuse_ns_per_pixel"] = NsPerPixel(t[0].Counting(*g));
  state.counters["25d_ns_per_pixel"] = NsPerPixel(t[1].Counting(*g));
  state.counters["ratio"] = PairedRatio(t[0].Counting(*g), t[1].Counting(*g));
  state.counters["ratio_gpu"] = PairedRatio(t[0].gpu, t[1].gpu);
  state.counters["ratio_wall"] = PairedRatio(t[0].wall, t[1].wall);
  state.counters["ratio_cpu"] = PairedRatio(t[0].cpu, t[1].cpu);
  state.counters["timer_queries_valid"] = g->software ? 0 : 1;
  state.SetLabel(ClockLabel(*g));
}

const std::pair<const char*, ObjectKind> kObjects[] = {
    {"plane", ObjectKind::kPlane}, {"cylinder", ObjectKind::kCylinder}};

}  // namespace

void RegisterGlCostBenchmarks() {
  const std::pair<const char*, Mode> modes[] = {{"warp", Mode::kWarp},
                                                {"diffuse", Mode::kDiffuse},
                                                {"blackshot", Mode::kBlackshot},
                                                {"2.5d", Mode::k25D}};
  for (const auto& [mode_name, mode] : modes) {
    for (const auto& [object_name, object] : kObjects) {
      for (int theta : {40, 60}) {
        const std::string name = std::string("BM_GlFrame/") + mode_name +
                                 "/object:" + object_name +
                                 "/theta:" + std::to_string(theta);
        benchmark::RegisterBenchmark(name.c_str(), BM_GlFrame, mode, object,
                                     double(theta))
            ->Iterations(10)
            ->UseManualTime()
            ->Unit(benchmark::kMillisecond);
      }
    }
  }
  for (const auto& [object_name, object] : kObjects) {
    for (int theta : {0, 40, 60, 80, 95}) {
      const std::string name = std::string("BM_GlRatio25D/object:") +
                               object_name + "/theta:" + std::to_string(theta);
      benchmark::RegisterBenchmark(name.c_str(), BM_GlRatio25D, object,
                                   double(theta))
          ->Iterations(20)
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond);
    }
  }
}

}  // namespace relief::bench
