#include "bench/gl_bench_util.h"

#include <epoxy/gl.h>
#include <time.h>

#include <algorithm>
#include <chrono>

namespace relief::bench {

namespace {

double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

bool IsSoftwareRenderer(const std::string& renderer) {
  for (const char* name : {"llvmpipe", "softpipe", "swrast", "SWR"}) {
    if (renderer.find(name) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

std::string GlBench::Describe() const {
  if (!context) return "no GL context";
  return context->renderer() + " | " + context->version() + " | " +
         context->description();
}

GlBench& SharedGlBench() {
  static GlBench* g = [] {
    auto* s = new GlBench;  // lives until exit, with its context
    s->context = stimuli::gl::OffscreenContext::Create({}, &s->error);
    if (!s->context) {
      s->error =
          "no OpenGL 3.3 core context (needs EGL or an X display): " + s->error;
      return s;
    }
    s->software = IsSoftwareRenderer(s->context->renderer());
    s->timer = stimuli::gl::GpuTimer::Create(1, &s->error);
    s->plaster = stimuli::LoadTexture("builtin:plaster", {}, &s->error);
    if (s->timer && s->plaster) {
      s->renderer = stimuli::gl::GlRenderer::Create(&s->error);
    }
    return s;
  }();
  return *g;
}

bool TimeGlFrame(GlBench& g, const stimuli::RenderOptions& options,
                 const stimuli::gl::GlRenderOptions& gl_options,
                 stimuli::gl::GlTarget* target, FrameTime* time,
                 std::string* error) {
  glFinish();
  const auto w0 = std::chrono::steady_clock::now();
  const double c0 = ProcessCpuSeconds();
  g.timer->Begin();
  const bool ok =
      g.renderer->Draw(g.plaster, options, gl_options, target, error);
  g.timer->End();
  glFinish();
  time->cpu_s = ProcessCpuSeconds() - c0;
  time->wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - w0)
          .count();
  time->gpu_s = g.timer->Wait();
  return ok;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double PairedRatio(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> r;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    if (a[i] > 0) r.push_back(b[i] / a[i]);
  }
  return Median(r);
}

}  // namespace relief::bench
