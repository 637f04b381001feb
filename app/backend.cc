#include "backend.h"

#include <memory>
#include <stdexcept>

#include "command.h"
#if RELIEF_WITH_GL
#include "relief/stimuli_gl/context.h"
#include "relief/stimuli_gl/renderer.h"
#endif

namespace relief::app {

#if RELIEF_WITH_GL
namespace {

// --backend gl: an offscreen OpenGL 3.3 context (EGL, or a hidden GLFW
// window; relief/stimuli_gl/context.h) and the GL renderer, read back into the
// same RenderResult as the CPU renderer's. Created on first use. No
// context, or input the GL renderer cannot draw: false with the reason
// (exit 2 in the commands); a GL failure after that: an internal error
// (exit 1).
//
// A GL context is current on one thread at a time: each Render makes it
// current and releases it at the end, so that a backend may be used (and
// destroyed) by any thread, one at a time. relief stimuli renders with one
// job for this backend (BackendIsSerial).
class GlBackend : public protocols::ImageBackend {
 public:
  ~GlBackend() override {
    if (context_) {
      std::string ignored;
      context_->MakeCurrent(&ignored);
    }
    renderer_.reset();  // its GL objects go before the context
    if (context_) context_->ReleaseCurrent();
    context_.reset();
  }

  bool Render(const stimuli::TexturePtr& texture,
              const stimuli::RenderOptions& options,
              stimuli::RenderResult* result, std::string* error) override {
    struct Release {
      stimuli::gl::OffscreenContext* context;
      ~Release() {
        if (context) context->ReleaseCurrent();
      }
    };
    if (!context_) {
      context_ = stimuli::gl::OffscreenContext::Create({}, error);
      if (!context_) {
        *error = "no OpenGL 3.3 context: " + *error;
        return false;
      }
      renderer_ = stimuli::gl::GlRenderer::Create(error);
      if (!renderer_) {
        *error = "no OpenGL 3.3 context: " + *error;
        return false;
      }
    } else if (!context_->MakeCurrent(error)) {
      return false;
    }
    const Release release{context_.get()};
    const stimuli::gl::GlRenderOptions gl_options;
    if (!renderer_->CheckInput(texture, options, gl_options, error)) {
      return false;
    }
    if (!renderer_->Render(texture, options, gl_options, result, error)) {
      throw std::runtime_error("OpenGL (" + context_->renderer() +
                               "): " + *error);
    }
    return true;
  }

 private:
  std::unique_ptr<stimuli::gl::OffscreenContext> context_;
  std::unique_ptr<stimuli::gl::GlRenderer> renderer_;
};

std::unique_ptr<protocols::ImageBackend> MakeGlBackend() {
  return std::make_unique<GlBackend>();
}

}  // namespace
#endif  // RELIEF_WITH_GL

protocols::BackendFactory BackendFor(const std::string& name) {
  if (name == "cpu") return protocols::MakeCpuBackend;
#if RELIEF_WITH_GL
  if (name == "gl") return MakeGlBackend;
#else
  if (name == "gl") {
    throw UsageError(
        "--backend gl: this relief was built without OpenGL "
        "(RELIEF_WITH_GL=OFF); use --backend cpu");
  }
#endif
  throw UsageError("--backend '" + name + "' is not cpu or gl");
}

bool BackendIsSerial(const std::string& name) { return name == "gl"; }

}  // namespace relief::app
