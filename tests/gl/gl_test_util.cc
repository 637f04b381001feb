#include "tests/gl/gl_test_util.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

namespace relief::testing {

namespace {
struct Shared {
  std::unique_ptr<stimuli::gl::OffscreenContext> context;
  std::unique_ptr<stimuli::gl::GlRenderer> renderer;
  std::string error;
  ~Shared() {
    renderer.reset();  // before its context
    context.reset();
  }
};
Shared& GetShared() {
  static Shared* shared = [] {
    static Shared s;
    s.context = stimuli::gl::OffscreenContext::Create({}, &s.error);
    if (s.context) {
      s.renderer = stimuli::gl::GlRenderer::Create(&s.error);
      std::printf("GL context: %s, %s, %s\n", s.context->description().c_str(),
                  s.context->renderer().c_str(), s.context->version().c_str());
    }
    return &s;
  }();
  return *shared;
}
}  // namespace

stimuli::gl::GlRenderer* SharedGlRenderer(std::string* error) {
  Shared& s = GetShared();
  *error = s.error;
  return s.renderer.get();
}

stimuli::gl::OffscreenContext* SharedGlContext() {
  return GetShared().context.get();
}

std::string Parity::Describe() const {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "compared %lld px, mask mismatch %lld, max %.4f/255 "
                "(8-bit %d), within 2/255 %.6f, within 1/255 %.6f",
                static_cast<long long>(compared),
                static_cast<long long>(mask_mismatch), max_float, max_8bit,
                within_2, within_1);
  return buf;
}

Parity CompareRenders(const stimuli::RenderResult& gl,
                      const stimuli::RenderResult& cpu, int margin) {
  Parity p;
  const int w = cpu.width, h = cpu.height, nch = cpu.channels;
  if (gl.width != w || gl.height != h || gl.channels != nch) {
    p.compared = -1;
    return p;
  }
  const auto& gm = gl.mask();
  const auto& cm = cpu.mask();
  auto both = [&](int x, int y) {
    const size_t i = size_t(y) * w + x;
    return gm[i] && cm[i];
  };
  int64_t ok2 = 0, ok1 = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      if (gm[i] != cm[i]) ++p.mask_mismatch;
      bool inside = true;
      for (int dy = -margin; dy <= margin && inside; ++dy) {
        for (int dx = -margin; dx <= margin && inside; ++dx) {
          const int xx = x + dx, yy = y + dy;
          inside = xx >= 0 && yy >= 0 && xx < w && yy < h && both(xx, yy);
        }
      }
      if (!inside) continue;
      ++p.compared;
      int worst = 0;
      for (int c = 0; c < nch; ++c) {
        const float a = gl.pixels[i * nch + c], b = cpu.pixels[i * nch + c];
        p.max_float = std::max(p.max_float, double(std::abs(a - b)) * 255.0);
        const auto q = [](float v) {
          return int(std::lround(255.0 * std::clamp(double(v), 0.0, 1.0)));
        };
        worst = std::max(worst, std::abs(q(a) - q(b)));
      }
      p.max_8bit = std::max(p.max_8bit, worst);
      ok2 += worst <= 2;
      ok1 += worst <= 1;
    }
  }
  if (p.compared > 0) {
    p.within_2 = double(ok2) / p.compared;
    p.within_1 = double(ok1) / p.compared;
  }
  return p;
}

}  // namespace relief::testing
