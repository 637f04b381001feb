// The one window of the app's interactive commands (relief run, relief
// view, relief display-test): a GLFW window with an OpenGL 3.3 core context
// current on the calling (main) thread, optionally Dear ImGui on it, and the
// GLFW library held through the process-wide reference count that the
// offscreen contexts share (relief/stimuli_gl/context.h).
//
// Lifetime: GL objects made in the context must be destroyed before the
// Window (declare the Window first among a class's members). Destruction
// shuts ImGui down, destroys the window and releases GLFW.
#ifndef RELIEF_APP_WINDOW_H_
#define RELIEF_APP_WINDOW_H_

#include <memory>
#include <string>

#include "relief/base/status.h"

struct GLFWwindow;

namespace relief::app {

struct WindowOptions {
  std::string title = "relief";
  /// Full screen on `monitor` at its current video mode; otherwise a window
  /// of width x height screen coordinates, at most the monitor's size.
  bool fullscreen = false;
  /// glfwGetMonitors() index (0 = the primary); `monitor_name` says how it
  /// was given ("--monitor", "display.screen =") in the error for an index
  /// that does not exist.
  int monitor = 0;
  std::string monitor_name = "monitor";
  int width = 1280, height = 800;
  bool resizable = false;
  /// 1: vsync (swaps wait for the display's refresh); 0: none.
  int swap_interval = 1;
  bool hide_cursor = false;
  /// Appended (after ": ") to the errors that mean no display or no OpenGL
  /// 3.3 window, e.g. "run it on a display, under xvfb-run, or use relief
  /// simulate".
  std::string no_display_hint;
};

/// The monitor a window is on.
struct MonitorInfo {
  int index = 0;
  int count = 0;  // monitors connected
  std::string name;
  int width = 0, height = 0;  // its video mode, pixels
  int refresh_hz = 0;         // the mode's nominal rate; 0: not reported
};

class Window {
 public:
  /// Opens the window and makes its context current. Invalid input, one
  /// line, when there is no display ("cannot open a window (...)"), no
  /// monitor, no such monitor, or no OpenGL 3.3 core context ("no OpenGL
  /// 3.3 window (...)").
  static Result<std::unique_ptr<Window>> Open(const WindowOptions& options);
  ~Window();
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  GLFWwindow* handle() const { return window_; }
  const MonitorInfo& monitor() const { return monitor_; }
  bool fullscreen() const { return fullscreen_; }
  /// GL_RENDERER and GL_VERSION: "llvmpipe (...), OpenGL 4.5 (Core ...)".
  const std::string& gl_description() const { return gl_description_; }
  /// "monitor 0 (NAME), 1920x1080, nominal 60 Hz, full screen, framebuffer
  /// 1920x1080", for the session's provenance.
  std::string Describe() const;

  /// The framebuffer's size in pixels (0 x 0 while minimised).
  void FramebufferSize(int* width, int* height) const;
  bool ShouldClose() const;
  void SetSwapInterval(int interval);

  /// Starts Dear ImGui on the window with its GLFW and OpenGL 3 backends
  /// (no imgui.ini written). Install the window's own GLFW callbacks first:
  /// ImGui calls the ones it replaces. `font_px` > 0: the default font at
  /// that size.
  Status InitImGui(float font_px = 0);
  bool has_imgui() const { return imgui_; }
  /// ImGui::NewFrame with both backends.
  void NewImGuiFrame();
  /// ImGui::Render, drawn into the bound framebuffer.
  void RenderImGui();

  /// glfwSwapBuffers, then glFinish (the GPU has finished the frame and,
  /// with vsync, the swap has happened); returns glfwGetTime() after both,
  /// in seconds on GLFW's monotonic clock.
  double SwapAndFinish();

 private:
  Window() = default;

  GLFWwindow* window_ = nullptr;
  bool glfw_ = false;
  bool imgui_ = false;
  bool fullscreen_ = false;
  MonitorInfo monitor_;
  std::string gl_description_;
};

}  // namespace relief::app

#endif  // RELIEF_APP_WINDOW_H_
