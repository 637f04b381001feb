// Shared by the GL benchmarks (bench/gl_frame_bench.cc and the BM_Gl* cases
// of relief_cost_bench, bench/cost_gl.cc): one offscreen context per
// process, and frames timed three ways.
//
//   gpu    GL_TIME_ELAPSED timer queries around the draw: on a GPU, the
//          clock the target is stated in (docs/PERFORMANCE.md "Targets"; an
//          offscreen context has no vsync). On a software rasterizer (Mesa's
//          llvmpipe) they are not meaningful: the rasterizer threads run
//          outside the query's interval, and the queries report a fraction of
//          the frame.
//   wall   the CPU's wall clock around a glFinish-bracketed draw.
//   cpu    the process's CPU time over the same interval: on a software
//          rasterizer, the time its threads spent rendering, which time
//          slices taken by other processes on a shared machine do not
//          inflate. On a GPU it is only the driver's submission cost.
#ifndef RELIEF_BENCH_GL_BENCH_UTIL_H_
#define RELIEF_BENCH_GL_BENCH_UTIL_H_

#include <memory>
#include <string>
#include <vector>

#include "relief/stimuli/renderer.h"
#include "relief/stimuli/texture.h"
#include "relief/stimuli_gl/context.h"
#include "relief/stimuli_gl/renderer.h"
#include "relief/stimuli_gl/timer.h"

namespace relief::bench {

struct GlBench {
  std::unique_ptr<stimuli::gl::OffscreenContext> context;
  std::unique_ptr<stimuli::gl::GlRenderer> renderer;
  std::unique_ptr<stimuli::gl::GpuTimer> timer;
  stimuli::TexturePtr plaster;  // builtin:plaster
  /// GL_RENDERER names a software rasterizer (llvmpipe, softpipe, swrast).
  bool software = false;
  /// Why there is no renderer (nullptr) when creation failed.
  std::string error;
  /// "<GL_RENDERER> | <GL_VERSION> | <how the context was made>".
  std::string Describe() const;
};

/// The process's GL state, made on first use on the calling thread (which
/// every later call must be: the context stays current on it) and kept
/// until exit. `renderer` is nullptr, with `error` saying why, when no
/// OpenGL 3.3 core context can be had (no EGL and no display).
GlBench& SharedGlBench();

struct FrameTime {
  double gpu_s = 0;
  double wall_s = 0;
  double cpu_s = 0;
};

/// Draws one frame of `options` into `target` between glFinish calls and
/// times it. Returns false and `error` when the draw fails.
bool TimeGlFrame(GlBench& g, const stimuli::RenderOptions& options,
                 const stimuli::gl::GlRenderOptions& gl_options,
                 stimuli::gl::GlTarget* target, FrameTime* time,
                 std::string* error);

double Median(std::vector<double> v);

/// The median over i of b[i] / a[i] (pairs with a[i] <= 0 left out): the
/// ratio of frames timed next to each other, so that a load that drifts
/// over the run cancels. 0 when there is no pair.
double PairedRatio(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace relief::bench

#endif  // RELIEF_BENCH_GL_BENCH_UTIL_H_
