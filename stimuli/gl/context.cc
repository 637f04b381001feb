#include "relief/stimuli_gl/context.h"

#include <dlfcn.h>
#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <link.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace relief::stimuli::gl {

std::optional<ContextBackend> ParseContextBackend(std::string_view name) {
  if (name == "auto") return ContextBackend::kAuto;
  if (name == "egl") return ContextBackend::kEgl;
  if (name == "glfw") return ContextBackend::kGlfw;
  return std::nullopt;
}

namespace {

std::string GlString(GLenum name) {
  const GLubyte* s = glGetString(name);
  return s ? reinterpret_cast<const char*>(s) : "";
}

// True when the current context is desktop OpenGL 3.3 or later, core.
bool CurrentContextIsGl33(std::string* why) {
  const std::string version = GlString(GL_VERSION);
  if (version.empty()) {
    *why = "glGetString(GL_VERSION) returned nothing";
    return false;
  }
  if (!epoxy_is_desktop_gl() || epoxy_gl_version() < 33) {
    *why = "the context is OpenGL '" + version + "', not 3.3 core or later";
    return false;
  }
  return true;
}

std::string EglErrorName(EGLint code) {
  switch (code) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE:
      return "EGL_BAD_SURFACE";
    default: {
      char buf[32];
      std::snprintf(buf, sizeof buf, "EGL error 0x%04x", code);
      return buf;
    }
  }
}

bool HasExtension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    const bool starts = p == list || p[-1] == ' ';
    const bool ends = p[n] == '\0' || p[n] == ' ';
    if (starts && ends) return true;
  }
  return false;
}

// EGL displays stay initialised for the life of the process: eglTerminate
// would end a display for every context in the process at once, and Mesa
// unloads its driver then (which also hides the driver's own allocations
// from leak checkers' suppressions).
// glfwTerminate destroys every window; it runs when the last GLFW-backed
// context goes.
int glfw_users = 0;
std::string* glfw_error = nullptr;
void GlfwErrorCallback(int /*code*/, const char* description) {
  if (glfw_error != nullptr && glfw_error->empty() && description) {
    *glfw_error = description;
  }
}

}  // namespace

struct OffscreenContext::Impl {
  std::string description;
  std::string renderer;
  std::string version;
  // EGL
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  EGLSurface surface = EGL_NO_SURFACE;
  // GLFW
  GLFWwindow* window = nullptr;

  ~Impl() {
    if (context != EGL_NO_CONTEXT) {
      eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
      eglDestroyContext(display, context);
    }
    if (window != nullptr) {
      glfwDestroyWindow(window);
      ReleaseGlfw();
    }
  }

  // Creates a 3.3 core context on `d` and makes it current.
  bool InitEglDisplay(EGLDisplay d, std::string* why) {
    EGLint major = 0, minor = 0;  // a no-op on an initialised display
    if (!eglInitialize(d, &major, &minor)) {
      *why = "eglInitialize: " + EglErrorName(eglGetError());
      return false;
    }
    display = d;
    if (!eglBindAPI(EGL_OPENGL_API)) {
      *why = "eglBindAPI(EGL_OPENGL_API): " + EglErrorName(eglGetError());
      return false;
    }
    const char* extensions = eglQueryString(d, EGL_EXTENSIONS);
    const bool surfaceless =
        HasExtension(extensions, "EGL_KHR_surfaceless_context");
    const EGLint config_attribs[] = {
        EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
        surfaceless ? 0 : EGL_PBUFFER_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    if (!eglChooseConfig(d, config_attribs, &config, 1, &count) || count < 1) {
      if (!surfaceless ||
          !HasExtension(extensions, "EGL_KHR_no_config_context")) {
        *why = "eglChooseConfig: no OpenGL config";
        return false;
      }
      config = EGL_NO_CONFIG_KHR;
    }
    const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                      3,
                                      EGL_CONTEXT_MINOR_VERSION,
                                      3,
                                      EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                      EGL_NONE};
    context = eglCreateContext(d, config, EGL_NO_CONTEXT, context_attribs);
    if (context == EGL_NO_CONTEXT) {
      *why = "eglCreateContext(3.3 core): " + EglErrorName(eglGetError());
      return false;
    }
    if (!surfaceless) {
      const EGLint pbuffer_attribs[] = {EGL_WIDTH, 16, EGL_HEIGHT, 16,
                                        EGL_NONE};
      surface = eglCreatePbufferSurface(d, config, pbuffer_attribs);
      if (surface == EGL_NO_SURFACE) {
        *why = "eglCreatePbufferSurface: " + EglErrorName(eglGetError());
        return false;
      }
    }
    if (!eglMakeCurrent(d, surface, surface, context)) {
      *why = "eglMakeCurrent: " + EglErrorName(eglGetError());
      return false;
    }
    return CurrentContextIsGl33(why);
  }

  void ResetEgl() {
    if (context != EGL_NO_CONTEXT) {
      eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
      eglDestroyContext(display, context);
    }
    display = EGL_NO_DISPLAY;
    context = EGL_NO_CONTEXT;
    surface = EGL_NO_SURFACE;
  }

  bool TryEgl(std::string* why) {
    // epoxy aborts the process when libEGL cannot be loaded; look first.
    void* lib = dlopen("libEGL.so.1", RTLD_LAZY | RTLD_LOCAL);
    if (lib == nullptr) {
      *why = "EGL: libEGL.so.1 is not installed";
      return false;
    }
    dlclose(lib);
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!HasExtension(client, "EGL_EXT_platform_base")) {
      *why = "EGL: no EGL_EXT_platform_base";
      return false;
    }
    std::string reasons;
    auto note = [&](const std::string& what, const std::string& reason) {
      if (!reasons.empty()) reasons += "; ";
      reasons += what + ": " + reason;
    };
    if (HasExtension(client, "EGL_MESA_platform_surfaceless")) {
      std::string reason;
      EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA,
                                              EGL_DEFAULT_DISPLAY, nullptr);
      if (d != EGL_NO_DISPLAY && InitEglDisplay(d, &reason)) {
        description = "EGL surfaceless";
        return true;
      }
      if (d == EGL_NO_DISPLAY) reason = "no display";
      ResetEgl();
      note("EGL surfaceless", reason);
    }
    if (HasExtension(client, "EGL_EXT_platform_device") &&
        HasExtension(client, "EGL_EXT_device_enumeration")) {
      EGLDeviceEXT devices[16];
      EGLint count = 0;
      if (!eglQueryDevicesEXT(16, devices, &count)) count = 0;
      for (EGLint i = 0; i < count; ++i) {
        std::string reason;
        EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT,
                                                devices[i], nullptr);
        if (d != EGL_NO_DISPLAY && InitEglDisplay(d, &reason)) {
          description = "EGL device " + std::to_string(i);
          return true;
        }
        if (d == EGL_NO_DISPLAY) reason = "no display";
        ResetEgl();
        note("EGL device " + std::to_string(i), reason);
      }
      if (count == 0) note("EGL devices", "none");
    }
    *why = reasons.empty() ? "EGL: no usable platform" : reasons;
    return false;
  }

  bool TryGlfw(std::string* why) {
    const char* x = std::getenv("DISPLAY");
    const char* wl = std::getenv("WAYLAND_DISPLAY");
    if ((x == nullptr || *x == '\0') && (wl == nullptr || *wl == '\0')) {
      *why = "GLFW: no display (DISPLAY is not set)";
      return false;
    }
    std::string error;
    glfw_error = &error;
    GLFWerrorfun previous = glfwSetErrorCallback(GlfwErrorCallback);
    auto finish = [&](bool ok) {
      glfwSetErrorCallback(previous);
      glfw_error = nullptr;
      if (!ok) *why = "GLFW: " + (error.empty() ? "failed" : error);
      return ok;
    };
    if (const Status acquired = AcquireGlfw(); !acquired.ok()) {
      if (error.empty()) error = acquired.message();
      return finish(false);
    }
    glfwDefaultWindowHints();
    glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    window = glfwCreateWindow(16, 16, "relief offscreen", nullptr, nullptr);
    if (window == nullptr) {
      ReleaseGlfw();
      return finish(false);
    }
    glfwMakeContextCurrent(window);
    std::string reason;
    if (!CurrentContextIsGl33(&reason)) {
      error = reason;
      glfwMakeContextCurrent(nullptr);
      glfwDestroyWindow(window);
      window = nullptr;
      ReleaseGlfw();
      return finish(false);
    }
    description = "hidden GLFW window";
    KeepGlDriverLoaded();
    return finish(true);
  }
};

OffscreenContext::OffscreenContext(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)) {}
OffscreenContext::~OffscreenContext() = default;

std::unique_ptr<OffscreenContext> OffscreenContext::Create(
    const ContextOptions& options, std::string* error) {
  ContextBackend backend = options.backend;
  if (backend == ContextBackend::kAuto) {
    const char* env = std::getenv("RELIEF_GL_CONTEXT");
    if (env != nullptr && *env != '\0') {
      const auto parsed = ParseContextBackend(env);
      if (!parsed) {
        *error = std::string("RELIEF_GL_CONTEXT='") + env +
                 "' is not auto, egl or glfw";
        return nullptr;
      }
      backend = *parsed;
    }
  }
  auto impl = std::make_unique<Impl>();
  std::string egl_why, glfw_why;
  bool ok = false;
  if (backend != ContextBackend::kGlfw) ok = impl->TryEgl(&egl_why);
  if (!ok && backend != ContextBackend::kEgl) ok = impl->TryGlfw(&glfw_why);
  if (!ok) {
    std::string why = egl_why;
    if (!glfw_why.empty()) why += (why.empty() ? "" : "; ") + glfw_why;
    *error = why;
    return nullptr;
  }
  impl->renderer = GlString(GL_RENDERER);
  impl->version = GlString(GL_VERSION);
  return std::unique_ptr<OffscreenContext>(
      new OffscreenContext(std::move(impl)));
}

bool OffscreenContext::MakeCurrent(std::string* error) {
  if (impl_->window != nullptr) {
    glfwMakeContextCurrent(impl_->window);
    return true;
  }
  if (!eglMakeCurrent(impl_->display, impl_->surface, impl_->surface,
                      impl_->context)) {
    *error = "eglMakeCurrent: " + EglErrorName(eglGetError());
    return false;
  }
  return true;
}

void OffscreenContext::ReleaseCurrent() {
  if (impl_->window != nullptr) {
    glfwMakeContextCurrent(nullptr);
    return;
  }
  eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE,
                 EGL_NO_CONTEXT);
}

const std::string& OffscreenContext::description() const {
  return impl_->description;
}
const std::string& OffscreenContext::renderer() const {
  return impl_->renderer;
}
const std::string& OffscreenContext::version() const { return impl_->version; }

Status AcquireGlfw() {
  if (glfw_users == 0 && !glfwInit()) {
    const char* description = nullptr;
    glfwGetError(&description);
    return Status::InvalidInput(description ? description : "glfwInit failed");
  }
  ++glfw_users;
  return Status::Ok();
}

void ReleaseGlfw() {
  if (glfw_users > 0 && --glfw_users == 0) glfwTerminate();
}

void KeepGlDriverLoaded() {
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void*) {
        const std::string name = info->dlpi_name ? info->dlpi_name : "";
        const bool driver = name.find("_dri.so") != std::string::npos ||
                            name.find("libgallium") != std::string::npos ||
                            name.find("libGLX_mesa") != std::string::npos ||
                            name.find("libEGL_mesa") != std::string::npos ||
                            name.find("libglapi") != std::string::npos;
        if (driver) {
          // RTLD_NOLOAD: only marks an already loaded library.
          dlopen(name.c_str(), RTLD_LAZY | RTLD_NOLOAD | RTLD_NODELETE);
        }
        return 0;
      },
      nullptr);
}

std::string CurrentGlRenderer() { return GlString(GL_RENDERER); }
std::string CurrentGlVersion() { return GlString(GL_VERSION); }

}  // namespace relief::stimuli::gl
