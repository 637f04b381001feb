// Offscreen OpenGL 3.3 core contexts for rendering without a visible window.
//
// Tried in order (ContextBackend::kAuto):
//   1. EGL on Mesa's surfaceless platform (EGL_MESA_platform_surfaceless):
//      needs no X server and no GPU device (llvmpipe works);
//   2. EGL on each device of EGL_EXT_platform_device (headless GPUs, e.g.
//      NVIDIA's driver);
//   3. a hidden 16 x 16 GLFW window, when an X display (or Wayland) exists.
// Rendering goes to framebuffer objects (relief/stimuli_gl/renderer.h), never
// to a window surface. The environment variable RELIEF_GL_CONTEXT = egl, glfw
// or auto overrides kAuto. Machines without libEGL or any display fail with a
// message, never a crash.
#ifndef RELIEF_STIMULI_GL_CONTEXT_H_
#define RELIEF_STIMULI_GL_CONTEXT_H_

#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "relief/base/status.h"

namespace relief::stimuli::gl {

enum class ContextBackend { kAuto, kEgl, kGlfw };

/// "auto", "egl" or "glfw"; nullopt otherwise.
std::optional<ContextBackend> ParseContextBackend(std::string_view name);

struct ContextOptions {
  /// kAuto tries EGL, then GLFW (RELIEF_GL_CONTEXT may force one).
  ContextBackend backend = ContextBackend::kAuto;
};

/// An OpenGL 3.3 (or later) core-profile context with no visible window,
/// current on the creating thread after Create. Not copyable or movable;
/// every GL object made in it must be destroyed before it.
class OffscreenContext {
 public:
  /// Creates the context and makes it current. Returns nullptr and a
  /// one-line `error` listing why each way failed (e.g. "EGL surfaceless:
  /// eglCreateContext: EGL_BAD_MATCH; GLFW: no display") when no OpenGL 3.3
  /// core context can be had.
  static std::unique_ptr<OffscreenContext> Create(const ContextOptions& options,
                                                  std::string* error);
  ~OffscreenContext();
  OffscreenContext(const OffscreenContext&) = delete;
  OffscreenContext& operator=(const OffscreenContext&) = delete;

  /// Makes the context current on the calling thread.
  bool MakeCurrent(std::string* error);
  /// Leaves the calling thread with no current context, so that another
  /// thread may make this one current.
  void ReleaseCurrent();

  /// How the context was made: "EGL surfaceless", "EGL device 0",
  /// "hidden GLFW window".
  const std::string& description() const;
  /// GL_RENDERER and GL_VERSION of the context.
  const std::string& renderer() const;
  const std::string& version() const;

 private:
  struct Impl;
  explicit OffscreenContext(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Keeps the OpenGL driver libraries loaded so far (Mesa's *_dri.so,
/// libgallium, the GLX/EGL vendor libraries) resident until the process
/// exits. Mesa unloads its driver when GLFW closes its X display; the
/// driver's global allocations then look leaked to LeakSanitizer and cannot
/// be attributed to it (tests/lsan.supp suppresses them by module). Call it
/// after a context exists; harmless otherwise.
void KeepGlDriverLoaded();

/// One reference to the GLFW library, shared by every GLFW user of the
/// process (the hidden-window contexts above, the app's windows):
/// glfwInit on the first, glfwTerminate when the last is released (which
/// destroys every GLFW window, so nobody else may call glfwTerminate).
/// Invalid input (no display, or GLFW failed) when glfwInit fails, with
/// GLFW's reason. Main thread only, as GLFW requires.
Status AcquireGlfw();
/// Releases one reference taken by a successful AcquireGlfw.
void ReleaseGlfw();

/// GL_RENDERER and GL_VERSION of the context current on this thread (which
/// must exist: epoxy cannot resolve GL functions without one).
std::string CurrentGlRenderer();
std::string CurrentGlVersion();

}  // namespace relief::stimuli::gl

#endif  // RELIEF_STIMULI_GL_CONTEXT_H_
